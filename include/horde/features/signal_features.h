// Linear features: the readings themselves, x_j = inputs[index_j], one
// feature per listed input. For learners over raw sensor values (the Lego
// light seeker's action values are linear in its three light readings, seed
// 004) and for problems whose features are given (Baird's counterexample).
//
//   horde::FeatureSetConfig cfg;
//   cfg.num_inputs = 3;
//   cfg.components = {horde::SignalFeaturesConfig{.indices = {0, 1, 2}}};
//
// A reading of exactly 0 is left out (the vector is sparse); a NaN or
// infinite reading is left out and counted in
// FeatureDiagnostics::non_finite_inputs, and append() returns false.
#ifndef HORDE_FEATURES_SIGNAL_FEATURES_H_
#define HORDE_FEATURES_SIGNAL_FEATURES_H_

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "horde/features/feature_diagnostics.h"
#include "horde/features/sparse_vector.h"
#include "horde/util/status.h"

namespace horde {

struct SignalFeaturesConfig {
  std::vector<std::size_t> indices = {};  // positions in the input array; at least one
  std::string name = {};                  // for messages
};

class SignalFeatures {
 public:
  // Checks the config: at least one index, no index twice.
  static Result<SignalFeatures> create(const SignalFeaturesConfig& config);

  std::size_t size() const { return indices_.size(); }
  std::size_t max_active() const { return indices_.size(); }
  // The input array must be at least this long.
  std::size_t min_inputs() const;

  // Appends x[offset + j] = inputs[index_j] for the non-zero finite readings.
  // REQUIRES: inputs.size() >= min_inputs(), diagnostics != nullptr.
  bool append(std::span<const double> inputs, FeatureIndex offset, SparseVector* x,
              FeatureDiagnostics* diagnostics) const;

 private:
  explicit SignalFeatures(std::vector<std::size_t> indices) : indices_(std::move(indices)) {}
  std::vector<std::size_t> indices_;
};

}  // namespace horde

#endif  // HORDE_FEATURES_SIGNAL_FEATURES_H_
