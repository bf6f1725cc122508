#include "horde/learners/true_online_td_lambda.h"

#include <algorithm>

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {

template <typename Real, typename Trace>
TrueOnlineTDLambda<Real, Trace>::TrueOnlineTDLambda(std::size_t n_features, std::size_t n_demons,
                                                    const LearnerParams& params,
                                                    const TraceOptions& trace)
    : PredictionLearner<Real>(n_features, n_demons),
      alpha_(params.alpha),
      e_hat_(n_features, trace),
      v_old_(n_demons, 0.0),
      v_t_(n_demons),
      v_tp1_(n_demons),
      delta_(n_demons),
      dv_(n_demons),
      coef_(n_demons) {}

template <typename Real, typename Trace>
void TrueOnlineTDLambda<Real, Trace>::reset_traces() {
  e_hat_.clear();
  e_is_zero_ = true;
  std::fill(v_old_.begin(), v_old_.end(), 0.0);
}

template <typename Real, typename Trace>
void TrueOnlineTDLambda<Real, Trace>::do_update(const Transition& t,
                                                std::span<const double> cumulant,
                                                std::span<const double> terminal) {
  auto& w = this->w_;
  const std::size_t K = w.n_demons();
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w_t.x_tp1 - w_t.x_t;  V = w_t.x_t
  kernels::dot(w, t.x_t, v_t_.data());
  kernels::dot(w, t.x_tp1, v_tp1_.data());
  kernels::td_errors(cumulant, terminal, t.gamma_tp1, v_t_.data(), v_tp1_.data(), delta_.data());
  // Dutch trace, e = alpha e_hat (van Hasselt et al. 2014; van Seijen et al. 2016):
  //   e_t = rho_t (gamma_t lambda e_{t-1} + alpha (1 - rho_t gamma_t lambda e_{t-1}.x_t) x_t)
  //   e_hat_t = rho_t gamma_t lambda e_hat_{t-1}
  //             + rho_t (1 - alpha rho_t gamma_t lambda e_hat_{t-1}.x_t) x_t
  // When rho_t gamma_t lambda = 0 or e_{t-1} = 0, e_t = alpha rho_t x_t and the
  // (V - V_old) term below vanishes: it is skipped, which also makes an
  // episode start independent of the V_old left by the last episode.
  const double decay = t.rho_t * t.gamma_t * t.lambda;
  const bool carry = decay != 0.0 && !e_is_zero_;
  const double ex = carry ? e_hat_.dot(t.x_t) : 0.0;
  e_hat_.scale(decay);
  e_hat_.add(t.x_t, t.rho_t * (1.0 - alpha_ * decay * ex));
  // w_{t+1} = w_t + delta_t e_t + (V - V_old) (e_t - alpha rho_t x_t)
  //         = w_t + alpha (delta_t + V - V_old) e_hat_t - alpha rho_t (V - V_old) x_t
  for (std::size_t k = 0; k < K; ++k) {
    dv_[k] = carry ? v_t_[k] - v_old_[k] : 0.0;
    coef_[k] = alpha_ * (delta_[k] + dv_[k]);
  }
  kernels::axpy_trace(w, e_hat_, coef_.data());
  if (carry) {
    const double c = -alpha_ * t.rho_t;
    for (std::size_t k = 0; k < K; ++k) coef_[k] = c * dv_[k];
    kernels::axpy(w, t.x_t, coef_.data());
  }
  // V_old = w_t.x_tp1, the next step's w_{t-1}.x_t.
  std::copy(v_tp1_.begin(), v_tp1_.end(), v_old_.begin());
  e_is_zero_ = t.rho_t == 0.0;
}

template <typename Real, typename Trace>
double TrueOnlineTDLambda<Real, Trace>::max_abs_touched(const Transition& t) const {
  return kernels::max_abs_touched(this->w_, e_hat_, t.x_t, t.x_tp1);
}

template <typename Real, typename Trace>
void TrueOnlineTDLambda<Real, Trace>::visit_state(StateVisitor& v) {
  PredictionLearner<Real>::visit_state(v);
  e_hat_.visit_state(v, "e_hat");
  v.visit("e_is_zero", e_is_zero_);
  v.visit("v_old", std::span<double>(v_old_));
}

HORDE_INSTANTIATE_PREDICTION_LEARNER(TrueOnlineTDLambda);

}  // namespace horde
