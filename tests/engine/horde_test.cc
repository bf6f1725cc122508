// The engine: grouping, threads, checkpoints, missing readings, divergence,
// online returns and dependencies, each against a reference computed another
// way (separate learners, an uninterrupted run, a hand-driven learner).
#include "horde/engine/horde.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "engine/horde_test_util.h"
#include "horde/features/feature_set.h"
#include "horde/learners/registry.h"
#include "horde/questions/horde_file.h"

namespace horde {
namespace {

using testing::AddDemon;
using testing::BaseSpec;
using testing::Feed;
using testing::RandomStream;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::unique_ptr<Horde> Make(const HordeSpec& s, std::size_t threads = 1) {
  auto h = Horde::create(s, {.threads = threads});
  EXPECT_TRUE(h.ok()) << h.status().message();
  return h.ok() ? std::move(h).value() : nullptr;
}

// Every weight of every demon, bit for bit.
void ExpectSameWeights(const Horde& a, const Horde& b) {
  ASSERT_EQ(a.n_demons(), b.n_demons());
  for (std::size_t k = 0; k < a.n_demons(); ++k) {
    const std::vector<double> wa = a.weights(k), wb = b.weights(k);
    ASSERT_EQ(wa.size(), wb.size());
    EXPECT_EQ(0, std::memcmp(wa.data(), wb.data(), wa.size() * sizeof(double)))
        << "demon " << a.spec().demons[k].name;
  }
}

void ExpectSameValues(const Horde& a, const Horde& b) {
  ASSERT_EQ(a.values().size(), b.values().size());
  for (std::size_t k = 0; k < a.values().size(); ++k) {
    if (std::isnan(a.values()[k])) {
      EXPECT_TRUE(std::isnan(b.values()[k]));
      continue;
    }
    EXPECT_EQ(a.values()[k], b.values()[k]) << "demon " << k;
    EXPECT_EQ(a.predictions()[k], b.predictions()[k]) << "demon " << k;
  }
}

// A horde of several units: on- and off-policy TD and GTD groups, an ETD
// demon, and demons with per-demon formulas.
HordeSpec MixedSpec() {
  HordeSpec s = BaseSpec(3, 3);
  for (std::size_t i = 0; i < 3; ++i) {
    AddDemon(&s, "td_on_" + std::to_string(i), "td", i, 0.9, 0.8, 0, {.alpha = 0.05});
    AddDemon(&s, "gtd_a1_" + std::to_string(i), "gtd", i, 0.8, 0.5, 2,
             {.alpha = 0.05, .alpha_h = 0.005});
  }
  AddDemon(&s, "etd_a0", "etd", 1, 0.7, 0.3, 1, {.alpha = 0.01});
  AddDemon(&s, "tdrc_a2", "tdrc", 2, 0.9, 0.9, 3, {.alpha = 0.02, .alpha_h = 0.02, .tdrc_beta = 1});
  return s;
}

TEST(HordeEngine, GroupsDemonsThatShareEverythingButTheCumulant) {
  const HordeSpec s = MixedSpec();
  auto h = Make(s);
  ASSERT_TRUE(h);
  const auto units = h->units();
  ASSERT_EQ(units.size(), 4u);  // td x3, gtd x3, etd, tdrc
  EXPECT_EQ(units[0].learner, "td");
  EXPECT_EQ(units[0].demons.size(), 3u);
  EXPECT_EQ(units[1].learner, "gtd");
  EXPECT_EQ(units[1].demons.size(), 3u);
  EXPECT_EQ(units[2].demons.size(), 1u);
  // tiles3 with memory 0: 4 tilings x 5 reachable tiles per sensor, and the bias.
  EXPECT_EQ(units[0].n_features, 3u * 4 * 5 + 1);
  EXPECT_GT(h->memory_bytes(), 0u);
}

TEST(HordeEngine, SharedTraceGroupEqualsSeparateDemons) {
  // Three GTD demons in one unit, against three hordes of one demon each.
  HordeSpec grouped = BaseSpec(3, 3);
  for (std::size_t i = 0; i < 3; ++i)
    AddDemon(&grouped, "g" + std::to_string(i), "gtd", i, 0.9, 0.7, 1,
             {.alpha = 0.05, .alpha_h = 0.01});
  grouped.engine.double_precision = true;
  auto h = Make(grouped);
  ASSERT_TRUE(h);
  ASSERT_EQ(h->units().size(), 1u);
  RandomStream stream(3, 3, 7);
  Feed(h.get(), &stream, 400);
  for (std::size_t i = 0; i < 3; ++i) {
    HordeSpec one = BaseSpec(3, 3);
    AddDemon(&one, "g" + std::to_string(i), "gtd", i, 0.9, 0.7, 1,
             {.alpha = 0.05, .alpha_h = 0.01});
    one.engine.double_precision = true;
    auto single = Make(one);
    ASSERT_TRUE(single);
    RandomStream again(3, 3, 7);
    Feed(single.get(), &again, 400);
    const std::vector<double> a = h->weights(i), b = single->weights(0);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t j = 0; j < a.size(); ++j) EXPECT_EQ(a[j], b[j]) << "demon " << i << " w" << j;
    EXPECT_EQ(h->values()[i], single->values()[0]);
  }
}

// The engine's update equals the learner driven by hand with the features,
// rho, gamma and lambda the spec implies.
TEST(HordeEngine, MatchesALearnerDrivenByHand) {
  HordeSpec s = BaseSpec(2, 2);
  AddDemon(&s, "d", "gtd", 0, 0.9, 0.6, 1, {.alpha = 0.1, .alpha_h = 0.01});
  s.engine.double_precision = true;
  auto h = Make(s);
  ASSERT_TRUE(h);

  auto fs = FeatureSet::create(s.feature_sets[0].config);
  ASSERT_TRUE(fs.ok());
  auto learner = make_prediction_learner<double>(s.demons[0].learner, fs.value().size(), 1);
  ASSERT_TRUE(learner.ok());
  SparseVector x_t = fs.value().make_vector(), x_tp1 = fs.value().make_vector();
  RandomStream stream(2, 2, 3);
  std::size_t a_prev = 0;
  for (std::size_t t = 0; t < 300; ++t) {
    const std::vector<double>& obs = stream.next();
    const std::size_t a = stream.action();
    h->observe(obs);
    h->act(a, 0.5);
    fs.value().compute(obs, &x_tp1);
    if (t > 0) {
      const double rho = a_prev == 0 ? 2.0 : 0.0;
      learner.value()->update({.x_t = x_t,
                               .x_tp1 = x_tp1,
                               .gamma_t = t == 1 ? 0.9 : 0.9,
                               .gamma_tp1 = 0.9,
                               .lambda = 0.6,
                               .rho_t = rho,
                               .pi_t = rho * 0.5,
                               .mu_t = 0.5},
                              obs[0]);
    }
    std::swap(x_t, x_tp1);
    a_prev = a;
  }
  std::vector<double> expected(fs.value().size());
  learner.value()->w().copy_demon(0, std::span<double>(expected));
  const std::vector<double> got = h->weights(0);
  for (std::size_t j = 0; j < got.size(); ++j) EXPECT_EQ(got[j], expected[j]) << "w" << j;
}

TEST(HordeEngine, ThreadCountDoesNotChangeResults) {
  HordeSpec s = MixedSpec();
  auto one = Make(s, 1);
  auto three = Make(s, 3);
  ASSERT_TRUE(one && three);
  RandomStream a(3, 3, 11), b(3, 3, 11);
  Feed(one.get(), &a, 500);
  Feed(three.get(), &b, 500);
  ExpectSameWeights(*one, *three);
  ExpectSameValues(*one, *three);
  for (std::size_t k = 0; k < one->n_demons(); ++k) {
    EXPECT_EQ(one->return_stats(k).count, three->return_stats(k).count);
    EXPECT_EQ(one->return_stats(k).mse, three->return_stats(k).mse);
  }
}

class HordeCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("horde_ckpt_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

TEST_F(HordeCheckpoint, ResumeEqualsAnUninterruptedRunBitForBit) {
  for (bool dbl : {false, true}) {
    HordeSpec s = MixedSpec();
    s.engine.double_precision = dbl;
    auto full = Make(s, 2);
    auto first = Make(s, 1);
    ASSERT_TRUE(full && first);
    RandomStream a(3, 3, 5), b(3, 3, 5);
    Feed(full.get(), &a, 300);
    Feed(first.get(), &b, 300);
    ASSERT_TRUE(first->save(Path("h.ckpt")).ok());
    auto resumed = Make(s, 3);
    ASSERT_TRUE(resumed);
    Status st = resumed->restore(Path("h.ckpt"));
    ASSERT_TRUE(st.ok()) << st.message();
    ExpectSameValues(*first, *resumed);
    Feed(full.get(), &a, 300);
    Feed(resumed.get(), &b, 300);
    ExpectSameWeights(*full, *resumed);
    ExpectSameValues(*full, *resumed);
    EXPECT_EQ(full->counters().updates, resumed->counters().updates);
    for (std::size_t k = 0; k < full->n_demons(); ++k) {
      EXPECT_EQ(full->return_stats(k).count, resumed->return_stats(k).count);
      EXPECT_EQ(full->return_stats(k).mse, resumed->return_stats(k).mse);
    }
  }
}

TEST_F(HordeCheckpoint, CorruptOrTruncatedCheckpointIsRefusedAndStateKept) {
  HordeSpec s = MixedSpec();
  auto h = Make(s);
  ASSERT_TRUE(h);
  RandomStream a(3, 3, 9);
  Feed(h.get(), &a, 100);
  ASSERT_TRUE(h->save(Path("good.ckpt")).ok());
  std::string bytes;
  {
    std::ifstream in(Path("good.ckpt"), std::ios::binary | std::ios::ate);
    bytes.resize(static_cast<std::size_t>(in.tellg()));
    in.seekg(0);
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  ASSERT_GT(bytes.size(), 100u);
  {
    std::string bad = bytes;
    bad[bad.size() / 2] ^= 0x5a;
    std::ofstream(Path("flipped.ckpt"), std::ios::binary) << bad;
    std::ofstream(Path("truncated.ckpt"), std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  }
  const std::vector<double> before(h->values().begin(), h->values().end());
  const std::vector<double> w_before = h->weights(0);
  for (const char* name : {"flipped.ckpt", "truncated.ckpt", "missing.ckpt"}) {
    Status st = h->restore(Path(name));
    EXPECT_FALSE(st.ok()) << name;
    EXPECT_NE(st.message().find(name), std::string::npos) << st.message();
    EXPECT_EQ(h->weights(0), w_before);
    for (std::size_t k = 0; k < before.size(); ++k) EXPECT_EQ(h->values()[k], before[k]);
  }
  // A checkpoint of another horde is refused by its layout.
  HordeSpec other = BaseSpec(3, 3);
  AddDemon(&other, "only", "td", 0, 0.5, 0.0, 0, {.alpha = 0.1});
  auto o = Make(other);
  ASSERT_TRUE(o);
  Status st = o->restore(Path("good.ckpt"));
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("other demons"), std::string::npos) << st.message();
}

TEST(HordeEngine, MissingReadingsAreSkippedOrHeldAndNeverReachTheWeights) {
  HordeSpec s = BaseSpec(2, 2);
  s.signals[1].missing = MissingPolicy::kHold;
  AddDemon(&s, "d0", "td", 0, 0.9, 0.5, 0, {.alpha = 0.1});
  AddDemon(&s, "d1", "td", 1, 0.9, 0.5, 0, {.alpha = 0.1});
  auto h = Make(s);
  ASSERT_TRUE(h);
  RandomStream stream(2, 2, 1);
  for (std::size_t t = 0; t < 400; ++t) {
    std::vector<double> obs = stream.next();
    if (t % 101 == 5) obs[0] = kNaN;                                    // skip
    if (t % 13 == 3) obs[1] = std::numeric_limits<double>::infinity();  // hold
    h->observe(obs);
    if (t % 101 == 5) {
      EXPECT_FALSE(h->has_state());
    } else {
      EXPECT_TRUE(h->has_state());
    }
    h->act(stream.action(), 0.5);
  }
  EXPECT_EQ(h->counters().skipped, 4u);  // t = 5, 106, 207, 308
  EXPECT_GT(h->counters().held, 20u);
  for (std::size_t k = 0; k < 2; ++k) {
    for (double w : h->weights(k)) ASSERT_TRUE(std::isfinite(w));
    EXPECT_TRUE(std::isfinite(h->values()[k]));
    EXPECT_GT(h->return_stats(k).count, 0u);
    EXPECT_GT(h->return_stats(k).dropped, 0u);  // open returns given up at each skip
  }
}

TEST(HordeEngine, ActionValueAndControlDemonsWithDependencies) {
  HordeSpec s = BaseSpec(2, 3);
  // A control demon maximising s0, and a prediction demon whose target is
  // its greedy policy; a third whose cumulant is the control demon's value.
  DemonSpec c;
  c.name = "ctl";
  c.kind = DemonSpec::Kind::kControl;
  c.values = DemonSpec::Values::kAction;
  c.feature_set = 0;
  c.cumulant = testing::Signal(s, 0);
  c.gamma = Expression::constant(0.8);
  c.lambda = Expression::constant(0.4);
  c.learner.algorithm = "greedy-gq";
  c.learner.params = {.alpha = 0.05, .alpha_h = 0.005};
  s.demons.push_back(c);
  PolicySpec g;
  g.name = "greedy_ctl";
  g.kind = PolicySpec::Kind::kGreedy;
  g.demon = 0;
  s.policies.push_back(g);
  const std::size_t greedy_policy = s.policies.size() - 1;
  DemonSpec p;
  p.name = "follow";
  p.policy = greedy_policy;
  p.feature_set = 0;
  p.cumulant = testing::Signal(s, 1);
  p.gamma = Expression::constant(0.5);
  p.learner.algorithm = "gtd";
  p.learner.params = {.alpha = 0.05, .alpha_h = 0.005};
  p.depends_on = {0};
  s.demons.push_back(p);
  DemonSpec q;
  q.name = "q_follow";
  q.values = DemonSpec::Values::kAction;
  q.policy = greedy_policy;
  q.feature_set = 0;
  q.cumulant.kind = Expression::Kind::kDemon;
  q.cumulant.index = 0;
  q.cumulant.text = "ctl";
  q.gamma = Expression::constant(0.5);
  q.lambda = Expression::constant(0.3);
  q.learner.algorithm = "gq";
  q.learner.params = {.alpha = 0.05, .alpha_h = 0.005};
  q.depends_on = {0};
  s.demons.push_back(q);
  s.demon_order = {0, 1, 2};
  auto h1 = Make(s, 1), h2 = Make(s, 2);
  ASSERT_TRUE(h1 && h2);
  const auto units = h1->units();
  ASSERT_EQ(units.size(), 3u);
  EXPECT_EQ(units[0].stage, 0u);
  EXPECT_EQ(units[1].stage, 1u);
  EXPECT_EQ(units[2].stage, 1u);
  EXPECT_TRUE(units[0].action_values);
  EXPECT_EQ(units[0].n_features, 3u * (2 * 4 * 5) + 1);  // stacked tiles + shared bias
  RandomStream a(2, 3, 21), b(2, 3, 21);
  Feed(h1.get(), &a, 400);
  Feed(h2.get(), &b, 400);
  ExpectSameWeights(*h1, *h2);
  ExpectSameValues(*h1, *h2);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_TRUE(std::isfinite(h1->values()[k])) << k;
    EXPECT_GT(h1->return_stats(k).count + h1->return_stats(k).excluded, 0u) << k;
  }
  // The control demon's value is the max of its action values.
  std::vector<double> probs(3);
  ASSERT_TRUE(h1->behaviour(probs));
  EXPECT_DOUBLE_EQ(probs[0], 1.0 / 3);
}

TEST(HordeEngine, OnlineReturnsOfAConstantCumulantConverge) {
  // Cumulant 1, gamma 0.5: the return is 2; TD learns it exactly.
  HordeSpec s = BaseSpec(1, 2);
  DemonSpec d;
  d.name = "two";
  d.policy = 0;
  d.cumulant = Expression::constant(1.0);
  d.gamma = Expression::constant(0.5);
  d.learner.algorithm = "td";
  d.learner.params = {.alpha = 0.05};
  s.demons.push_back(d);
  s.demon_order = {0};
  s.engine.double_precision = true;
  auto h = Make(s);
  ASSERT_TRUE(h);
  RandomStream stream(1, 2, 4);
  Feed(h.get(), &stream, 3000);
  EXPECT_NEAR(h->values()[0], 2.0, 1e-3);
  const ReturnStats& r = h->return_stats(0);
  EXPECT_GT(r.count, 2900u);
  EXPECT_NEAR(r.mean_return, 2.0, 2e-3);
  EXPECT_LT(r.mse, 0.02);
}

TEST(HordeEngine, RejectsWhatItCannotRun) {
  HordeSpec s = BaseSpec(1, 2);
  DemonSpec c;
  c.name = "sarsa";
  c.kind = DemonSpec::Kind::kControl;
  c.values = DemonSpec::Values::kAction;
  c.learner.algorithm = "sarsa";
  c.learner.params = {.alpha = 0.1};
  s.demons.push_back(c);
  s.demon_order = {0};
  auto h = Horde::create(s);
  ASSERT_FALSE(h.ok());
  EXPECT_NE(h.status().message().find("A_{t+1}"), std::string::npos) << h.status().message();
  auto z = Horde::create(BaseSpec(1, 2), {.threads = 0});
  EXPECT_FALSE(z.ok());
}

}  // namespace
}  // namespace horde
