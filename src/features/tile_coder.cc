#include "horde/features/tile_coder.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>

#include "features/hash_mix.h"
#include "features/tiling.h"
#include "horde/features/hashed_tiles.h"
#include "horde/state/state_visitor.h"

namespace horde {
namespace {

constexpr int kMaxTilings = 65536;
// tiles * num_tilings bounds the quantised readings; keep them in 32 bits.
constexpr std::int64_t kMaxTilesTimesTilings = std::int64_t{1} << 31;
// 2^64 / golden ratio, for Fibonacci hashing of indices (Knuth, TAOCP 6.4).
constexpr std::uint64_t kFibonacci = 0x9E3779B97F4A7C15ULL;

std::string where(const TileCoderConfig& c) {
  return c.name.empty() ? std::string("tile coder") : fmt::format("tile coder '{}'", c.name);
}

// The number of distinct tiles one tiling can give input `in`: clipped to
// [0, T] tile units it reaches T + 1 tiles; wrapped, T.
std::uint64_t tiles_reachable(const TileInput& in) {
  return static_cast<std::uint64_t>(in.tiles) + (in.wrap ? 0 : 1);
}

// The exact number of distinct coordinate tuples the coder can produce, or
// 0 if it exceeds limit.
std::uint64_t exact_size(const TileCoderConfig& c, std::uint64_t limit) {
  const auto n = static_cast<std::uint64_t>(c.num_tilings);
  if (c.layout == TilingLayout::kIndependent) {
    std::uint64_t sum = 0;
    for (const TileInput& in : c.inputs) sum += tiles_reachable(in);
    return sum > limit / n ? 0 : sum * n;
  }
  std::uint64_t prod = n;
  for (const TileInput& in : c.inputs) {
    const std::uint64_t t = tiles_reachable(in);
    if (prod > limit / t) return 0;
    prod *= t;
  }
  return prod;
}

Status validate(const TileCoderConfig& c) {
  const std::string w = where(c);
  if (c.inputs.empty()) return Status::InvalidArgument(w + ": no inputs");
  if (c.num_tilings < 1 || c.num_tilings > kMaxTilings)
    return Status::InvalidArgument(
        fmt::format("{}: num_tilings is {}, must be in [1, {}]", w, c.num_tilings, kMaxTilings));
  for (std::size_t k = 0; k < c.inputs.size(); ++k) {
    const TileInput& in = c.inputs[k];
    if (!std::isfinite(in.min) || !std::isfinite(in.max) || !(in.min < in.max) ||
        !std::isfinite(in.max - in.min))
      return Status::InvalidArgument(
          fmt::format("{}: input {} (index {}) has range [{}, {}]; need finite min < max", w, k,
                      in.index, in.min, in.max));
    if (in.tiles < 1 || static_cast<std::int64_t>(in.tiles) * c.num_tilings > kMaxTilesTimesTilings)
      return Status::InvalidArgument(
          fmt::format("{}: input {} has {} tiles; need 1 <= tiles and tiles * num_tilings <= {}", w,
                      k, in.tiles, kMaxTilesTimesTilings));
  }
  if (c.backend == TileBackend::kHashed) {
    if (c.memory_size < 1 || c.memory_size > kMaxHashedSize)
      return Status::InvalidArgument(
          fmt::format("{}: the hashed backend needs memory_size in [1, {}], got {}", w,
                      kMaxHashedSize, c.memory_size));
  } else if (c.memory_size == 0) {
    if (exact_size(c, tiles3::IHT::kMaxSize) == 0)
      return Status::InvalidArgument(fmt::format(
          "{}: the exact number of tiles exceeds {}; set memory_size (tiles then collide once "
          "the IHT is full) or use the hashed backend",
          w, tiles3::IHT::kMaxSize));
  } else if (c.memory_size > tiles3::IHT::kMaxSize) {
    return Status::InvalidArgument(fmt::format("{}: memory_size {} exceeds the IHT limit {}", w,
                                               c.memory_size, tiles3::IHT::kMaxSize));
  }
  return Status::Ok();
}

}  // namespace

Result<TileCoder> TileCoder::create(const TileCoderConfig& config) {
  if (Status s = validate(config); !s.ok()) return s;
  return TileCoder(config);
}

TileCoder::TileCoder(const TileCoderConfig& config) : config_(config) {
  const std::size_t d = config_.inputs.size();
  const auto n = static_cast<std::size_t>(config_.num_tilings);
  max_active_ = config_.layout == TilingLayout::kJoint ? n : n * d;
  size_ = config_.memory_size != 0
              ? config_.memory_size
              : static_cast<std::size_t>(exact_size(config_, tiles3::IHT::kMaxSize));
  for (const TileInput& in : config_.inputs) {
    min_inputs_ = std::max(min_inputs_, in.index + 1);
    scale_.push_back(static_cast<double>(in.tiles) / (in.max - in.min));
    widths_.push_back(in.wrap ? in.tiles : 0);
    any_wrap_ = any_wrap_ || in.wrap;
  }
  q_.assign(d, 0);
  coords_.assign(d + 2, 0);
  out_.assign(max_active_, 0);
  const std::size_t seen_size = std::bit_ceil(std::max<std::size_t>(2 * max_active_, 16));
  seen_.assign(seen_size, 0);
  seen_shift_ = 64 - std::countr_zero(seen_size);
  if (config_.backend == TileBackend::kIHT) iht_.emplace(size_);
}

bool TileCoder::scale(std::size_t k, double reading, double* scaled) const {
  const TileInput& in = config_.inputs[k];
  if (!std::isfinite(reading)) return false;
  double offset;
  if (in.wrap) {
    const double span = in.max - in.min;
    offset = std::fmod(reading - in.min, span);
    if (std::isnan(offset)) return false;  // reading - min overflowed to infinity
    if (offset < 0) offset += span;
    if (!(offset < span)) offset = 0.0;  // -tiny + span rounded up to span
  } else {
    offset = std::clamp(reading, in.min, in.max) - in.min;
  }
  *scaled = offset * scale_[k];
  return std::isfinite(*scaled);
}

FeatureIndex TileCoder::index_of(std::span<const std::int64_t> coords) {
  if (iht_) return iht_->get_index(coords);
  return static_cast<FeatureIndex>(
      features_internal::hash_coords_inline(coords, config_.hash_seed) % size_);
}

std::size_t TileCoder::merge_duplicates(std::size_t n) {
  if (++stamp_ == 0) {  // after 2^32 calls: forget every old stamp
    std::fill(seen_.begin(), seen_.end(), 0);
    stamp_ = 1;
  }
  const std::uint64_t stamp = std::uint64_t{stamp_} << 32;
  const std::size_t mask = seen_.size() - 1;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const FeatureIndex v = out_[i];
    for (std::size_t s = (std::uint64_t{v} * kFibonacci) >> seen_shift_;; s = (s + 1) & mask) {
      const std::uint64_t word = seen_[s];
      if ((word & ~std::uint64_t{0xFFFFFFFF}) != stamp) {  // empty: first occurrence
        seen_[s] = stamp | v;
        out_[kept++] = v;
        break;
      }
      if (static_cast<FeatureIndex>(word) == v) break;  // a repeat: merged
    }
  }
  return kept;
}

bool TileCoder::append(std::span<const double> inputs, FeatureIndex offset, SparseVector* x,
                       FeatureDiagnostics* diagnostics) {
  assert(inputs.size() >= min_inputs_);
  assert(x != nullptr && diagnostics != nullptr);
  const int n = config_.num_tilings;
  const tiling_internal::TilingDivider div(n);
  const std::size_t d = config_.inputs.size();
  const std::uint64_t overfull_before = iht_ ? iht_->overfull_count() : 0;
  std::size_t count = 0;
  std::size_t bad = 0;

  if (config_.layout == TilingLayout::kJoint) {
    for (std::size_t k = 0; k < d; ++k) {
      double f;
      if (!scale(k, inputs[config_.inputs[k].index], &f) ||
          !tiling_internal::quantize(f, n, &q_[k]))
        ++bad;
    }
    if (bad == 0) {
      for (int t = 0; t < n; ++t) {
        tiling_internal::tiling_coords(div, t, q_, any_wrap_, widths_, {}, coords_.data());
        out_[count++] = index_of({coords_.data(), d + 1});
      }
    }
  } else {
    for (std::size_t k = 0; k < d; ++k) {
      double f;
      if (!scale(k, inputs[config_.inputs[k].index], &f) ||
          !tiling_internal::quantize(f, n, &q_[k])) {
        ++bad;
        continue;
      }
      // tiles3's idiom for independent tilings: the input's number as an int.
      const std::int64_t id = static_cast<std::int64_t>(k);
      for (int t = 0; t < n; ++t) {
        tiling_internal::tiling_coords(div, t, {&q_[k], 1}, config_.inputs[k].wrap,
                                       {&widths_[k], 1}, {&id, 1}, coords_.data());
        out_[count++] = index_of({coords_.data(), 3});
      }
    }
  }

  // Collisions are possible only with the hashed backend or a full IHT.
  const bool may_collide = !iht_ || iht_->overfull_count() != overfull_before;
  const std::size_t kept = may_collide ? merge_duplicates(count) : count;
  diagnostics->merged_tiles += count - kept;
  diagnostics->non_finite_inputs += bad;
  for (std::size_t i = 0; i < kept; ++i) x->push_back(offset + out_[i]);
  return bad == 0;
}

void TileCoder::visit_state(StateVisitor& v) {
  if (!iht_) return;
  std::vector<std::int64_t> keys, lengths;
  if (!v.loading()) iht_->export_tuples(&keys, &lengths);
  std::uint64_t overfull = iht_->overfull_count();
  v.visit("iht_keys", keys);
  v.visit("iht_lengths", lengths);
  v.visit("iht_overfull", overfull);
  if (!v.loading() || !v.ok()) return;
  // Every tuple this coder stores has the same length: the tiling number and
  // the inputs (kJoint), or the tiling number, one input and its number.
  const auto length = static_cast<std::int64_t>(
      config_.layout == TilingLayout::kJoint ? config_.inputs.size() + 1 : 3);
  for (std::size_t e = 0; e < lengths.size(); ++e) {
    if (lengths[e] != length) {
      v.fail("iht_lengths", fmt::format("tuple {} has {} integers, but {} codes tuples of {}", e,
                                        lengths[e], where(config_), length));
      return;
    }
  }
  if (Status s = iht_->restore(keys, lengths, overfull); !s.ok()) v.fail("iht_keys", s.message());
}

}  // namespace horde
