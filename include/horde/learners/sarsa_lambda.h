// Sarsa(lambda) with linear function approximation and accumulating traces
// (Rummery & Niranjan 1994; Sutton & Barto 2018, section 12.7): on-policy
// control, learning the values of the policy that picks the actions.
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.phi(S_{t+1}, A_{t+1})
//             - w.phi(S_t, A_t)
//   e_t     = gamma_t lambda e_{t-1} + phi(S_t, A_t)
//   w      += alpha delta_t e_t
//
// A_{t+1} is the transition's a_tp1, which the caller has chosen already. On
// policy: b_t and pi_t are not read.
#ifndef HORDE_LEARNERS_SARSA_LAMBDA_H_
#define HORDE_LEARNERS_SARSA_LAMBDA_H_

#include "horde/learners/control_learner.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class SarsaLambda final : public ControlLearner<Real> {
 public:
  // Reads params.alpha.
  SarsaLambda(std::size_t n_features, std::size_t n_actions, const LearnerParams& params,
              const TraceOptions& trace);

  void reset_traces() override { e_.clear(); }
  std::string_view name() const override { return "sarsa"; }
  double max_abs_touched(const ActionTransition& t) const override;
  // The base's w, then e.
  void visit_state(StateVisitor& v) override;

  const Trace& trace() const { return e_; }

 private:
  void do_update(const ActionTransition& t, double cumulant, double terminal) override;

  double alpha_;
  Trace e_;
};

}  // namespace horde

#endif  // HORDE_LEARNERS_SARSA_LAMBDA_H_
