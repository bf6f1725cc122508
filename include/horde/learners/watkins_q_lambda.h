// Watkins's Q(lambda) with linear function approximation and accumulating
// traces (Watkins 1989; Sutton & Barto 1998, section 7.6; Sutton & Barto
// 2018, section 12.10): Q-learning whose trace carries credit back only as
// long as the behaviour kept taking greedy actions.
//
//   A*_t     = argmax_a w.phi(S_t, a),   A*_{t+1} = argmax_a w.phi(S_{t+1}, a)
//   delta_t  = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.phi(S_{t+1}, A*_{t+1})
//              - w.phi(S_t, A_t)
//   e_t      = gamma_t lambda 1[A_t = A*_t] e_{t-1} + phi(S_t, A_t)
//   w       += alpha delta_t e_t
//
// The order within a step: (1) both argmaxes and delta_t with the weights
// before the update; (2) the old trace is decayed by gamma_t lambda if A_t is
// greedy at S_t and cut to zero if it is not; (3) phi(S_t, A_t) is added;
// (4) w moves along the new trace. Sutton & Barto cut the trace at the end of
// step t-1, after seeing A_t; cutting at the start of step t, as here, is the
// same trace, except that "A_t is greedy" is judged with the weights after
// step t-1's update (theirs: before it), the rule every greedy learner here
// shares. Ties go to the lowest action index (Sutton & Barto: to A_t).
#ifndef HORDE_LEARNERS_WATKINS_Q_LAMBDA_H_
#define HORDE_LEARNERS_WATKINS_Q_LAMBDA_H_

#include "horde/learners/control_learner.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class WatkinsQLambda final : public ControlLearner<Real> {
 public:
  // Reads params.alpha.
  WatkinsQLambda(std::size_t n_features, std::size_t n_actions, const LearnerParams& params,
                 const TraceOptions& trace);

  void reset_traces() override { e_.clear(); }
  std::string_view name() const override { return "watkins-q"; }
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

#endif  // HORDE_LEARNERS_WATKINS_Q_LAMBDA_H_
