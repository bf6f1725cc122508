#include "horde/features/tiles3.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cassert>
#include <cstring>

#include "features/tiling.h"
#include "horde/features/python_hash.h"

namespace horde::tiles3 {
namespace {

// 2^64 divided by the golden ratio: Fibonacci hashing (Knuth, TAOCP vol. 3,
// section 6.4) spreads the hash over the slots from its high product bits.
constexpr std::uint64_t kFibonacci = 0x9E3779B97F4A7C15ULL;
constexpr std::size_t kInitialSlots = 16;

void fill_no_tile(int num_tilings, std::span<FeatureIndex> out) {
  std::fill_n(out.begin(), num_tilings, kNoTile);
}

FeatureIndex modulo_index(std::span<const std::int64_t> coords, std::size_t m) {
  return static_cast<FeatureIndex>(
      python_mod(python_tuple_hash(coords), static_cast<std::int64_t>(m)));
}

}  // namespace

IHT::IHT(std::size_t size) : size_(size) {
  assert(size >= 1 && size <= kMaxSize);
  grow(kInitialSlots);
}

std::size_t IHT::home_slot(std::uint64_t hash) const {
  return static_cast<std::size_t>((hash * kFibonacci) >> slot_shift_);
}

void IHT::grow(std::size_t min_slots) {
  const std::size_t n = std::bit_ceil(std::max(min_slots, kInitialSlots));
  if (n <= slots_.size()) return;
  slots_.assign(n, Slot{});
  slot_shift_ = 64 - std::countr_zero(n);
  const std::size_t mask = n - 1;
  for (std::size_t e = 0; e < entries_.size(); ++e) {
    std::size_t i = home_slot(entries_[e].hash);
    while (slots_[i].entry_plus_one != 0) i = (i + 1) & mask;
    slots_[i] =
        Slot{static_cast<std::uint32_t>(e + 1), static_cast<std::uint32_t>(entries_[e].hash >> 32)};
  }
}

void IHT::reserve(std::size_t entries, std::size_t coords_per_entry) {
  entries = std::min(entries, size_);
  entries_.reserve(entries);
  keys_.reserve(entries * coords_per_entry);
  grow(2 * entries + 2);
}

std::span<const std::int64_t> IHT::tuple(std::size_t i) const {
  assert(i < entries_.size());
  return {keys_.data() + entries_[i].offset, static_cast<std::size_t>(entries_[i].length)};
}

void IHT::export_tuples(std::vector<std::int64_t>* keys, std::vector<std::int64_t>* lengths) const {
  // keys_ is already packed in index order.
  keys->assign(keys_.begin(), keys_.end());
  lengths->resize(entries_.size());
  for (std::size_t e = 0; e < entries_.size(); ++e)
    (*lengths)[e] = static_cast<std::int64_t>(entries_[e].length);
}

Status IHT::restore(std::span<const std::int64_t> keys, std::span<const std::int64_t> lengths,
                    std::uint64_t overfull_count) {
  std::fill(slots_.begin(), slots_.end(), Slot{});
  entries_.clear();
  keys_.clear();
  overfull_count_ = 0;
  auto fail = [&](std::string message) {
    std::fill(slots_.begin(), slots_.end(), Slot{});
    entries_.clear();
    keys_.clear();
    return Status::InvalidArgument(std::move(message));
  };
  if (lengths.size() > size_)
    return fail(fmt::format("{} tuples, but the IHT holds at most {}", lengths.size(), size_));
  std::size_t total = 0;
  for (std::size_t e = 0; e < lengths.size(); ++e) {
    if (lengths[e] < 0 || static_cast<std::uint64_t>(lengths[e]) > keys.size() - total)
      return fail(fmt::format("tuple {} has length {}, beyond the {} integers given", e, lengths[e],
                              keys.size()));
    total += static_cast<std::size_t>(lengths[e]);
  }
  if (total != keys.size())
    return fail(fmt::format("the tuple lengths add up to {}, but {} integers were given", total,
                            keys.size()));
  reserve(lengths.size(), lengths.empty() ? 0 : keys.size() / lengths.size());
  std::size_t offset = 0;
  for (std::size_t e = 0; e < lengths.size(); ++e) {
    const auto length = static_cast<std::size_t>(lengths[e]);
    if (get_index(keys.subspan(offset, length)) != e)
      return fail(fmt::format("tuple {} repeats an earlier tuple", e));
    offset += length;
  }
  overfull_count_ = overfull_count;
  return Status::Ok();
}

FeatureIndex IHT::get_index(std::span<const std::int64_t> coords, bool readonly) {
  const auto hash = static_cast<std::uint64_t>(python_tuple_hash(coords));
  const auto tag = static_cast<std::uint32_t>(hash >> 32);
  std::size_t mask = slots_.size() - 1;
  std::size_t i = home_slot(hash);
  for (; slots_[i].entry_plus_one != 0; i = (i + 1) & mask) {
    if (slots_[i].tag != tag) continue;
    const std::uint32_t e = slots_[i].entry_plus_one - 1;
    const Entry& entry = entries_[e];
    if (entry.length == coords.size() &&
        std::equal(coords.begin(), coords.end(), keys_.begin() + entry.offset))
      return e;
  }
  if (readonly) return kNoTile;
  if (count() >= size_) {
    // tiles3.py: "IHT full, starting to allow collisions", printed once.
    if (overfull_count_ == 0 && on_full_) on_full_();
    ++overfull_count_;
    return static_cast<FeatureIndex>(
        python_mod(static_cast<std::int64_t>(hash), static_cast<std::int64_t>(size_)));
  }
  const auto index = static_cast<FeatureIndex>(count());
  if (2 * (count() + 1) > slots_.size()) {
    grow(2 * slots_.size());
    mask = slots_.size() - 1;
    for (i = home_slot(hash); slots_[i].entry_plus_one != 0; i = (i + 1) & mask) {
    }
  }
  slots_[i] = Slot{index + 1, tag};
  entries_.push_back(Entry{hash, keys_.size(), coords.size()});
  keys_.insert(keys_.end(), coords.begin(), coords.end());
  return index;
}

bool tiles(IHT& iht, int num_tilings, std::span<const double> floats,
           std::span<const std::int64_t> ints, std::span<FeatureIndex> out, bool readonly) {
  assert(out.size() >= static_cast<std::size_t>(num_tilings));
  const bool ok = tiling_internal::for_each_tiling(
      num_tilings, floats, /*wrap=*/false, {}, ints,
      [&](int t, std::span<const std::int64_t> c) { out[t] = iht.get_index(c, readonly); });
  if (!ok) fill_no_tile(num_tilings, out);
  return ok;
}

bool tiles(std::size_t m, int num_tilings, std::span<const double> floats,
           std::span<const std::int64_t> ints, std::span<FeatureIndex> out) {
  assert(m >= 1 && m <= IHT::kMaxSize);
  assert(out.size() >= static_cast<std::size_t>(num_tilings));
  const bool ok = tiling_internal::for_each_tiling(
      num_tilings, floats, /*wrap=*/false, {}, ints,
      [&](int t, std::span<const std::int64_t> c) { out[t] = modulo_index(c, m); });
  if (!ok) fill_no_tile(num_tilings, out);
  return ok;
}

bool tile_coords(int num_tilings, std::span<const double> floats,
                 std::span<const std::int64_t> ints, std::span<std::int64_t> coords) {
  const std::size_t row = 1 + floats.size() + ints.size();
  assert(coords.size() >= static_cast<std::size_t>(num_tilings) * row);
  return tiling_internal::for_each_tiling(
      num_tilings, floats, /*wrap=*/false, {}, ints, [&](int t, std::span<const std::int64_t> c) {
        std::copy(c.begin(), c.end(), coords.begin() + static_cast<std::ptrdiff_t>(t * row));
      });
}

bool tileswrap(IHT& iht, int num_tilings, std::span<const double> floats,
               std::span<const std::int64_t> wrap_widths, std::span<const std::int64_t> ints,
               std::span<FeatureIndex> out, bool readonly) {
  assert(wrap_widths.size() <= floats.size());
  assert(out.size() >= static_cast<std::size_t>(num_tilings));
  const bool ok = tiling_internal::for_each_tiling(
      num_tilings, floats, /*wrap=*/true, wrap_widths, ints,
      [&](int t, std::span<const std::int64_t> c) { out[t] = iht.get_index(c, readonly); });
  if (!ok) fill_no_tile(num_tilings, out);
  return ok;
}

bool tileswrap(std::size_t m, int num_tilings, std::span<const double> floats,
               std::span<const std::int64_t> wrap_widths, std::span<const std::int64_t> ints,
               std::span<FeatureIndex> out) {
  assert(m >= 1 && m <= IHT::kMaxSize);
  assert(wrap_widths.size() <= floats.size());
  assert(out.size() >= static_cast<std::size_t>(num_tilings));
  const bool ok = tiling_internal::for_each_tiling(
      num_tilings, floats, /*wrap=*/true, wrap_widths, ints,
      [&](int t, std::span<const std::int64_t> c) { out[t] = modulo_index(c, m); });
  if (!ok) fill_no_tile(num_tilings, out);
  return ok;
}

bool tileswrap_coords(int num_tilings, std::span<const double> floats,
                      std::span<const std::int64_t> wrap_widths, std::span<const std::int64_t> ints,
                      std::span<std::int64_t> coords) {
  assert(wrap_widths.size() <= floats.size());
  const std::size_t row = 1 + floats.size() + ints.size();
  assert(coords.size() >= static_cast<std::size_t>(num_tilings) * row);
  return tiling_internal::for_each_tiling(
      num_tilings, floats, /*wrap=*/true, wrap_widths, ints,
      [&](int t, std::span<const std::int64_t> c) {
        std::copy(c.begin(), c.end(), coords.begin() + static_cast<std::ptrdiff_t>(t * row));
      });
}

}  // namespace horde::tiles3
