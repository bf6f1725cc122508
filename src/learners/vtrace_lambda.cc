#include "horde/learners/vtrace_lambda.h"

#include <algorithm>

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {

template <typename Real, typename Trace>
VTraceLambda<Real, Trace>::VTraceLambda(std::size_t n_features, std::size_t n_demons,
                                        const LearnerParams& params, const TraceOptions& trace)
    : PredictionLearner<Real>(n_features, n_demons),
      alpha_(params.alpha),
      rho_bar_(params.rho_bar),
      c_bar_(params.c_bar),
      z_(n_features, trace),
      v_t_(n_demons),
      v_tp1_(n_demons),
      delta_(n_demons),
      coef_(n_demons) {}

template <typename Real, typename Trace>
void VTraceLambda<Real, Trace>::do_update(const Transition& t, std::span<const double> cumulant,
                                          std::span<const double> terminal) {
  auto& w = this->w_;
  const std::size_t K = w.n_demons();
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w.x_tp1 - w.x_t
  kernels::dot(w, t.x_t, v_t_.data());
  kernels::dot(w, t.x_tp1, v_tp1_.data());
  kernels::td_errors(cumulant, terminal, t.gamma_tp1, v_t_.data(), v_tp1_.data(), delta_.data());
  // z_t = gamma_t lambda min(rho_{t-1}, c_bar) z_{t-1} + x_t   (Espeholt et al. 2018, eq. 1)
  z_.scale(t.gamma_t * t.lambda * std::min(rho_tm1_, c_bar_));
  z_.add(t.x_t, 1.0);
  // w += alpha min(rho_t, rho_bar) delta_t z_t
  const double c = alpha_ * std::min(t.rho_t, rho_bar_);
  for (std::size_t k = 0; k < K; ++k) coef_[k] = c * delta_[k];
  kernels::axpy_trace(w, z_, coef_.data());
  rho_tm1_ = t.rho_t;
}

template <typename Real, typename Trace>
double VTraceLambda<Real, Trace>::max_abs_touched(const Transition& t) const {
  return kernels::max_abs_touched(this->w_, z_, t.x_t, t.x_tp1);
}

template <typename Real, typename Trace>
void VTraceLambda<Real, Trace>::visit_state(StateVisitor& v) {
  PredictionLearner<Real>::visit_state(v);
  z_.visit_state(v, "z");
  v.visit("rho_tm1", rho_tm1_);
}

HORDE_INSTANTIATE_PREDICTION_LEARNER(VTraceLambda);

}  // namespace horde
