#include "horde/learners/true_online_gtd_lambda.h"

#include <algorithm>

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {

template <typename Real, typename Trace>
TrueOnlineGTDLambda<Real, Trace>::TrueOnlineGTDLambda(std::size_t n_features, std::size_t n_demons,
                                                      const LearnerParams& params,
                                                      const TraceOptions& trace)
    : WithSecondWeights<PredictionLearner, Real>(n_features, n_demons),
      alpha_(params.alpha),
      alpha_h_(params.alpha_h),
      e_hat_(n_features, trace),
      e_grad_(n_features, trace),
      e_hat_h_(n_features, trace),
      v_old_(n_demons, 0.0),
      v_t_(n_demons),
      v_tp1_(n_demons),
      delta_(n_demons),
      dv_(n_demons),
      hg_(n_demons),
      hx_(n_demons),
      coef_(n_demons) {}

template <typename Real, typename Trace>
void TrueOnlineGTDLambda<Real, Trace>::reset_traces() {
  e_hat_.clear();
  e_grad_.clear();
  e_hat_h_.clear();
  e_is_zero_ = true;
  rho_tm1_ = 1.0;
  std::fill(v_old_.begin(), v_old_.end(), 0.0);
}

template <typename Real, typename Trace>
void TrueOnlineGTDLambda<Real, Trace>::do_update(const Transition& t,
                                                 std::span<const double> cumulant,
                                                 std::span<const double> terminal) {
  auto& w = this->w_;
  auto& h = this->h_;
  const std::size_t K = w.n_demons();
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w_t.x_tp1 - w_t.x_t;  V = w_t.x_t
  kernels::dot(w, t.x_t, v_t_.data());
  kernels::dot(w, t.x_tp1, v_tp1_.data());
  kernels::td_errors(cumulant, terminal, t.gamma_tp1, v_t_.data(), v_tp1_.data(), delta_.data());
  const double gl = t.gamma_t * t.lambda;
  // e_t = rho_t (gamma_t lambda e_{t-1} + alpha (1 - rho_t gamma_t lambda e_{t-1}.x_t) x_t),
  // stored as e_hat = e / alpha (van Hasselt, Mahmood & Sutton 2014). The
  // (V - V_old) term vanishes when rho_t gamma_t lambda = 0 or e_{t-1} = 0.
  const double decay = t.rho_t * gl;
  const bool carry = decay != 0.0 && !e_is_zero_;
  const double ex = carry ? e_hat_.dot(t.x_t) : 0.0;
  e_hat_.scale(decay);
  e_hat_.add(t.x_t, t.rho_t * (1.0 - alpha_ * decay * ex));
  // e_grad_t = rho_t (gamma_t lambda e_grad_{t-1} + x_t)
  e_grad_.scale(decay);
  e_grad_.add(t.x_t, t.rho_t);
  // e_h_t = rho_{t-1} gamma_t lambda e_h_{t-1}
  //         + alpha_h (1 - rho_{t-1} gamma_t lambda x_t.e_h_{t-1}) x_t,
  // stored as e_hat_h = e_h / alpha_h.
  const double decay_h = rho_tm1_ * gl;
  const double ehx = decay_h != 0.0 ? e_hat_h_.dot(t.x_t) : 0.0;
  e_hat_h_.scale(decay_h);
  e_hat_h_.add(t.x_t, 1.0 - alpha_h_ * decay_h * ehx);
  // Both corrections use the old h.
  kernels::dot_trace(h, e_grad_, hg_.data());  // h_t.e_grad_t
  kernels::dot(h, t.x_t, hx_.data());          // x_t.h_t
  // w_{t+1} = w_t + delta_t e_t + (V - V_old) (e_t - alpha rho_t x_t)
  //               - alpha gamma_tp1 (1 - lambda) (h_t.e_grad_t) x_tp1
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
  const double cg = -alpha_ * t.gamma_tp1 * (1.0 - t.lambda);
  for (std::size_t k = 0; k < K; ++k) coef_[k] = cg * hg_[k];
  kernels::axpy(w, t.x_tp1, coef_.data());
  // h_{t+1} = h_t + rho_t delta_t e_h_t - alpha_h (x_t.h_t) x_t
  //         = h_t + alpha_h rho_t delta_t e_hat_h_t - alpha_h (x_t.h_t) x_t
  const double ch = alpha_h_ * t.rho_t;
  for (std::size_t k = 0; k < K; ++k) coef_[k] = ch * delta_[k];
  kernels::axpy_trace(h, e_hat_h_, coef_.data());
  for (std::size_t k = 0; k < K; ++k) coef_[k] = -alpha_h_ * hx_[k];
  kernels::axpy(h, t.x_t, coef_.data());
  // V_old = w_t.x_tp1, the next step's w_{t-1}.x_t.
  std::copy(v_tp1_.begin(), v_tp1_.end(), v_old_.begin());
  e_is_zero_ = t.rho_t == 0.0;
  rho_tm1_ = t.rho_t;
}

template <typename Real, typename Trace>
double TrueOnlineGTDLambda<Real, Trace>::max_abs_touched(const Transition& t) const {
  return std::max({kernels::max_abs_touched(this->w_, e_hat_, t.x_t, t.x_tp1),
                   kernels::max_abs_trace(this->h_, e_hat_h_), kernels::max_abs(this->h_, t.x_t)});
}

template <typename Real, typename Trace>
void TrueOnlineGTDLambda<Real, Trace>::visit_state(StateVisitor& v) {
  PredictionLearner<Real>::visit_state(v);
  e_hat_.visit_state(v, "e_hat");
  e_grad_.visit_state(v, "e_grad");
  e_hat_h_.visit_state(v, "e_hat_h");
  v.visit("e_is_zero", e_is_zero_);
  v.visit("rho_tm1", rho_tm1_);
  this->visit_h(v);
  v.visit("v_old", std::span<double>(v_old_));
}

HORDE_INSTANTIATE_PREDICTION_LEARNER(TrueOnlineGTDLambda);

}  // namespace horde
