#include "horde/learners/etd_lambda.h"

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {

template <typename Real, typename Trace>
ETDLambda<Real, Trace>::ETDLambda(std::size_t n_features, std::size_t n_demons,
                                  const LearnerParams& params, const TraceOptions& trace)
    : PredictionLearner<Real>(n_features, n_demons),
      alpha_(params.alpha),
      z_(n_features, trace),
      v_t_(n_demons),
      v_tp1_(n_demons),
      delta_(n_demons),
      coef_(n_demons) {}

template <typename Real, typename Trace>
void ETDLambda<Real, Trace>::do_update(const Transition& t, std::span<const double> cumulant,
                                       std::span<const double> terminal) {
  auto& w = this->w_;
  const std::size_t K = w.n_demons();
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w.x_tp1 - w.x_t   (thesis eq. 5.6)
  kernels::dot(w, t.x_t, v_t_.data());
  kernels::dot(w, t.x_tp1, v_tp1_.data());
  kernels::td_errors(cumulant, terminal, t.gamma_tp1, v_t_.data(), v_tp1_.data(), delta_.data());
  // F_t = rho_{t-1} gamma_t F_{t-1} + I_t   (thesis eq. 5.6)
  F_ = rho_tm1_ * t.gamma_t * F_ + t.interest;
  // M_t = lambda I_t + (1 - lambda) F_t   (thesis eq. 5.6)
  const double M_t = t.lambda * t.interest + (1.0 - t.lambda) * F_;
  // z_t = rho_t (gamma_t lambda z_{t-1} + M_t x_t)   (thesis eq. 5.6)
  z_.scale(t.rho_t * t.gamma_t * t.lambda);
  z_.add(t.x_t, t.rho_t * M_t);
  // w += alpha delta_t z_t   (thesis eq. 5.6)
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_ * delta_[k];
  kernels::axpy_trace(w, z_, coef_.data());
  rho_tm1_ = t.rho_t;
}

template <typename Real, typename Trace>
double ETDLambda<Real, Trace>::max_abs_touched(const Transition& t) const {
  return kernels::max_abs_touched(this->w_, z_, t.x_t, t.x_tp1);
}

template <typename Real, typename Trace>
void ETDLambda<Real, Trace>::visit_state(StateVisitor& v) {
  PredictionLearner<Real>::visit_state(v);
  z_.visit_state(v, "z");
  v.visit("F", F_);
  v.visit("rho_tm1", rho_tm1_);
}

HORDE_INSTANTIATE_PREDICTION_LEARNER(ETDLambda);

}  // namespace horde
