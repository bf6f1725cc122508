#include "horde/learners/htd_lambda.h"

#include <algorithm>

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {

template <typename Real, typename Trace>
HTDLambda<Real, Trace>::HTDLambda(std::size_t n_features, std::size_t n_demons,
                                  const LearnerParams& params, const TraceOptions& trace)
    : WithSecondWeights<PredictionLearner, Real>(n_features, n_demons),
      alpha_(params.alpha),
      alpha_h_(params.alpha_h),
      z_(n_features, trace),
      z_b_(n_features, trace),
      v_t_(n_demons),
      v_tp1_(n_demons),
      delta_(n_demons),
      zh_(n_demons),
      zbh_(n_demons),
      coef_(n_demons) {}

template <typename Real, typename Trace>
void HTDLambda<Real, Trace>::do_update(const Transition& t, std::span<const double> cumulant,
                                       std::span<const double> terminal) {
  auto& w = this->w_;
  auto& h = this->h_;
  const std::size_t K = w.n_demons();
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w.x_tp1 - w.x_t   (thesis eq. 5.3)
  kernels::dot(w, t.x_t, v_t_.data());
  kernels::dot(w, t.x_tp1, v_tp1_.data());
  kernels::td_errors(cumulant, terminal, t.gamma_tp1, v_t_.data(), v_tp1_.data(), delta_.data());
  // z_t = rho_t (gamma_t lambda z_{t-1} + x_t)   (thesis eq. 5.3)
  z_.scale(t.rho_t * t.gamma_t * t.lambda);
  z_.add(t.x_t, t.rho_t);
  // z_b_t = gamma_t lambda z_b_{t-1} + x_t   (thesis eq. 5.3, z^mu)
  z_b_.scale(t.gamma_t * t.lambda);
  z_b_.add(t.x_t, 1.0);
  // Both updates use the old h.
  kernels::dot_trace(h, z_, zh_.data());     // z_t.h
  kernels::dot_trace(h, z_b_, zbh_.data());  // z_b_t.h
  // w += alpha (delta_t z_t + (x_t - gamma_tp1 x_tp1) ((z_t - z_b_t).h))
  //   (thesis eq. 5.3 with the sign of the correction corrected to plus)
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_ * delta_[k];
  kernels::axpy_trace(w, z_, coef_.data());
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_ * (zh_[k] - zbh_[k]);
  kernels::axpy(w, t.x_t, coef_.data());
  for (std::size_t k = 0; k < K; ++k) coef_[k] = -alpha_ * t.gamma_tp1 * (zh_[k] - zbh_[k]);
  kernels::axpy(w, t.x_tp1, coef_.data());
  // h += alpha_h (delta_t z_t - (x_t - gamma_tp1 x_tp1) (z_b_t.h))   (thesis eq. 5.3)
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_h_ * delta_[k];
  kernels::axpy_trace(h, z_, coef_.data());
  for (std::size_t k = 0; k < K; ++k) coef_[k] = -alpha_h_ * zbh_[k];
  kernels::axpy(h, t.x_t, coef_.data());
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_h_ * t.gamma_tp1 * zbh_[k];
  kernels::axpy(h, t.x_tp1, coef_.data());
}

template <typename Real, typename Trace>
double HTDLambda<Real, Trace>::max_abs_touched(const Transition& t) const {
  // Both updates reach only z's entries, x_t and x_tp1 (z_b enters through a dot product).
  return kernels::max_abs_touched(this->w_, this->h_, z_, t.x_t, t.x_tp1);
}

template <typename Real, typename Trace>
void HTDLambda<Real, Trace>::visit_state(StateVisitor& v) {
  PredictionLearner<Real>::visit_state(v);
  z_.visit_state(v, "z");
  z_b_.visit_state(v, "z_b");
  this->visit_h(v);
}

HORDE_INSTANTIATE_PREDICTION_LEARNER(HTDLambda);

}  // namespace horde
