// A tiles3-compatible tile coder: Sutton's tiles3.py (v3.0), reproduced
// exactly, including its index hash table (IHT) and what it does when full.
//
// tiles() maps floats (and optional ints) to one tile per tiling; the IHT turns
// each tile's coordinate tuple into a dense index in first-seen order. Scale the
// floats first so that one unit spans one tile.
//
//   horde::tiles3::IHT iht(4096);
//   std::array<double, 2> f = {3.6, 7.21};
//   std::array<horde::FeatureIndex, 8> out;
//   horde::tiles3::tiles(iht, 8, f, {}, out);  // out = {0, 1, ..., 7}
//   horde::tiles3::tiles(iht, 8, f, {}, out, /*readonly=*/true);
//
// Differences from the Python, all at the edges:
//  - Results go to a caller-owned buffer; nothing is allocated per call unless
//    the IHT stores a new tuple, or 2 * floats + ints >= 64 (the scratch for
//    the coordinates then goes on the heap).
//  - A read-only miss (Python's None) is written as kNoTile.
//  - The first collision does not print; it runs an optional callback once
//    (set_full_callback), and overfull_count() > 0 tells that it happened.
//  - A float that is NaN, infinite or so large that |f * num_tilings| >= 2^62
//    makes the call return false, fill out with kNoTile and leave the IHT
//    untouched (Python would raise, or hash huge integers).
// Wrap widths are integers; 0 stands for Python's None, False and 0 (no wrap),
// and True is 1.
//
// Integer coordinates are hashed with CPython's tuple hash (python_hash.h), so
// even the indices of a full IHT match tiles3.py in CPython >= 3.8.
#ifndef HORDE_FEATURES_TILES3_H_
#define HORDE_FEATURES_TILES3_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "horde/features/sparse_vector.h"
#include "horde/util/status.h"

namespace horde::tiles3 {

// The index written for a read-only look-up of an unseen tuple (Python's
// None). No IHT or modulus can produce it, since sizes are at most kMaxSize.
inline constexpr FeatureIndex kNoTile = std::numeric_limits<FeatureIndex>::max();

// The message tiles3.py prints when an IHT first overflows.
inline constexpr const char* kIHTFullMessage = "IHT full, starting to allow collisions";

// An index hash table: a dictionary from coordinate tuples to indices
// 0, 1, 2, ... in the order the tuples were first seen. Once it holds size()
// tuples, a new tuple is not stored; it gets python_tuple_hash(tuple) % size()
// (so it may collide) and overfull_count() goes up by one.
//
// Storage is open addressing with linear probing over 8-byte slots; the tuples
// themselves are packed one after another in one array. A look-up of a stored
// tuple allocates nothing.
class IHT {
 public:
  // The largest size: indices stay below kNoTile.
  static constexpr std::size_t kMaxSize = std::numeric_limits<FeatureIndex>::max();

  // REQUIRES: 1 <= size <= kMaxSize.
  explicit IHT(std::size_t size);

  // The number of indices this table hands out (Python: iht.size).
  std::size_t size() const { return size_; }
  // The number of stored tuples (Python: iht.count()).
  std::size_t count() const { return entries_.size(); }
  // Look-ups that found the table full (Python: iht.overfullCount).
  std::uint64_t overfull_count() const { return overfull_count_; }
  // Whether count() >= size() (Python: iht.fullp()).
  bool full() const { return count() >= size_; }

  // Returns the index of the tuple `coords` (Python: iht.getindex). An unseen
  // tuple is stored and gets the next index, unless the table is full (it then
  // gets python_tuple_hash % size) or readonly is true (it then gets kNoTile
  // and nothing changes).
  FeatureIndex get_index(std::span<const std::int64_t> coords, bool readonly = false);

  // Sets a function to run once, on the first look-up that finds the table
  // full: the moment tiles3.py prints kIHTFullMessage.
  void set_full_callback(std::function<void()> callback) { on_full_ = std::move(callback); }

  // Preallocates room for `entries` tuples of `coords_per_entry` integers each,
  // so that storing them later allocates nothing.
  void reserve(std::size_t entries, std::size_t coords_per_entry);

  // The stored tuple with index i, for inspection and checkpoints.
  // REQUIRES: i < count().
  std::span<const std::int64_t> tuple(std::size_t i) const;

  // Every stored tuple in index order, for checkpoints: keys gets them packed
  // one after another, lengths the number of integers of each (count()
  // entries). Both are overwritten.
  void export_tuples(std::vector<std::int64_t>* keys, std::vector<std::int64_t>* lengths) const;
  // Rebuilds the table from what export_tuples() gave and an overfull count:
  // the tuples are stored again in order, so tuple i gets index i again, and
  // every later look-up answers as it would have in the table exported. The
  // size and the full callback stay. InvalidArgument, with the table left
  // empty, when the lengths do not add up to keys.size(), a length is
  // negative, there are more tuples than size(), or a tuple is listed twice.
  Status restore(std::span<const std::int64_t> keys, std::span<const std::int64_t> lengths,
                 std::uint64_t overfull_count);

 private:
  struct Slot {
    std::uint32_t entry_plus_one = 0;  // 0: empty; else index + 1
    std::uint32_t tag = 0;             // the high 32 bits of the entry's hash
  };
  struct Entry {
    std::uint64_t hash;    // python_tuple_hash of the tuple, as unsigned
    std::uint64_t offset;  // where the tuple starts in keys_
    std::uint64_t length;  // how many integers it has
  };

  std::size_t home_slot(std::uint64_t hash) const;
  void grow(std::size_t min_slots);

  std::size_t size_;
  std::uint64_t overfull_count_ = 0;
  std::vector<Slot> slots_;         // power-of-two count, at most half full
  int slot_shift_ = 64;             // 64 - log2(slots_.size())
  std::vector<Entry> entries_;      // (count x 1), in index order
  std::vector<std::int64_t> keys_;  // every stored tuple, packed in index order
  std::function<void()> on_full_;
};

// tiles(iht, num_tilings, floats, ints, readonly): writes one index per tiling
// to out[0 .. num_tilings). Returns false if a float cannot be coded (see the
// file comment). REQUIRES: num_tilings >= 1, out.size() >= num_tilings.
bool tiles(IHT& iht, int num_tilings, std::span<const double> floats,
           std::span<const std::int64_t> ints, std::span<FeatureIndex> out, bool readonly = false);

// tiles(m, ...) with an integer m: index = python_tuple_hash(coords) % m.
// REQUIRES: 1 <= m <= IHT::kMaxSize, plus as above.
bool tiles(std::size_t m, int num_tilings, std::span<const double> floats,
           std::span<const std::int64_t> ints, std::span<FeatureIndex> out);

// tiles(None, ...): writes the raw coordinate tuples, row after row, to coords
// (num_tilings x (1 + floats.size() + ints.size())).
// REQUIRES: coords.size() >= num_tilings * (1 + floats.size() + ints.size()).
bool tile_coords(int num_tilings, std::span<const double> floats,
                 std::span<const std::int64_t> ints, std::span<std::int64_t> coords);

// tileswrap(iht, num_tilings, floats, wrap_widths, ints, readonly): like tiles()
// but float k wraps around with period wrap_widths[k] tiles when that width is
// non-zero. Widths missing at the end count as 0 (Python's zip_longest pads
// with None). REQUIRES: wrap_widths.size() <= floats.size(), plus as tiles().
bool tileswrap(IHT& iht, int num_tilings, std::span<const double> floats,
               std::span<const std::int64_t> wrap_widths, std::span<const std::int64_t> ints,
               std::span<FeatureIndex> out, bool readonly = false);

// tileswrap(m, ...) with an integer m.
bool tileswrap(std::size_t m, int num_tilings, std::span<const double> floats,
               std::span<const std::int64_t> wrap_widths, std::span<const std::int64_t> ints,
               std::span<FeatureIndex> out);

// tileswrap(None, ...): the raw coordinates, laid out as in tile_coords().
bool tileswrap_coords(int num_tilings, std::span<const double> floats,
                      std::span<const std::int64_t> wrap_widths, std::span<const std::int64_t> ints,
                      std::span<std::int64_t> coords);

}  // namespace horde::tiles3

#endif  // HORDE_FEATURES_TILES3_H_
