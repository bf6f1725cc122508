// True online GTD(lambda): GTD(lambda) made exactly equivalent to an
// off-policy online forward view, with three traces: a dutch trace e for the
// TD part, an accumulating trace e_grad for the gradient correction, and a
// dutch trace e_h for the second weights h (van Hasselt, Mahmood & Sutton
// 2014, "Off-policy TD(lambda) with a true online equivalence", UAI; the
// algorithm box "true online GTD(lambda)").
//
//   delta_t  = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w_t.x_{t+1} - w_t.x_t
//   e_t      = rho_t (gamma_t lambda e_{t-1} + alpha (1 - rho_t gamma_t lambda e_{t-1}.x_t) x_t)
//   e_grad_t = rho_t (gamma_t lambda e_grad_{t-1} + x_t)
//   e_h_t    = rho_{t-1} gamma_t lambda e_h_{t-1}
//              + alpha_h (1 - rho_{t-1} gamma_t lambda x_t.e_h_{t-1}) x_t
//   w_{t+1}  = w_t + delta_t e_t + (w_t.x_t - w_{t-1}.x_t) (e_t - alpha rho_t x_t)
//              - alpha gamma_{t+1} (1 - lambda) (h_t.e_grad_t) x_{t+1}
//   h_{t+1}  = h_t + rho_t delta_t e_h_t - alpha_h (x_t.h_t) x_t
//
// With alpha_h = 0 and h = 0 it is true online TD(lambda) exactly. As in
// TrueOnlineTDLambda the dutch traces are stored without their step sizes,
// e = alpha e_hat and e_h = alpha_h e_hat_h, so that a sparse trace's
// threshold keeps its meaning and alpha_h = 0 needs no special case:
//
//   e_hat_h_t = rho_{t-1} gamma_t lambda e_hat_h_{t-1}
//               + (1 - alpha_h rho_{t-1} gamma_t lambda x_t.e_hat_h_{t-1}) x_t
//   h_{t+1}   = h_t + alpha_h rho_t delta_t e_hat_h_t - alpha_h (x_t.h_t) x_t
//
// V_old = w_{t-1}.x_t is kept per demon; REQUIRES: consecutive updates chain
// (see true_online_td_lambda.h). rho_{t-1} is the previous step's rho_t.
//
//   horde::LearnerParams p{.alpha = 0.05, .alpha_h = 0.005};
//   horde::TrueOnlineGTDLambda<double, horde::SparseTrace> togtd(n, 1, p, {});
//   togtd.update(transition, cumulant);
#ifndef HORDE_LEARNERS_TRUE_ONLINE_GTD_LAMBDA_H_
#define HORDE_LEARNERS_TRUE_ONLINE_GTD_LAMBDA_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/learners/second_weights.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class TrueOnlineGTDLambda final : public WithSecondWeights<PredictionLearner, Real> {
 public:
  // Reads params.alpha and params.alpha_h.
  TrueOnlineGTDLambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
                      const TraceOptions& trace);

  void reset_traces() override;
  std::string_view name() const override { return "togtd"; }
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then e_hat, e_grad, e_hat_h, e_is_zero, rho_tm1, h, v_old.
  void visit_state(StateVisitor& v) override;

  // The dutch trace of w without its step size: e_hat = e / alpha.
  const Trace& trace() const { return e_hat_; }
  const Trace& grad_trace() const { return e_grad_; }
  // The dutch trace of h without its step size: e_hat_h = e_h / alpha_h.
  const Trace& h_trace() const { return e_hat_h_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;

  double alpha_, alpha_h_;
  Trace e_hat_, e_grad_, e_hat_h_;
  bool e_is_zero_ = true;      // e_{t-1} = 0 (start, reset, or rho_{t-1} = 0)
  double rho_tm1_ = 1.0;       // rho_{t-1} of the previous step
  std::vector<double> v_old_;  // (n_demons) w_{t-1}.x_t, carried between steps
  std::vector<double> v_t_, v_tp1_, delta_, dv_, hg_, hx_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_TRUE_ONLINE_GTD_LAMBDA_H_
