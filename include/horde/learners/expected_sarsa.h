// Expected Sarsa with linear function approximation (van Seijen et al. 2009;
// Sutton & Barto 2018, section 6.6): one-step control that bootstraps from the
// expectation of the next action value under an epsilon-greedy target.
//
//   A*_{t+1}       = argmax_a w.phi(S_{t+1}, a)   (lowest index on ties)
//   pi(a|S_{t+1})  = epsilon / |A| + (1 - epsilon) 1[a = A*_{t+1}]
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1}
//             + gamma_{t+1} sum_a pi(a|S_{t+1}) w.phi(S_{t+1}, a) - w.phi(S_t, A_t)
//   w      += alpha delta_t phi(S_t, A_t)
//
// The target is the epsilon-greedy policy of the weights before the update.
// With the behaviour epsilon-greedy with the same epsilon it is on-policy;
// with epsilon = 0 it is Q-learning. It reads neither lambda nor b_t.
#ifndef HORDE_LEARNERS_EXPECTED_SARSA_H_
#define HORDE_LEARNERS_EXPECTED_SARSA_H_

#include "horde/learners/control_learner.h"

namespace horde {

template <typename Real>
class ExpectedSarsa final : public ControlLearner<Real> {
 public:
  // Reads params.alpha and params.epsilon.
  ExpectedSarsa(std::size_t n_features, std::size_t n_actions, const LearnerParams& params);

  void reset_traces() override {}
  std::string_view name() const override { return "expected-sarsa"; }
  double max_abs_touched(const ActionTransition& t) const override;
  // Only w: a one-step learner keeps nothing else between updates.
  void visit_state(StateVisitor& v) override;

 private:
  void do_update(const ActionTransition& t, double cumulant, double terminal) override;

  double alpha_, epsilon_;
};

}  // namespace horde

#endif  // HORDE_LEARNERS_EXPECTED_SARSA_H_
