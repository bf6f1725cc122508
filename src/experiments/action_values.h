// q(s, .) of a control demon of a running Horde, rebuilt outside the engine
// for a test of its greedy policy. The engine exposes max_a q(s, a)
// (Horde::values()), not the per-action values a greedy policy needs, so they
// are recomputed from the demon's weights (Horde::weights) and a mirror of the
// engine's feature set: a FeatureSet built from the same config and fed the
// same signals in the same order, so that its tile coder's IHT hands out the
// same indices as the engine's. phi(s, a) is stacked from the mirror's x(s)
// as the engine stacks it (StateActionFeatures), and the greedy action is the
// engine's argmax.
//
//   auto q = ActionValues::create(mirror, spec.feature_sets[k].shared, 3).value();
//   mirror.compute(signals, last_action, &x);
//   std::size_t a = q.greedy(x.view(), horde.weights(d));
#ifndef HORDE_SRC_EXPERIMENTS_ACTION_VALUES_H_
#define HORDE_SRC_EXPERIMENTS_ACTION_VALUES_H_

#include <cstddef>
#include <span>
#include <vector>

#include "horde/features/feature_set.h"
#include "horde/features/sparse_vector.h"
#include "horde/features/state_action_features.h"
#include "horde/util/status.h"

namespace horde::experiments {

class ActionValues {
 public:
  // For x(s) of `mirror` (components marked `shared` are the same in every
  // phi(s, a)) and n actions.
  static Result<ActionValues> create(const FeatureSet& mirror, const std::vector<bool>& shared,
                                     std::size_t n_actions);

  // q(s, a) = w . phi(s, a) for every action a, into q (n_actions).
  // REQUIRES: w.size() == the length of phi(s, a).
  void compute(SparseView x, std::span<const double> w, std::span<double> q);
  // The greedy action in those values (lowest index among ties).
  std::size_t greedy(SparseView x, std::span<const double> w);

 private:
  explicit ActionValues(StateActionFeatures phi);
  StateActionFeatures phi_;
  std::vector<double> q_;  // scratch for greedy()
};

}  // namespace horde::experiments

#endif  // HORDE_SRC_EXPERIMENTS_ACTION_VALUES_H_
