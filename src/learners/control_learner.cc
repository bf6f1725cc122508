#include "horde/learners/control_learner.h"

#include <algorithm>
#include <array>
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
  // q in chunks on the stack: no allocation, and no scratch member that two
  // const calls could share. Each chunk's winner meets the best so far in
  // argmax too, the earlier first, so ties still go to the lowest index.
  constexpr std::size_t kChunk = 16;
  std::array<double, kChunk> q;
  std::size_t best = 0;
  double q_best = 0.0;
  for (std::size_t start = 0; start < phi.size(); start += kChunk) {
    const std::size_t n = std::min(kChunk, phi.size() - start);
    kernels::action_values(w_, phi.subspan(start, n), q.data());
    const std::size_t a = argmax(std::span<const double>(q.data(), n));
    const double pair[2] = {q_best, q[a]};
    if (start == 0 || argmax(pair) == 1) {
      best = start + a;
      q_best = q[a];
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
