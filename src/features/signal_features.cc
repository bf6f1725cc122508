#include "horde/features/signal_features.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace horde {

Result<SignalFeatures> SignalFeatures::create(const SignalFeaturesConfig& config) {
  if (config.indices.empty())
    return Status::InvalidArgument("signal features: expected at least one input");
  std::set<std::size_t> seen;
  for (std::size_t i : config.indices)
    if (!seen.insert(i).second)
      return Status::InvalidArgument("signal features: input " + std::to_string(i) +
                                     " is listed twice");
  return SignalFeatures(config.indices);
}

std::size_t SignalFeatures::min_inputs() const {
  return *std::max_element(indices_.begin(), indices_.end()) + 1;
}

bool SignalFeatures::append(std::span<const double> inputs, FeatureIndex offset, SparseVector* x,
                            FeatureDiagnostics* diagnostics) const {
  bool healthy = true;
  for (std::size_t j = 0; j < indices_.size(); ++j) {
    const double v = inputs[indices_[j]];
    if (!std::isfinite(v)) {
      ++diagnostics->non_finite_inputs;
      healthy = false;
      continue;
    }
    if (v != 0.0) x->push_back(offset + static_cast<FeatureIndex>(j), v);
  }
  return healthy;
}

}  // namespace horde
