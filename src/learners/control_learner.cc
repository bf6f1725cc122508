#include "horde/learners/control_learner.h"

#include <cassert>

#include "horde/state/state_visitor.h"
#include "learners/control_kernels.h"

namespace horde {

template <typename Real>
void ControlLearner<Real>::action_values(std::span<const SparseView> phi,
                                         std::span<double> q) const {
  assert(phi.size() == n_actions_ && q.size() == n_actions_);
  kernels::action_values(w_, phi, q.data());
}

template <typename Real>
std::size_t ControlLearner<Real>::greedy_action(std::span<const SparseView> phi) const {
  assert(phi.size() == n_actions_);
  // The same rule as kernels::argmax, without scratch: lowest index on ties.
  std::size_t best = 0;
  double q_best = 0.0;
  for (std::size_t a = 0; a < phi.size(); ++a) {
    double q = 0.0;
    kernels::dot(w_, phi[a], &q);
    if (a == 0 || q > q_best || (q_best != q_best && q == q)) {
      best = a;
      q_best = q;
    }
  }
  return best;
}

template <typename Real>
void ControlLearner<Real>::visit_state(StateVisitor& v) {
  v.visit("w", w_.data());
}

template class ControlLearner<float>;
template class ControlLearner<double>;

}  // namespace horde
