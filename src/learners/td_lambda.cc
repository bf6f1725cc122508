#include "horde/learners/td_lambda.h"

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {

template <typename Real, typename Trace>
TDLambda<Real, Trace>::TDLambda(std::size_t n_features, std::size_t n_demons,
                                const LearnerParams& params, const TraceOptions& trace)
    : PredictionLearner<Real>(n_features, n_demons),
      alpha_(params.alpha),
      z_(n_features, trace),
      v_t_(n_demons),
      v_tp1_(n_demons),
      delta_(n_demons),
      coef_(n_demons) {}

template <typename Real, typename Trace>
void TDLambda<Real, Trace>::do_update(const Transition& t, std::span<const double> cumulant,
                                      std::span<const double> terminal) {
  auto& w = this->w_;
  const std::size_t K = w.n_demons();
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w.x_tp1 - w.x_t
  kernels::dot(w, t.x_t, v_t_.data());
  kernels::dot(w, t.x_tp1, v_tp1_.data());
  kernels::td_errors(cumulant, terminal, t.gamma_tp1, v_t_.data(), v_tp1_.data(), delta_.data());
  // z_t = rho_t (gamma_t lambda z_{t-1} + x_t)
  z_.scale(t.rho_t * t.gamma_t * t.lambda);
  z_.add(t.x_t, t.rho_t);
  // w += alpha delta_t z_t
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_ * delta_[k];
  kernels::axpy_trace(w, z_, coef_.data());
}

template <typename Real, typename Trace>
double TDLambda<Real, Trace>::max_abs_touched(const Transition& t) const {
  return kernels::max_abs_touched(this->w_, z_, t.x_t, t.x_tp1);
}

template <typename Real, typename Trace>
void TDLambda<Real, Trace>::visit_state(StateVisitor& v) {
  PredictionLearner<Real>::visit_state(v);
  z_.visit_state(v, "z");
}

HORDE_INSTANTIATE_PREDICTION_LEARNER(TDLambda);

}  // namespace horde
