#include "horde/learners/tdrc.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"
#include "learners/kernels_extra.h"

namespace horde {
namespace {

// The smallest scale s of h = s * h_tilde before h_tilde is renormalised:
// sqrt(min Real), 2^-511 for double and 2^-63 for float, so that h_tilde =
// h / s stays within about sqrt(max Real) * |h|.
template <typename Real>
constexpr double min_scale() {
  static_assert(std::numeric_limits<Real>::min_exponent == -125 ||
                std::numeric_limits<Real>::min_exponent == -1021);
  return std::numeric_limits<Real>::min_exponent == -125 ? 0x1p-63 : 0x1p-511;
}

}  // namespace

template <typename Real, typename Trace>
TDRC<Real, Trace>::TDRC(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
                        const TraceOptions& trace)
    : PredictionLearner<Real>(n_features, n_demons),
      alpha_(params.alpha),
      alpha_h_(params.alpha_h),
      beta_(params.tdrc_beta),
      decay_(1.0 - params.alpha_h * params.tdrc_beta),
      z_(n_features, trace),
      h_tilde_(n_features, n_demons),
      epoch_(n_features, 0),
      v_t_(n_demons),
      v_tp1_(n_demons),
      delta_(n_demons),
      zh_(n_demons),
      hx_(n_demons),
      coef_(n_demons) {
  assert(alpha_h_ * beta_ < 1.0 && "TDRC needs alpha_h * tdrc_beta < 1");
}

template <typename Real, typename Trace>
void TDRC<Real, Trace>::materialise_h() {
  for (std::size_t i = 0; i < h_tilde_.n_features(); ++i) refresh(static_cast<FeatureIndex>(i));
  kernels::scale_matrix(h_tilde_, h_scale_);
  h_scale_ = 1.0;
}

template <typename Real, typename Trace>
void TDRC<Real, Trace>::new_epoch() {
  last_epoch_scale_ = h_scale_;
  h_scale_ = 1.0;
  ++epoch_now_;
}

template <typename Real, typename Trace>
void TDRC<Real, Trace>::refresh(FeatureIndex i) {
  if (epoch_[i] == epoch_now_) return;
  const double f = epoch_factor(i);
  Real* r = h_tilde_.row(i);
  for (std::size_t k = 0; k < h_tilde_.n_demons(); ++k)
    r[k] = static_cast<Real>(f * static_cast<double>(r[k]));
  epoch_[i] = epoch_now_;
}

template <typename Real, typename Trace>
void TDRC<Real, Trace>::do_update(const Transition& t, std::span<const double> cumulant,
                                  std::span<const double> terminal) {
  auto& w = this->w_;
  const std::size_t K = w.n_demons();
  kernels::dot(w, t.x_t, v_t_.data());
  kernels::dot(w, t.x_tp1, v_tp1_.data());
  kernels::td_errors(cumulant, terminal, t.gamma_tp1, v_t_.data(), v_tp1_.data(), delta_.data());
  // z_t = rho_t (gamma_t lambda z_{t-1} + x_t)
  z_.scale(t.rho_t * t.gamma_t * t.lambda);
  z_.add(t.x_t, t.rho_t);
  // Every row of h this step reads or writes is brought into the current epoch.
  z_.for_each([&](FeatureIndex i, double) { refresh(i); });
  refresh(t.x_t);
  refresh(t.x_tp1);
  // Both corrections use the old h = s h_tilde.
  kernels::dot_trace(h_tilde_, z_, zh_.data());  // z_t.h / s
  kernels::dot(h_tilde_, t.x_t, hx_.data());     // h.x_t / s
  kernels::scale_each(zh_.data(), K, h_scale_);
  kernels::scale_each(hx_.data(), K, h_scale_);
  // w += alpha (delta z - gamma_tp1 (1 - lambda) (z.h) x_tp1)   (Ghiassian et al. 2020)
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_ * delta_[k];
  kernels::axpy_trace(w, z_, coef_.data());
  const double c = -alpha_ * t.gamma_tp1 * (1.0 - t.lambda);
  for (std::size_t k = 0; k < K; ++k) coef_[k] = c * zh_[k];
  kernels::axpy(w, t.x_tp1, coef_.data());
  // h += alpha_h (delta z - (h.x) x) - alpha_h beta h   (Ghiassian et al. 2020)
  //   h_{t+1} = (1 - alpha_h beta) h_t + alpha_h (delta z - (h_t.x) x): the decay
  //   is s' = (1 - alpha_h beta) s, and the addition enters h_tilde divided by s'.
  h_scale_ *= decay_;
  // Outside the valid range (alpha_h beta >= 1) s would reach 0 or change
  // sign: the decay is then applied to every entry, O(n_features) per step.
  if (decay_ <= 0.0) materialise_h();
  const double inv_s = 1.0 / h_scale_;
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_h_ * delta_[k] * inv_s;
  kernels::axpy_trace(h_tilde_, z_, coef_.data());
  for (std::size_t k = 0; k < K; ++k) coef_[k] = -alpha_h_ * hx_[k] * inv_s;
  kernels::axpy(h_tilde_, t.x_t, coef_.data());
  // A new epoch when s falls below s_min; materialise in the invalid cases
  // where s is not a shrinking positive number.
  constexpr double s_min = min_scale<Real>();
  if (h_scale_ > 0.0 && h_scale_ < s_min) {
    new_epoch();
    // The rows this step touched are refreshed at once, so that
    // max_abs_touched reads them in the new epoch's units.
    z_.for_each([&](FeatureIndex i, double) { refresh(i); });
    refresh(t.x_t);
    refresh(t.x_tp1);
  } else if (!(std::fabs(h_scale_) >= s_min) || std::fabs(h_scale_) > 1.0 / s_min) {
    materialise_h();
  }
}

template <typename Real, typename Trace>
double TDRC<Real, Trace>::max_abs_touched(const Transition& t) const {
  // do_update brought every row it touched into the current epoch.
  return std::max(kernels::max_abs_touched(this->w_, z_, t.x_t, t.x_tp1),
                  std::fabs(h_scale_) * kernels::max_abs_touched(h_tilde_, z_, t.x_t, t.x_tp1));
}

template <typename Real, typename Trace>
void TDRC<Real, Trace>::copy_h(std::span<double> out) const {
  const std::size_t K = h_tilde_.n_demons();
  for (std::size_t i = 0; i < h_tilde_.n_features(); ++i) {
    const double f = h_scale_ * epoch_factor(static_cast<FeatureIndex>(i));
    for (std::size_t k = 0; k < K; ++k) out[i * K + k] = f * static_cast<double>(h_tilde_(i, k));
  }
}

template <typename Real, typename Trace>
void TDRC<Real, Trace>::set_h(std::span<const double> in) {
  kernels::set_matrix(h_tilde_, in);
  h_scale_ = 1.0;
  std::fill(epoch_.begin(), epoch_.end(), epoch_now_);
}

template <typename Real, typename Trace>
void TDRC<Real, Trace>::visit_state(StateVisitor& v) {
  PredictionLearner<Real>::visit_state(v);
  z_.visit_state(v, "z");
  v.visit("h_tilde", h_tilde_.data());
  v.visit("h_scale", h_scale_);
  v.visit("h_epoch", std::span<std::uint32_t>(epoch_.data(), epoch_.size()));
  v.visit("epoch_now", epoch_now_);
  v.visit("last_epoch_scale", last_epoch_scale_);
}

HORDE_INSTANTIATE_PREDICTION_LEARNER(TDRC);

}  // namespace horde
