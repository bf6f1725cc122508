// The state of tile coding: an IHT saved as its tuples in index order and
// rebuilt from them gives every tuple its old index and every new tuple the
// index the saved table would have given it (full tables and collisions
// included); a FeatureSet restored from a checkpoint file computes the same
// x(s) as the set saved, for old and new readings, with the same diagnostics.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "horde/features/feature_set.h"
#include "horde/features/tiles3.h"
#include "horde/state/checkpoint.h"
#include "horde/state/state_visitor.h"

namespace horde {
namespace {

using ::testing::HasSubstr;
using Indices = std::vector<FeatureIndex>;

std::string TempPath(const std::string& tag) {
  return ::testing::TempDir() + "feature_set_state_" + tag + ".ckpt";
}

// ---- tiles3::IHT ------------------------------------------------------------------

std::vector<std::int64_t> Tuple(std::int64_t a, std::int64_t b) { return {a, b}; }

TEST(IHTStateTest, RestoredTableGivesTheSameIndicesAndOverflowsTheSameWay) {
  tiles3::IHT a(20);
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> coord(0, 6);
  std::vector<std::vector<std::int64_t>> seen;
  for (int i = 0; i < 15; ++i) {
    seen.push_back(Tuple(coord(rng), coord(rng)));
    a.get_index(seen.back());
  }
  seen.push_back({1, 2, 3});  // another length
  a.get_index(seen.back());
  std::vector<std::int64_t> keys, lengths;
  a.export_tuples(&keys, &lengths);
  ASSERT_EQ(lengths.size(), a.count());

  tiles3::IHT b(20);
  b.get_index(Tuple(100, 100));  // whatever b held before is forgotten
  ASSERT_TRUE(b.restore(keys, lengths, a.overfull_count()).ok());
  EXPECT_EQ(b.count(), a.count());
  for (std::size_t i = 0; i < a.count(); ++i) {
    const auto ta = a.tuple(i), tb = b.tuple(i);
    EXPECT_EQ(std::vector<std::int64_t>(ta.begin(), ta.end()),
              std::vector<std::int64_t>(tb.begin(), tb.end()));
  }
  // Old tuples, new ones, and past the full table: the same answers.
  int full_calls = 0;
  b.set_full_callback([&] { ++full_calls; });
  for (const auto& t : seen) EXPECT_EQ(b.get_index(t, true), a.get_index(t, true));
  for (int i = 0; i < 40; ++i) {
    const std::vector<std::int64_t> t = Tuple(coord(rng) + 10, coord(rng));
    EXPECT_EQ(b.get_index(t), a.get_index(t)) << i;
  }
  EXPECT_TRUE(a.full());
  EXPECT_GT(a.overfull_count(), 0u);
  EXPECT_EQ(b.overfull_count(), a.overfull_count());
  EXPECT_EQ(full_calls, 1);

  // The overfull count comes back too, so a full table does not call its
  // callback again.
  a.export_tuples(&keys, &lengths);
  tiles3::IHT c(20);
  int c_calls = 0;
  c.set_full_callback([&] { ++c_calls; });
  ASSERT_TRUE(c.restore(keys, lengths, a.overfull_count()).ok());
  EXPECT_EQ(c.overfull_count(), a.overfull_count());
  EXPECT_EQ(c.get_index(Tuple(99, 99)), a.get_index(Tuple(99, 99)));
  EXPECT_EQ(c_calls, 0);
}

TEST(IHTStateTest, RestoreRejectsInconsistentTuples) {
  tiles3::IHT t(3);
  const std::vector<std::int64_t> keys = {1, 2, 3, 4, 1, 2};
  EXPECT_TRUE(t.restore(keys, std::vector<std::int64_t>{2, 2, 2}, 0).ok() == false);
  Status s = t.restore(keys, std::vector<std::int64_t>{2, 2, 2}, 0);
  EXPECT_THAT(s.message(), HasSubstr("tuple 2 repeats"));
  EXPECT_EQ(t.count(), 0u);  // left empty
  s = t.restore(keys, std::vector<std::int64_t>{2, 2}, 0);
  EXPECT_THAT(s.message(), HasSubstr("add up to 4, but 6"));
  s = t.restore(keys, std::vector<std::int64_t>{2, 5}, 0);
  EXPECT_THAT(s.message(), HasSubstr("tuple 1 has length 5"));
  s = t.restore(keys, std::vector<std::int64_t>{-1, 7}, 0);
  EXPECT_THAT(s.message(), HasSubstr("tuple 0 has length -1"));
  s = t.restore(keys, std::vector<std::int64_t>{1, 1, 1, 1, 1, 1}, 0);
  EXPECT_THAT(s.message(), HasSubstr("6 tuples, but the IHT holds at most 3"));
  EXPECT_TRUE(t.restore(keys, std::vector<std::int64_t>{3, 3}, 0).ok());
  EXPECT_EQ(t.count(), 2u);
  const std::vector<std::int64_t> second = {4, 1, 2};
  EXPECT_EQ(t.get_index(second, true), 1u);
}

// ---- FeatureSet -------------------------------------------------------------------

// Three tile coders over four inputs (one exact IHT, one small IHT that
// fills up and collides, one hashed), a bias and the last action.
FeatureSetConfig Config() {
  FeatureSetConfig cfg;
  cfg.num_inputs = 4;
  TileCoderConfig joint;
  joint.name = "joint";
  joint.inputs = {{.index = 0, .min = 0, .max = 1, .tiles = 4},
                  {.index = 1, .min = -1, .max = 1, .tiles = 4, .wrap = true}};
  joint.num_tilings = 4;
  TileCoderConfig small;
  small.name = "small";
  small.inputs = {{.index = 2, .min = 0, .max = 10, .tiles = 8},
                  {.index = 3, .min = 0, .max = 10, .tiles = 8}};
  small.num_tilings = 4;
  small.layout = TilingLayout::kIndependent;
  small.memory_size = 24;  // fills up: then tiles collide
  TileCoderConfig hashed;
  hashed.name = "hashed";
  hashed.inputs = {{.index = 0, .min = 0, .max = 1, .tiles = 8},
                   {.index = 3, .min = 0, .max = 10, .tiles = 8}};
  hashed.num_tilings = 2;
  hashed.backend = TileBackend::kHashed;
  hashed.memory_size = 64;
  cfg.components = {joint, BiasConfig{}, small, hashed, LastActionConfig{.num_actions = 3}};
  return cfg;
}

// The IHT of component c. REQUIRES: c is an IHT-backed tile coder.
const tiles3::IHT& IhtOf(const FeatureSet& fs, std::size_t c) {
  const TileCoder* coder = fs.tile_coder(c);
  const tiles3::IHT* iht = coder != nullptr ? coder->iht() : nullptr;
  if (iht == nullptr) std::abort();
  return *iht;
}

FeatureSet Make(const FeatureSetConfig& c) {
  Result<FeatureSet> r = FeatureSet::create(c);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return std::move(r).value();
}

std::vector<double> RandomReading(std::mt19937& rng, bool nan) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> r = {u(rng), 2 * u(rng) - 1, 10 * u(rng), 10 * u(rng)};
  if (nan) r[2] = std::numeric_limits<double>::quiet_NaN();
  return r;
}

Indices Compute(FeatureSet& fs, const std::vector<double>& in, int action) {
  SparseVector x = fs.make_vector();
  fs.compute(in, action, &x);
  const SparseView v = x;
  return Indices(v.indices.begin(), v.indices.end());
}

void ExpectSameDiagnostics(const FeatureDiagnostics& a, const FeatureDiagnostics& b) {
  EXPECT_EQ(a.computes, b.computes);
  EXPECT_EQ(a.degraded_computes, b.degraded_computes);
  EXPECT_EQ(a.non_finite_inputs, b.non_finite_inputs);
  EXPECT_EQ(a.merged_tiles, b.merged_tiles);
  EXPECT_EQ(a.invalid_actions, b.invalid_actions);
}

// Saves fs to a checkpoint file and reads it back.
Checkpoint SaveToFile(FeatureSet& fs, const std::string& tag) {
  CheckpointWriter writer;
  StateSaver saver("fs/", &writer);
  fs.visit_state(saver);
  EXPECT_TRUE(writer.write_atomically(TempPath(tag)).ok());
  Result<Checkpoint> c = Checkpoint::read(TempPath(tag));
  EXPECT_TRUE(c.ok()) << c.status().message();
  return std::move(c).value();
}

TEST(FeatureSetStateTest, RestoredSetGivesTheSameIndicesForOldAndNewReadings) {
  FeatureSet a = Make(Config());
  std::mt19937 rng(11);
  std::vector<std::vector<double>> old;
  for (int i = 0; i < 30; ++i) {
    old.push_back(RandomReading(rng, i % 7 == 3));
    Compute(a, old.back(), i % 5 == 4 ? 7 : i % 3);  // 7: an invalid action
  }
  ASSERT_TRUE(IhtOf(a, 2).full());
  ASSERT_GT(IhtOf(a, 2).overfull_count(), 0u);
  ASSERT_GT(a.diagnostics().non_finite_inputs, 0u);
  ASSERT_GT(a.diagnostics().invalid_actions, 0u);

  const Checkpoint c = SaveToFile(a, "restore");
  EXPECT_EQ(c.names(),
            (std::vector<std::string>{"fs/c0/iht_keys", "fs/c0/iht_lengths", "fs/c0/iht_overfull",
                                      "fs/c2/iht_keys", "fs/c2/iht_lengths", "fs/c2/iht_overfull",
                                      "fs/diagnostics"}));
  FeatureSet b = Make(Config());
  StateLoader loader("fs/", c);
  b.visit_state(loader);
  ASSERT_TRUE(loader.status().ok()) << loader.status().message();
  ExpectSameDiagnostics(a.diagnostics(), b.diagnostics());
  for (std::size_t comp : {0u, 2u}) {
    EXPECT_EQ(IhtOf(b, comp).count(), IhtOf(a, comp).count());
    EXPECT_EQ(IhtOf(b, comp).overfull_count(), IhtOf(a, comp).overfull_count());
  }

  // A fresh set without the state numbers new tiles from 0: the sequence
  // below tells it apart (the test would catch a set that restored nothing).
  FeatureSet fresh = Make(Config());
  bool fresh_differs = false;
  for (int i = 0; i < 60; ++i) {
    const std::vector<double> in = i % 2 == 0 ? old[static_cast<std::size_t>(i / 2) % old.size()]
                                              : RandomReading(rng, i % 11 == 5);
    const Indices xa = Compute(a, in, i % 3);
    EXPECT_EQ(Compute(b, in, i % 3), xa) << i;
    fresh_differs = fresh_differs || Compute(fresh, in, i % 3) != xa;
  }
  EXPECT_TRUE(fresh_differs);
  ExpectSameDiagnostics(a.diagnostics(), b.diagnostics());
}

TEST(FeatureSetStateTest, AMissingSectionOrAnotherConfigFails) {
  FeatureSet a = Make(Config());
  std::mt19937 rng(3);
  for (int i = 0; i < 5; ++i) Compute(a, RandomReading(rng, false), 0);
  const Checkpoint c = SaveToFile(a, "errors");

  // Component 0 with three inputs: its tuples have 4 integers, not 3.
  FeatureSetConfig other = Config();
  std::get<TileCoderConfig>(other.components[0])
      .inputs.push_back({.index = 3, .min = 0, .max = 10, .tiles = 2});
  FeatureSet b = Make(other);
  StateLoader loader("fs/", c);
  b.visit_state(loader);
  ASSERT_FALSE(loader.status().ok());
  EXPECT_THAT(loader.status().message(), HasSubstr("'fs/c0/iht_lengths'"));
  EXPECT_THAT(loader.status().message(), HasSubstr("tile coder 'joint' codes tuples of 4"));

  // A hashed coder where the IHT was: that coder has no state, but the IHT
  // coder that now sits at component 3 finds no table.
  FeatureSetConfig moved = Config();
  std::swap(moved.components[2], moved.components[3]);
  FeatureSet d = Make(moved);
  StateLoader moved_loader("fs/", c);
  d.visit_state(moved_loader);
  ASSERT_FALSE(moved_loader.status().ok());
  EXPECT_THAT(moved_loader.status().message(), HasSubstr("no section 'fs/c3/iht_keys'"));

  // Too many tuples for the IHT of the set loaded into.
  FeatureSetConfig tiny = Config();
  std::get<TileCoderConfig>(tiny.components[0]).memory_size = 2;
  FeatureSet e = Make(tiny);
  StateLoader tiny_loader("fs/", c);
  e.visit_state(tiny_loader);
  ASSERT_FALSE(tiny_loader.status().ok());
  EXPECT_THAT(tiny_loader.status().message(), HasSubstr("'fs/c0/iht_keys'"));
  EXPECT_THAT(tiny_loader.status().message(), HasSubstr("at most 2"));
}

}  // namespace
}  // namespace horde
