// Q-learning with linear function approximation (Watkins 1989; thesis eq.
// 2.4): one-step off-policy control towards the greedy policy. It can diverge
// with function approximation; it is the baseline of the control learners.
//
//   A*_{t+1} = argmax_a w.phi(S_{t+1}, a)
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.phi(S_{t+1}, A*_{t+1})
//             - w.phi(S_t, A_t)
//   w      += alpha delta_t phi(S_t, A_t)
//
// The argmax uses the weights before the update, lowest index on ties. It
// reads neither lambda nor b_t: the update is the same whatever the behaviour.
#ifndef HORDE_LEARNERS_Q_LEARNING_H_
#define HORDE_LEARNERS_Q_LEARNING_H_

#include "horde/learners/control_learner.h"

namespace horde {

template <typename Real>
class QLearning final : public ControlLearner<Real> {
 public:
  // Reads params.alpha.
  QLearning(std::size_t n_features, std::size_t n_actions, const LearnerParams& params);

  void reset_traces() override {}
  std::string_view name() const override { return "q"; }
  double max_abs_touched(const ActionTransition& t) const override;
  // Only w: a one-step learner keeps nothing else between updates.
  void visit_state(StateVisitor& v) override;

 private:
  void do_update(const ActionTransition& t, double cumulant, double terminal) override;

  double alpha_;
};

}  // namespace horde

#endif  // HORDE_LEARNERS_Q_LEARNING_H_
