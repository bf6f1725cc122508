// True online TD(lambda), in its off-policy form: TD(lambda) with a dutch
// trace and one extra correction term, so that its weights equal those of the
// online lambda-return algorithm (the "true online" forward view) at every
// step, not only for small step sizes (van Seijen & Sutton 2014, ICML;
// van Seijen, Mahmood, Pilarski, Machado & Sutton 2016, JMLR 17,
// "True Online Temporal-Difference Learning"; off-policy, with
// per-decision importance sampling: van Hasselt, Mahmood & Sutton 2014,
// "Off-policy TD(lambda) with a true online equivalence", UAI, which is
// true online GTD(lambda) without its gradient correction).
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w_t.x_{t+1} - w_t.x_t
//   e_t     = rho_t (gamma_t lambda e_{t-1} + alpha (1 - rho_t gamma_t lambda e_{t-1}.x_t) x_t)
//   w_{t+1} = w_t + delta_t e_t + (w_t.x_t - w_{t-1}.x_t) (e_t - alpha rho_t x_t)
//
// With rho = 1 this is the on-policy algorithm of van Seijen & Sutton; with
// lambda = 0 it is TD(0) exactly. The trace is stored without its step size,
// e = alpha e_hat (as the JMLR paper writes it), so that a sparse trace's
// threshold keeps its meaning (an entry below it would move a weight by less
// than threshold * |alpha delta|):
//
//   e_hat_t = rho_t (gamma_t lambda e_hat_{t-1}
//                    + (1 - alpha rho_t gamma_t lambda e_hat_{t-1}.x_t) x_t)
//   w_{t+1} = w_t + alpha (delta_t + V - V_old) e_hat_t - alpha rho_t (V - V_old) x_t
//
// with V = w_t.x_t and V_old = w_{t-1}.x_t, the previous step's w.x_{t+1}
// before its update (kept per demon). REQUIRES: consecutive updates chain,
// the x_t of one step being the x_tp1 of the step before, except after an
// episode start (gamma_t = 0) or reset_traces(), where V_old plays no part.
//
//   horde::TrueOnlineTDLambda<double, horde::SparseTrace> totd(n, 1, {.alpha = 0.1}, {});
//   totd.update(transition, cumulant);
#ifndef HORDE_LEARNERS_TRUE_ONLINE_TD_LAMBDA_H_
#define HORDE_LEARNERS_TRUE_ONLINE_TD_LAMBDA_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class TrueOnlineTDLambda final : public PredictionLearner<Real> {
 public:
  // Reads params.alpha.
  TrueOnlineTDLambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
                     const TraceOptions& trace);

  void reset_traces() override;
  std::string_view name() const override { return "totd"; }
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then e_hat, e_is_zero, v_old.
  void visit_state(StateVisitor& v) override;

  // The dutch trace without its step size: e_hat = e / alpha.
  const Trace& trace() const { return e_hat_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;

  double alpha_;
  Trace e_hat_;
  bool e_is_zero_ = true;      // e_{t-1} = 0 (start, reset, or rho_{t-1} = 0)
  std::vector<double> v_old_;  // (n_demons) w_{t-1}.x_t, carried between steps
  std::vector<double> v_t_, v_tp1_, delta_, dv_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_TRUE_ONLINE_TD_LAMBDA_H_
