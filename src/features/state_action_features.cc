#include "horde/features/state_action_features.h"

#include <algorithm>
#include <utility>

namespace horde {

Result<StateActionFeatures> StateActionFeatures::create(const FeatureSet& set,
                                                        const std::vector<bool>& shared,
                                                        std::size_t n_actions) {
  const std::size_t nc = set.num_components();
  std::vector<bool> is_shared(nc, false);
  std::vector<FeatureIndex> begin, end, new_offset;
  std::size_t state_size = 0, shared_size = 0;
  for (std::size_t c = 0; c < nc; ++c) {
    is_shared[c] = c < shared.size() && shared[c];
    begin.push_back(set.offset(c));
    end.push_back(static_cast<FeatureIndex>(set.offset(c) + set.component_size(c)));
    std::size_t& size = is_shared[c] ? shared_size : state_size;
    new_offset.push_back(static_cast<FeatureIndex>(size));
    size += set.component_size(c);
  }
  // The most active per part: bounded by the whole set's and by its size.
  auto stacker =
      ActionStacker::create({.num_actions = n_actions,
                             .state_size = state_size,
                             .state_max_active = std::min(set.max_active(), state_size),
                             .shared_size = shared_size,
                             .shared_max_active = std::min(set.max_active(), shared_size)});
  if (!stacker.ok()) return stacker.status();
  return StateActionFeatures(std::move(is_shared), std::move(begin), std::move(end),
                             std::move(new_offset), std::move(stacker).value(), set.max_active(),
                             n_actions);
}

StateActionFeatures::StateActionFeatures(std::vector<bool> shared, std::vector<FeatureIndex> begin,
                                         std::vector<FeatureIndex> end,
                                         std::vector<FeatureIndex> new_offset,
                                         ActionStacker stacker, std::size_t max_active,
                                         std::size_t n_actions)
    : shared_(std::move(shared)),
      begin_(std::move(begin)),
      end_(std::move(end)),
      new_offset_(std::move(new_offset)),
      stacker_(std::move(stacker)),
      x_state_(max_active),
      x_shared_(max_active),
      phi_(n_actions, SparseView{}) {}

void StateActionFeatures::stack(SparseView x) {
  x_state_.clear();
  x_shared_.clear();
  std::size_t c = 0;
  for (std::size_t j = 0; j < x.size(); ++j) {
    const FeatureIndex i = x.indices[j];
    if (i < begin_[c] || i >= end_[c]) {
      c = 0;
      while (i >= end_[c]) ++c;
    }
    const FeatureIndex k = i - begin_[c] + new_offset_[c];
    SparseVector& part = shared_[c] ? x_shared_ : x_state_;
    if (x.binary())
      part.push_back(k);
    else
      part.push_back(k, x.values[j]);
  }
  stacker_.stack(x_state_.view(), x_shared_.view());
  for (std::size_t a = 0; a < phi_.size(); ++a) phi_[a] = stacker_.phi(a);
}

}  // namespace horde
