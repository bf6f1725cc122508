#include "experiments/action_values.h"

#include <utility>

#include "horde/util/argmax.h"

namespace horde::experiments {

Result<ActionValues> ActionValues::create(const FeatureSet& mirror, const std::vector<bool>& shared,
                                          std::size_t n_actions) {
  Result<StateActionFeatures> phi = StateActionFeatures::create(mirror, shared, n_actions);
  if (!phi.ok()) return phi.status();
  return ActionValues(std::move(phi).value());
}

ActionValues::ActionValues(StateActionFeatures phi)
    : phi_(std::move(phi)), q_(phi_.n_actions(), 0.0) {}

void ActionValues::compute(SparseView x, std::span<const double> w, std::span<double> q) {
  phi_.stack(x);
  for (std::size_t a = 0; a < phi_.n_actions(); ++a) q[a] = phi_.phi(a).dot(w);
}

std::size_t ActionValues::greedy(SparseView x, std::span<const double> w) {
  compute(x, w, q_);
  return argmax(q_);
}

}  // namespace horde::experiments
