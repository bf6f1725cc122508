#include "horde/learners/ptd_lambda.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {
namespace {

// The range the scale factor s of h = s * h_tilde is kept in. Outside it s is
// folded into h_tilde, so h_tilde = h / s stays far from overflow and
// underflow of Real.
template <typename Real>
constexpr double kScaleMin = std::is_same_v<Real, float> ? 1e-15 : 1e-150;
template <typename Real>
constexpr double kScaleMax = 1.0 / kScaleMin<Real>;

// m = max(m, |v|), with NaN counted as +infinity (as the kernels do).
inline void update_max_abs(double& m, double v) {
  const double a = std::fabs(v);
  if (std::isnan(a)) {
    m = INFINITY;
  } else if (a > m) {
    m = a;
  }
}

}  // namespace

template <typename Real, typename Trace>
PTDLambda<Real, Trace>::PTDLambda(std::size_t n_features, std::size_t n_demons,
                                  const LearnerParams& params, const TraceOptions& trace)
    : PredictionLearner<Real>(n_features, n_demons),
      alpha_(params.alpha),
      z_(n_features, trace),
      h_tilde_(n_features, n_demons),
      in_support_(n_features, 0),
      v_t_(n_demons),
      v_tp1_(n_demons),
      delta_(n_demons),
      delta_bar_(n_demons),
      coef_(n_demons) {
  // The support never lists a feature twice, so it never outgrows this.
  support_.reserve(n_features);
  // h entries outside the trace are dropped below the trace's own threshold
  // (a dense trace is exact: only exact zeros go).
  if constexpr (std::is_same_v<Trace, SparseTrace>) drop_below_ = trace.threshold;
}

template <typename Real, typename Trace>
void PTDLambda<Real, Trace>::clear_h() {
  const std::size_t K = h_tilde_.n_demons();
  for (FeatureIndex i : support_) {
    std::fill(h_tilde_.row(i), h_tilde_.row(i) + K, Real(0));
    in_support_[i] = 0;
  }
  support_.clear();
  s_ = 1.0;
}

template <typename Real, typename Trace>
void PTDLambda<Real, Trace>::renormalise() {
  const std::size_t K = h_tilde_.n_demons();
  for (FeatureIndex i : support_) {
    Real* r = h_tilde_.row(i);
    for (std::size_t k = 0; k < K; ++k) r[k] = static_cast<Real>(s_ * static_cast<double>(r[k]));
  }
  s_ = 1.0;
  ++renormalisations_;
}

template <typename Real, typename Trace>
void PTDLambda<Real, Trace>::reset_traces() {
  z_.clear();
  clear_h();
}

template <typename Real, typename Trace>
void PTDLambda<Real, Trace>::do_update(const Transition& t, std::span<const double> cumulant,
                                       std::span<const double> terminal) {
  auto& w = this->w_;
  const std::size_t K = w.n_demons();
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w.x_tp1 - w.x_t   (thesis eq. 5.9)
  kernels::dot(w, t.x_t, v_t_.data());
  kernels::dot(w, t.x_tp1, v_tp1_.data());
  kernels::td_errors(cumulant, terminal, t.gamma_tp1, v_t_.data(), v_tp1_.data(), delta_.data());
  // delta_bar_t = C + (1 - gamma_tp1) Z + w.x_tp1 - w.x_t
  //   (thesis eq. 5.9, with the terminal pseudo-reward as part of the reward)
  for (std::size_t k = 0; k < K; ++k)
    delta_bar_[k] = cumulant[k] + (1.0 - t.gamma_tp1) * terminal[k] + v_tp1_[k] - v_t_[k];
  // An episode starts with h_t = 0 (what the previous step's gamma_tp1 = 0 gives).
  if (t.gamma_t == 0.0 && !support_.empty()) clear_h();
  // z_t = rho_t (gamma_t lambda z_{t-1} + x_t)   (thesis eq. 5.9)
  z_.scale(t.rho_t * t.gamma_t * t.lambda);
  z_.add(t.x_t, t.rho_t);
  // w_{t+1} = w_t + alpha delta_t z_t + (rho_t - 1) h_t   (thesis eq. 5.9)
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_ * delta_[k];
  kernels::axpy_trace(w, z_, coef_.data());
  // The (rho_t - 1) h_t term runs over h's support. The same pass drops from
  // h every entry outside z_t whose next value, gamma_tp1 lambda rho_t h_t,
  // is below the trace's threshold (exactly zero for an exact trace): an
  // entry of z_t can cancel to 0 with signed features while h stays non-zero.
  h_term_max_ = 0.0;
  const double c = (t.rho_t - 1.0) * s_;  // (rho_t - 1) h_t = c h_tilde
  const double next_scale = std::fabs(t.gamma_tp1 * t.lambda * t.rho_t * s_);
  std::size_t kept = 0;
  for (std::size_t j = 0; j < support_.size(); ++j) {
    const FeatureIndex i = support_[j];
    Real* hr = h_tilde_.row(i);
    double row_max = 0.0;
    if (c != 0.0) {
      Real* wr = w.row(i);
      for (std::size_t k = 0; k < K; ++k) {
        wr[k] += static_cast<Real>(c * static_cast<double>(hr[k]));
        update_max_abs(h_term_max_, static_cast<double>(wr[k]));
      }
    }
    if (z_.value(i) == 0.0) {
      for (std::size_t k = 0; k < K; ++k)
        row_max = std::max(row_max, next_scale * std::fabs(static_cast<double>(hr[k])));
    }
    if (z_.value(i) == 0.0 && !(row_max >= drop_below_ && row_max > 0.0)) {
      std::fill(hr, hr + K, Real(0));
      in_support_[i] = 0;
    } else {
      support_[kept++] = i;
    }
  }
  support_.resize(kept);
  // h_{t+1} = gamma_tp1 lambda (rho_t h_t + alpha delta_bar_t z_t)   (thesis eq. 5.9)
  //   as s_{t+1} = gamma_tp1 lambda rho_t s_t and
  //   h_tilde += (gamma_tp1 lambda alpha delta_bar_t / s_{t+1}) z_t.
  const double g_lambda = t.gamma_tp1 * t.lambda;
  const double s_tp1 = g_lambda * t.rho_t * s_;
  if (s_tp1 == 0.0) {
    clear_h();  // rho_t h_t is gone; h_{t+1} = gamma_tp1 lambda alpha delta_bar_t z_t
  } else {
    s_ = s_tp1;
    const double a = std::fabs(s_);
    if (!(a >= kScaleMin<Real> && a <= kScaleMax<Real>)) renormalise();
  }
  if (g_lambda == 0.0) return;
  for (std::size_t k = 0; k < K; ++k) coef_[k] = g_lambda * alpha_ * delta_bar_[k] / s_;
  z_.for_each([&](FeatureIndex i, double zi) {
    if (!in_support_[i]) {
      in_support_[i] = 1;
      support_.push_back(i);
    }
    kernels::axpy_row(h_tilde_, i, zi, coef_.data());
  });
}

template <typename Real, typename Trace>
double PTDLambda<Real, Trace>::max_abs_touched(const Transition& t) const {
  return std::max({kernels::max_abs_touched(this->w_, z_, t.x_t, t.x_tp1), h_term_max_,
                   std::fabs(s_) * kernels::max_abs_touched(h_tilde_, z_, t.x_t, t.x_tp1)});
}

template <typename Real, typename Trace>
void PTDLambda<Real, Trace>::copy_h(std::span<double> out) const {
  auto d = h_tilde_.data();
  for (std::size_t j = 0; j < d.size(); ++j) out[j] = s_ * static_cast<double>(d[j]);
}

template <typename Real, typename Trace>
void PTDLambda<Real, Trace>::set_h(std::span<const double> in) {
  clear_h();
  kernels::set_matrix(h_tilde_, in);
  const std::size_t K = h_tilde_.n_demons();
  for (std::size_t i = 0; i < h_tilde_.n_features(); ++i) {
    const Real* r = h_tilde_.row(i);
    if (std::any_of(r, r + K, [](Real v) { return v != Real(0); })) {
      in_support_[i] = 1;
      support_.push_back(static_cast<FeatureIndex>(i));
    }
  }
}

template <typename Real, typename Trace>
void PTDLambda<Real, Trace>::visit_state(StateVisitor& v) {
  PredictionLearner<Real>::visit_state(v);
  z_.visit_state(v, "z");
  v.visit("h_tilde", h_tilde_.data());
  v.visit("h_scale", s_);
  v.visit("h_support", support_);
  v.visit("h_term_max", h_term_max_);
  v.visit("renormalisations", renormalisations_);
  if (!v.loading() || !v.ok()) return;
  // in_support_ is the set of support_; h_tilde is zero outside it.
  const std::size_t n = h_tilde_.n_features();
  const std::size_t K = h_tilde_.n_demons();
  std::fill(in_support_.begin(), in_support_.end(), 0);
  for (FeatureIndex i : support_) {
    if (i >= n || in_support_[i] != 0) {
      v.fail("h_support", i >= n ? fmt::format("row {} is out of range: {} features", i, n)
                                 : fmt::format("row {} is listed twice", i));
      return;
    }
    in_support_[i] = 1;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (in_support_[i] != 0) continue;
    const Real* r = h_tilde_.row(i);
    if (std::any_of(r, r + K, [](Real x) { return x != Real(0); })) {
      v.fail("h_support", fmt::format("row {} of h_tilde is non-zero but not listed", i));
      return;
    }
  }
}

HORDE_INSTANTIATE_PREDICTION_LEARNER(PTDLambda);

}  // namespace horde
