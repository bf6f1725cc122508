// FeatureSet: the feature vector x(s) of one state, made by concatenating
// components (tile coders, a bias, the last action) at fixed index offsets.
//
// Component c owns the indices [offset(c), offset(c) + component_size(c));
// size() is their sum and max_active() the sum of the components' most active
// features, so a caller can preallocate a SparseVector once and compute() into
// it every step without allocating. The config is plain data (the horde file's
// [[features]] tables become one; docs/horde-file.md).
//
//   horde::FeatureSetConfig cfg;
//   cfg.num_inputs = 4;
//   horde::TileCoderConfig light;
//   for (std::size_t k = 0; k < 4; ++k)
//     light.inputs.push_back({.index = k, .min = 0, .max = 1023, .tiles = 8});
//   light.num_tilings = 32;
//   light.layout = horde::TilingLayout::kIndependent;
//   cfg.components = {light, horde::BiasConfig{}};
//   horde::FeatureSet fs = horde::FeatureSet::create(cfg).value();
//   horde::SparseVector x = fs.make_vector();   // capacity max_active() = 129
//   bool healthy = fs.compute(readings, &x);    // x = x(s)
//
// Health: compute() returns false when it had to leave features out (a
// non-finite reading, an out-of-range last action) and counts why in
// diagnostics(); see tile_coder.h for exactly which tilings are dropped.
// A FeatureSet with an IHT-backed tile coder holds state (the IHT grows as
// tiles are seen), so compute() is not const.
#ifndef HORDE_FEATURES_FEATURE_SET_H_
#define HORDE_FEATURES_FEATURE_SET_H_

#include <cstddef>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "horde/features/action_features.h"
#include "horde/features/bias.h"
#include "horde/features/feature_diagnostics.h"
#include "horde/features/signal_features.h"
#include "horde/features/sparse_vector.h"
#include "horde/features/tile_coder.h"
#include "horde/util/status.h"

namespace horde {

// The spec of one component of a feature set.
using FeatureComponentConfig =
    std::variant<TileCoderConfig, BiasConfig, LastActionConfig, SignalFeaturesConfig>;

// The spec of a feature set: its components, in index order.
struct FeatureSetConfig {
  std::string name = {};       // for messages
  std::size_t num_inputs = 0;  // the length of the input array compute() reads
  std::vector<FeatureComponentConfig> components = {};  // at least one
};

class FeatureSet {
 public:
  // Checks the config (each component's, every input index < num_inputs, the
  // total size fits a FeatureIndex) and builds the set.
  static Result<FeatureSet> create(const FeatureSetConfig& config);

  // The number of features: the sum of the component sizes.
  std::size_t size() const { return offsets_.back(); }
  // The most features active at once; active features may be fewer when a
  // component drops some (no previous action, non-finite readings, merged
  // collisions).
  std::size_t max_active() const { return max_active_; }
  std::size_t num_inputs() const { return num_inputs_; }
  std::size_t num_components() const { return components_.size(); }
  // The first index of component c. REQUIRES: c < num_components().
  FeatureIndex offset(std::size_t c) const { return static_cast<FeatureIndex>(offsets_[c]); }
  // The number of features of component c. REQUIRES: c < num_components().
  std::size_t component_size(std::size_t c) const { return offsets_[c + 1] - offsets_[c]; }
  // The tile coder that is component c, or nullptr if c is another kind.
  const TileCoder* tile_coder(std::size_t c) const;
  TileCoder* mutable_tile_coder(std::size_t c);

  // An empty vector with room for max_active() features.
  SparseVector make_vector() const { return SparseVector(max_active_); }

  // Computes x(s) into x (cleared first) from the readings `inputs` and the
  // previous action (kNoAction before the first one). Returns true when every
  // component produced all its features. Allocates nothing if
  // x->capacity() >= max_active() and every IHT tile has been seen.
  // REQUIRES: inputs.size() >= num_inputs(), x != nullptr.
  bool compute(std::span<const double> inputs, int last_action, SparseVector* x);
  // compute() with no previous action, for sets without a last-action
  // component.
  bool compute(std::span<const double> inputs, SparseVector* x) {
    return compute(inputs, kNoAction, x);
  }

  // What went wrong, and was recovered, in every compute() so far.
  const FeatureDiagnostics& diagnostics() const { return diagnostics_; }

  // Shows the set's state to v, which saves or loads it (state/state_visitor.h):
  // the IHT of each IHT-backed tile coder, as "c<component>/iht_keys",
  // "c<component>/iht_lengths" and "c<component>/iht_overfull" (see
  // TileCoder::visit_state), and the diagnostics counters as "diagnostics"
  // (computes, degraded_computes, non_finite_inputs, merged_tiles,
  // invalid_actions). Hashed coders, the bias and the last action have no
  // state. Load into a set made from the same config.
  void visit_state(StateVisitor& v);

 private:
  using Component = std::variant<TileCoder, BiasFeature, LastActionFeature, SignalFeatures>;
  FeatureSet() = default;

  std::size_t num_inputs_ = 0;
  std::size_t max_active_ = 0;
  std::vector<Component> components_;
  std::vector<std::size_t> offsets_;  // (components + 1): where each starts; back() = size
  FeatureDiagnostics diagnostics_;
};

}  // namespace horde

#endif  // HORDE_FEATURES_FEATURE_SET_H_
