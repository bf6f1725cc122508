#include "horde/features/feature_set.h"

#include <fmt/format.h>

#include <cassert>
#include <limits>
#include <type_traits>
#include <utility>

#include "horde/state/state_visitor.h"

namespace horde {
namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

}  // namespace

Result<FeatureSet> FeatureSet::create(const FeatureSetConfig& config) {
  constexpr std::size_t kLimit = std::numeric_limits<FeatureIndex>::max();
  const std::string where = config.name.empty() ? std::string("feature set")
                                                : fmt::format("feature set '{}'", config.name);
  if (config.components.empty()) return Status::InvalidArgument(where + ": no components");

  FeatureSet fs;
  fs.num_inputs_ = config.num_inputs;
  fs.offsets_.push_back(0);
  for (std::size_t c = 0; c < config.components.size(); ++c) {
    const FeatureComponentConfig& cc = config.components[c];
    if (const auto* tc = std::get_if<TileCoderConfig>(&cc)) {
      Result<TileCoder> r = TileCoder::create(*tc);
      if (!r.ok())
        return Status::InvalidArgument(
            fmt::format("{}, component {}: {}", where, c, r.status().message()));
      if (r.value().min_inputs() > config.num_inputs)
        return Status::InvalidArgument(
            fmt::format("{}, component {}: reads input {} but the set has only {} inputs", where, c,
                        r.value().min_inputs() - 1, config.num_inputs));
      fs.components_.emplace_back(std::move(r).value());
    } else if (const auto* bc = std::get_if<BiasConfig>(&cc)) {
      fs.components_.emplace_back(BiasFeature(*bc));
    } else if (const auto* sc = std::get_if<SignalFeaturesConfig>(&cc)) {
      Result<SignalFeatures> r = SignalFeatures::create(*sc);
      if (!r.ok())
        return Status::InvalidArgument(
            fmt::format("{}, component {}: {}", where, c, r.status().message()));
      if (r.value().min_inputs() > config.num_inputs)
        return Status::InvalidArgument(
            fmt::format("{}, component {}: reads input {} but the set has only {} inputs", where, c,
                        r.value().min_inputs() - 1, config.num_inputs));
      fs.components_.emplace_back(std::move(r).value());
    } else {
      Result<LastActionFeature> r = LastActionFeature::create(std::get<LastActionConfig>(cc));
      if (!r.ok())
        return Status::InvalidArgument(
            fmt::format("{}, component {}: {}", where, c, r.status().message()));
      fs.components_.emplace_back(std::move(r).value());
    }
    const auto [size, active] = std::visit(
        [](const auto& comp) {
          return std::pair{comp.size(), comp.max_active()};
        },
        fs.components_.back());
    if (size > kLimit - fs.offsets_.back())
      return Status::InvalidArgument(
          fmt::format("{}: the components have more than the {} features a FeatureIndex addresses",
                      where, kLimit));
    fs.offsets_.push_back(fs.offsets_.back() + size);
    fs.max_active_ += active;
  }
  return fs;
}

const TileCoder* FeatureSet::tile_coder(std::size_t c) const {
  assert(c < components_.size());
  return std::get_if<TileCoder>(&components_[c]);
}

TileCoder* FeatureSet::mutable_tile_coder(std::size_t c) {
  assert(c < components_.size());
  return std::get_if<TileCoder>(&components_[c]);
}

bool FeatureSet::compute(std::span<const double> inputs, int last_action, SparseVector* x) {
  assert(inputs.size() >= num_inputs_);
  assert(x != nullptr);
  x->clear();
  bool healthy = true;
  for (std::size_t c = 0; c < components_.size(); ++c) {
    const auto offset = static_cast<FeatureIndex>(offsets_[c]);
    healthy &= std::visit(
        Overloaded{
            [&](TileCoder& tc) { return tc.append(inputs, offset, x, &diagnostics_); },
            [&](const BiasFeature& b) {
              b.append(offset, x);
              return true;
            },
            [&](const LastActionFeature& la) {
              return la.append(last_action, offset, x, &diagnostics_);
            },
            [&](const SignalFeatures& sf) { return sf.append(inputs, offset, x, &diagnostics_); },
        },
        components_[c]);
  }
  ++diagnostics_.computes;
  if (!healthy) ++diagnostics_.degraded_computes;
  return healthy;
}

void FeatureSet::visit_state(StateVisitor& v) {
  for (std::size_t c = 0; c < components_.size(); ++c) {
    if (auto* tc = std::get_if<TileCoder>(&components_[c])) {
      PrefixedVisitor part(fmt::format("c{}/", c), v);
      tc->visit_state(part);
    }
  }
  FeatureDiagnostics& d = diagnostics_;
  std::uint64_t counters[] = {d.computes, d.degraded_computes, d.non_finite_inputs, d.merged_tiles,
                              d.invalid_actions};
  v.visit("diagnostics", std::span<std::uint64_t>(counters));
  if (!v.loading() || !v.ok()) return;
  d.computes = counters[0];
  d.degraded_computes = counters[1];
  d.non_finite_inputs = counters[2];
  d.merged_tiles = counters[3];
  d.invalid_actions = counters[4];
}

}  // namespace horde
