#include "horde/learners/proximal_gtd_lambda.h"

#include <algorithm>

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {
using kernels::sparse_dot;
using kernels::trace_squared_norm;

template <typename Real, typename Trace>
ProximalGTDLambda<Real, Trace>::ProximalGTDLambda(std::size_t n_features, std::size_t n_demons,
                                                  const LearnerParams& params,
                                                  const TraceOptions& trace)
    : WithSecondWeights<PredictionLearner, Real>(n_features, n_demons),
      alpha_(params.alpha),
      alpha_h_(params.alpha_h),
      z_(n_features, trace),
      scatter_(n_features, 0.0),
      v_t_(n_demons),
      v_tp1_(n_demons),
      delta_(n_demons),
      zh_(n_demons),
      hx_(n_demons),
      delta_mid_(n_demons),
      zh_mid_(n_demons),
      hx_mid_(n_demons),
      coef_(n_demons) {}

// The half step without the half-step weights. The half-step updates are sums
// of the vectors z_t, x_t and x_{t+1} with per-demon coefficients, so every
// dot product with a half-step weight is the old dot product plus those
// coefficients times dot products among z_t, x_t and x_{t+1}:
//
//   w_mid = w + a_w z_t + b_w x_{t+1},  a_w = alpha delta_t,
//                                        b_w = -alpha gamma_tp1 (1 - lambda) (z_t.h)
//   w_mid.x_t   = w.x_t   + a_w (z_t.x_t)   + b_w (x_{t+1}.x_t)
//   w_mid.x_tp1 = w.x_tp1 + a_w (z_t.x_tp1) + b_w (x_{t+1}.x_{t+1})
//
//   h_mid = h + a_h z_t + b_h x_t,  a_h = alpha_h delta_t, b_h = -alpha_h (x_t.h)
//   z_t.h_mid = z_t.h + a_h (z_t.z_t) + b_h (z_t.x_t)
//   x_t.h_mid = x_t.h + a_h (z_t.x_t) + b_h (x_t.x_t)
//
// The six shared products z_t.x_t, z_t.x_tp1, x_t.x_tp1, x_t.x_t, x_tp1.x_tp1
// and z_t.z_t cost O(non-zeros) each, so the step stays proportional to the
// non-zeros of x_t, x_{t+1} and z_t and never copies a weight vector. The
// result equals the literal eq. 5.4 up to rounding (tested against a dense
// reference that stores w_mid and h_mid).
template <typename Real, typename Trace>
void ProximalGTDLambda<Real, Trace>::do_update(const Transition& t,
                                               std::span<const double> cumulant,
                                               std::span<const double> terminal) {
  auto& w = this->w_;
  auto& h = this->h_;
  const std::size_t K = w.n_demons();
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w.x_tp1 - w.x_t   (thesis eq. 5.4)
  kernels::dot(w, t.x_t, v_t_.data());
  kernels::dot(w, t.x_tp1, v_tp1_.data());
  kernels::td_errors(cumulant, terminal, t.gamma_tp1, v_t_.data(), v_tp1_.data(), delta_.data());
  // z_t = rho_t (gamma_t lambda z_{t-1} + x_t)   (thesis eq. 5.4)
  z_.scale(t.rho_t * t.gamma_t * t.lambda);
  z_.add(t.x_t, t.rho_t);
  kernels::dot_trace(h, z_, zh_.data());  // z_t.h
  kernels::dot(h, t.x_t, hx_.data());     // x_t.h
  const double zx = z_.dot(t.x_t);
  const double zxp = z_.dot(t.x_tp1);
  const double zz = trace_squared_norm(z_);
  const double xx = t.x_t.squared_norm();
  const double xpxp = t.x_tp1.squared_norm();
  const double xxp = sparse_dot(t.x_t, t.x_tp1, scatter_);
  const double g_corr = t.gamma_tp1 * (1.0 - t.lambda);  // gamma_tp1 (1 - lambda)
  for (std::size_t k = 0; k < K; ++k) {
    // w_mid = w + alpha (delta_t z_t - gamma_tp1 (1 - lambda) (z_t.h) x_tp1)   (thesis eq. 5.4)
    const double a_w = alpha_ * delta_[k];
    const double b_w = -alpha_ * g_corr * zh_[k];
    const double w_mid_x_t = v_t_[k] + a_w * zx + b_w * xxp;
    const double w_mid_x_tp1 = v_tp1_[k] + a_w * zxp + b_w * xpxp;
    // delta_mid = C + (1 - gamma_tp1) Z + gamma_tp1 w_mid.x_tp1 - w_mid.x_t   (thesis eq. 5.4)
    delta_mid_[k] =
        cumulant[k] + (1.0 - t.gamma_tp1) * terminal[k] + t.gamma_tp1 * w_mid_x_tp1 - w_mid_x_t;
    // h_mid = h + alpha_h (delta_t z_t - (x_t.h) x_t)   (thesis eq. 5.4)
    const double a_h = alpha_h_ * delta_[k];
    const double b_h = -alpha_h_ * hx_[k];
    zh_mid_[k] = zh_[k] + a_h * zz + b_h * zx;
    hx_mid_[k] = hx_[k] + a_h * zx + b_h * xx;
  }
  // w += alpha (delta_mid z_t - gamma_tp1 (1 - lambda) (z_t.h_mid) x_tp1)   (thesis eq. 5.4)
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_ * delta_mid_[k];
  kernels::axpy_trace(w, z_, coef_.data());
  for (std::size_t k = 0; k < K; ++k) coef_[k] = -alpha_ * g_corr * zh_mid_[k];
  kernels::axpy(w, t.x_tp1, coef_.data());
  // h += alpha_h (delta_mid z_t - (x_t.h_mid) x_t)   (thesis eq. 5.4)
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_h_ * delta_mid_[k];
  kernels::axpy_trace(h, z_, coef_.data());
  for (std::size_t k = 0; k < K; ++k) coef_[k] = -alpha_h_ * hx_mid_[k];
  kernels::axpy(h, t.x_t, coef_.data());
}

template <typename Real, typename Trace>
double ProximalGTDLambda<Real, Trace>::max_abs_touched(const Transition& t) const {
  return kernels::max_abs_touched(this->w_, this->h_, z_, t.x_t, t.x_tp1);
}

template <typename Real, typename Trace>
void ProximalGTDLambda<Real, Trace>::visit_state(StateVisitor& v) {
  PredictionLearner<Real>::visit_state(v);
  z_.visit_state(v, "z");
  this->visit_h(v);
}

HORDE_INSTANTIATE_PREDICTION_LEARNER(ProximalGTDLambda);

}  // namespace horde
