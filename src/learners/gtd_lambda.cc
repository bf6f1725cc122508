#include "horde/learners/gtd_lambda.h"

#include <algorithm>

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {

template <typename Real, typename Trace>
GTDLambda<Real, Trace>::GTDLambda(std::size_t n_features, std::size_t n_demons,
                                  const LearnerParams& params, const TraceOptions& trace)
    : WithSecondWeights<PredictionLearner, Real>(n_features, n_demons),
      alpha_(params.alpha),
      alpha_h_(params.alpha_h),
      z_(n_features, trace),
      v_t_(n_demons),
      v_tp1_(n_demons),
      delta_(n_demons),
      zh_(n_demons),
      hx_(n_demons),
      coef_(n_demons) {}

template <typename Real, typename Trace>
void GTDLambda<Real, Trace>::do_update(const Transition& t, std::span<const double> cumulant,
                                       std::span<const double> terminal) {
  auto& w = this->w_;
  auto& h = this->h_;
  const std::size_t K = w.n_demons();
  kernels::dot(w, t.x_t, v_t_.data());
  kernels::dot(w, t.x_tp1, v_tp1_.data());
  kernels::td_errors(cumulant, terminal, t.gamma_tp1, v_t_.data(), v_tp1_.data(), delta_.data());
  // z_t = rho_t (gamma_t lambda z_{t-1} + x_t)
  z_.scale(t.rho_t * t.gamma_t * t.lambda);
  z_.add(t.x_t, t.rho_t);
  // Both corrections use the old h.
  kernels::dot_trace(h, z_, zh_.data());  // z_t.h
  kernels::dot(h, t.x_t, hx_.data());     // h.x_t
  // w += alpha (delta z - gamma_tp1 (1 - lambda) (z.h) x_tp1)
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_ * delta_[k];
  kernels::axpy_trace(w, z_, coef_.data());
  const double c = -alpha_ * t.gamma_tp1 * (1.0 - t.lambda);
  for (std::size_t k = 0; k < K; ++k) coef_[k] = c * zh_[k];
  kernels::axpy(w, t.x_tp1, coef_.data());
  // h += alpha_h (delta z - (h.x) x)
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_h_ * delta_[k];
  kernels::axpy_trace(h, z_, coef_.data());
  for (std::size_t k = 0; k < K; ++k) coef_[k] = -alpha_h_ * hx_[k];
  kernels::axpy(h, t.x_t, coef_.data());
}

template <typename Real, typename Trace>
double GTDLambda<Real, Trace>::max_abs_touched(const Transition& t) const {
  return kernels::max_abs_touched(this->w_, this->h_, z_, t.x_t, t.x_tp1);
}

template <typename Real, typename Trace>
void GTDLambda<Real, Trace>::visit_state(StateVisitor& v) {
  PredictionLearner<Real>::visit_state(v);
  z_.visit_state(v, "z");
  this->visit_h(v);
}

HORDE_INSTANTIATE_PREDICTION_LEARNER(GTDLambda);

}  // namespace horde
