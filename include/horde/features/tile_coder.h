// TileCoder: a configured tile-coding component over named inputs, the unit a
// FeatureSet is built from.
//
// Each input k is read from inputs[index_k], clipped to [min_k, max_k] (or, if
// it wraps, reduced into [min_k, max_k)), and scaled so that the range spans
// tiles_k tiles; then the tiles3 geometry applies:
//  - kJoint: one set of num_tilings tilings over all the inputs together
//    (tiles3 tiles(iht, n, scaled), or tileswrap with width tiles_k for the
//    wrapping inputs and 0 for the others); num_tilings tiles are active.
//  - kIndependent: a separate set of tilings per input, as tiles3 does it,
//    tiles(iht, n, [scaled_k], [k]); num_tilings * inputs tiles are active.
// Indices come from a tiles3 IHT (kIHT: exact tiles3 indices, a table that
// grows as tiles are first seen) or from hash_coords % memory_size (kHashed:
// no table). The Horde paper uses both layouts: four joint tilings over three
// sensors for the spinning demons, 32 independent tilings per light sensor for
// the light seeker (Sutton et al. 2011, section 5).
//
//   horde::TileCoderConfig c;
//   c.name = "ir_mag_vel";
//   c.inputs = {{.index = 0, .min = 0, .max = 255, .tiles = 8},
//               {.index = 3, .min = -1, .max = 1, .tiles = 8},
//               {.index = 5, .min = -3.1416, .max = 3.1416, .tiles = 8, .wrap = true}};
//   c.num_tilings = 4;
//   horde::Result<horde::TileCoder> r = horde::TileCoder::create(c);
//   if (!r.ok()) return r.status();
//   horde::TileCoder coder = std::move(r).value();
//   horde::FeatureDiagnostics d;
//   horde::SparseVector x(coder.max_active());
//   coder.append(inputs, /*offset=*/0, &x, &d);
//
// Non-finite inputs: a NaN or infinite reading of input k drops exactly the
// tilings that read it (all of them for kJoint, input k's for kIndependent),
// counts it in FeatureDiagnostics::non_finite_inputs and makes append() return
// false. Nothing is converted to an integer, so there is no undefined
// behaviour, and the IHT is left untouched.
//
// Duplicates: x must list each index once, so tiles of one call that collide
// (possible only with kHashed, or once the IHT is full) are merged into one
// active feature and counted in FeatureDiagnostics::merged_tiles.
#ifndef HORDE_FEATURES_TILE_CODER_H_
#define HORDE_FEATURES_TILE_CODER_H_

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "horde/features/feature_diagnostics.h"
#include "horde/features/sparse_vector.h"
#include "horde/features/tiles3.h"
#include "horde/util/status.h"

namespace horde {

class StateVisitor;  // horde/state/state_visitor.h

// How the inputs of a TileCoder share tilings.
enum class TilingLayout {
  kJoint,        // one set of tilings over all inputs together
  kIndependent,  // one set of tilings per input
};

// Where a TileCoder's indices come from.
enum class TileBackend {
  kIHT,     // a tiles3 index hash table: dense indices in first-seen order
  kHashed,  // hash_coords(coords, seed) % memory_size: no table at all
};

// One input of a tile coder.
struct TileInput {
  std::size_t index = 0;  // position of the reading in the input array
  double min = 0.0;       // the range; readings outside it are clipped,
  double max = 1.0;       //   or wrapped when `wrap` is set
  int tiles = 8;          // tiles across [min, max] in each tiling
  bool wrap = false;      // [min, max) is a circle (an angle, say)
};

// The spec of a tile coder; create() checks it.
struct TileCoderConfig {
  std::string name = {};               // for messages
  std::vector<TileInput> inputs = {};  // at least one
  int num_tilings = 8;                 // 1 .. 65536; tiles3 advises a power of 2
  TilingLayout layout = TilingLayout::kJoint;
  TileBackend backend = TileBackend::kIHT;
  // The number of features. kIHT: the IHT size, or 0 for the exact number of
  // distinct tiles the clipped inputs can reach (so the IHT never fills).
  // kHashed: required, the modulus m.
  std::size_t memory_size = 0;
  std::uint64_t hash_seed = 0;  // kHashed only
};

class TileCoder {
 public:
  // Checks the config and builds the coder; InvalidArgument says what is
  // wrong.
  static Result<TileCoder> create(const TileCoderConfig& config);

  // The number of features (the IHT size or the modulus).
  std::size_t size() const { return size_; }
  // The most features active at once: num_tilings (kJoint) or
  // num_tilings * inputs (kIndependent).
  std::size_t max_active() const { return max_active_; }
  // The input array must be at least this long: the largest index plus one.
  std::size_t min_inputs() const { return min_inputs_; }
  const TileCoderConfig& config() const { return config_; }

  // Appends the active tiles, each plus `offset`, to x. Returns false if an
  // input was not finite (its tilings are then left out; see the file
  // comment). Allocates nothing once x has room for max_active() more entries
  // and, for kIHT, once every reachable tile has been seen.
  // REQUIRES: inputs.size() >= min_inputs(), offset + size() <= 2^32 - 1,
  // diagnostics != nullptr.
  bool append(std::span<const double> inputs, FeatureIndex offset, SparseVector* x,
              FeatureDiagnostics* diagnostics);

  // The IHT of a kIHT coder (for its counts, its full callback or a
  // checkpoint); nullptr for kHashed.
  const tiles3::IHT* iht() const { return iht_ ? &*iht_ : nullptr; }
  tiles3::IHT* mutable_iht() { return iht_ ? &*iht_ : nullptr; }

  // Shows the coder's state to v, which saves or loads it (state/state_visitor.h):
  // for kIHT the IHT's tuples in index order, "iht_keys" (packed) and
  // "iht_lengths", and "iht_overfull"; a loader rebuilds the IHT from them,
  // so old and new readings get the indices they would have got in the coder
  // saved. A kHashed coder has no state and visits nothing. A loader fails
  // when a tuple does not have this coder's length (another config).
  void visit_state(StateVisitor& v);

 private:
  explicit TileCoder(const TileCoderConfig& config);

  // Scales input k's reading into tile units; false if it is not finite.
  bool scale(std::size_t k, double reading, double* scaled) const;
  FeatureIndex index_of(std::span<const std::int64_t> coords);
  // Removes repeated indices from out_[0 .. n); returns the new count.
  std::size_t merge_duplicates(std::size_t n);

  TileCoderConfig config_;
  std::size_t size_ = 0;
  std::size_t max_active_ = 0;
  std::size_t min_inputs_ = 0;
  bool any_wrap_ = false;
  std::vector<double> scale_;         // (inputs x 1): tiles_k / (max_k - min_k)
  std::vector<std::int64_t> widths_;  // (inputs x 1): tiles_k if input k wraps, else 0
  std::vector<std::int64_t> q_;       // (inputs x 1): scratch, quantised inputs
  std::vector<std::int64_t> coords_;  // (inputs + 2): scratch, one tiling's tuple
  std::vector<FeatureIndex> out_;     // (max_active x 1): scratch, this call's tiles
  // A set of this call's indices for merging: open addressing over
  // (stamp << 32 | index) words, where a word of an older stamp is empty.
  std::vector<std::uint64_t> seen_;  // (2 * max_active, rounded up to a power of 2)
  int seen_shift_ = 64;              // 64 - log2(seen_.size())
  std::uint32_t stamp_ = 0;          // the current call's stamp
  std::optional<tiles3::IHT> iht_;
};

}  // namespace horde

#endif  // HORDE_FEATURES_TILE_CODER_H_
