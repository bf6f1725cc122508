// phi(s, a) from x(s): the state-action features of an action-value demon,
// made from its feature set the one way the engine and every experiment make
// them (docs/horde-file.md, "shared").
//
// A feature set's components are either per action or shared. The per-action
// components of x(s), in their order, are copied into one block per action;
// the shared components (a bias, the last action) follow the blocks, the same
// for every action (ActionStacker). So with a feature set of per-action size
// n_state, shared size n_shared and n actions, phi has n * n_state + n_shared
// features.
//
//   auto sa = horde::StateActionFeatures::create(set, {false, true}, 3).value();
//   set.compute(signals, last_action, &x);
//   sa.stack(x.view());
//   for (std::size_t a = 0; a < 3; ++a) q[a] = dot(w, sa.phi(a));
#ifndef HORDE_FEATURES_STATE_ACTION_FEATURES_H_
#define HORDE_FEATURES_STATE_ACTION_FEATURES_H_

#include <cstddef>
#include <span>
#include <vector>

#include "horde/features/action_features.h"
#include "horde/features/feature_set.h"
#include "horde/features/sparse_vector.h"
#include "horde/util/status.h"

namespace horde {

class StateActionFeatures {
 public:
  // `shared[c]` says whether component c of `set` is shared (components past
  // the end of `shared` are per action). Errors: no actions, or a size that
  // does not fit a FeatureIndex.
  static Result<StateActionFeatures> create(const FeatureSet& set, const std::vector<bool>& shared,
                                            std::size_t n_actions);

  // The length of phi(s, a).
  std::size_t size() const { return stacker_.size(); }
  // The most features active in one phi(s, a).
  std::size_t max_active() const { return stacker_.max_active(); }
  std::size_t n_actions() const { return phi_.size(); }

  // Splits x(s) into its per-action and shared parts and stacks phi(s, a) for
  // every action. Allocates nothing. REQUIRES: x was computed by the feature
  // set this was made from.
  void stack(SparseView x);
  // phi(s, a) of the last stack(), for one action or all of them; valid until
  // the next stack().
  SparseView phi(std::size_t a) const { return phi_[a]; }
  std::span<const SparseView> phis() const { return phi_; }

 private:
  StateActionFeatures(std::vector<bool> shared, std::vector<FeatureIndex> begin,
                      std::vector<FeatureIndex> end, std::vector<FeatureIndex> new_offset,
                      ActionStacker stacker, std::size_t max_active, std::size_t n_actions);

  // Per component c: shared or not, its range [begin, end) in x(s) and its
  // offset in the per-action or the shared part.
  std::vector<bool> shared_;
  std::vector<FeatureIndex> begin_, end_, new_offset_;
  ActionStacker stacker_;
  SparseVector x_state_, x_shared_;  // scratch for the split
  std::vector<SparseView> phi_;      // (n_actions) views into stacker_
};

}  // namespace horde

#endif  // HORDE_FEATURES_STATE_ACTION_FEATURES_H_
