// The Collision case study (thesis chapter 8): the excursion method's pieces
// computed by hand, the horde file's features, and the quick experiment.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "experiments/collision/collision.h"
#include "experiments/common.h"
#include "experiments/experiments.h"
#include "horde/experiments/experiment.h"
#include "horde/experiments/sweep.h"
#include "horde/features/feature_set.h"
#include "horde/robots/robot.h"

namespace horde {
namespace {

namespace col = experiments::collision;

#if defined(__SANITIZE_ADDRESS__) || !defined(NDEBUG)
constexpr bool kSlowBuild = true;
#else
constexpr bool kSlowBuild = false;
#endif

constexpr std::size_t kExcursions = 4;

// A short run of data (4 excursions, about 2,500 simulated steps), shared by
// the tests below; nullptr if it failed.
const SweepRunData* SmallRun() {
  static const std::shared_ptr<const SweepRunData> data = [] {
    auto r = col::prepare_excursions(7, kExcursions);
    EXPECT_TRUE(r.ok()) << r.status().message();
    return r.ok() ? r.value() : nullptr;
  }();
  return data.get();
}

TEST(ThesisCollision, ReturnIsGammaToTheStepsBeforeTheFirstBump) {
  // A bump at the third step: C = 0, 0, 1 and gamma = 0.97, 0.97, 0, so
  // G = 0.97^2 (thesis 8.2: gamma 0.97, 0 at a bump).
  const std::vector<double> c = {0, 0, 1, 1, 0};
  const std::vector<double> g = {0.97, 0.97, 0, 0, 0.97};
  EXPECT_DOUBLE_EQ(col::excursion_return(c, g), 0.97 * 0.97);
  // A bump at once: G = 1. No bump in the excursion: G = 0.
  EXPECT_DOUBLE_EQ(col::excursion_return(std::vector<double>{1}, std::vector<double>{0}), 1.0);
  const std::vector<double> none(100, 0.0), gs(100, 0.97);
  EXPECT_DOUBLE_EQ(col::excursion_return(none, gs), 0.0);
  // A general signal: 0.5 + 0.9 * 0.25.
  EXPECT_DOUBLE_EQ(
      col::excursion_return(std::vector<double>{0.5, 0.25}, std::vector<double>{0.9, 0.5}),
      0.5 + 0.9 * 0.25);
}

TEST(ThesisCollision, AbtdPsiComesFromThePoliciesProbabilities) {
  // pi = forward always, b = forward 0.9 / left 0.1: max(pi, b) is 1 for
  // forward and 0.1 for left, so psi0 = 1 / 1 and psi_max = 1 / 0.1
  // (docs/learners.md, after Mahmood et al. 2017).
  const std::vector<double> pi = {1.0, 0.0}, b = {0.9, 0.1};
  const auto [psi0, psi_max] = experiments::abtd_psi(pi, b);
  EXPECT_DOUBLE_EQ(psi0, 1.0);
  EXPECT_DOUBLE_EQ(psi_max, 10.0);
  // An action neither policy takes does not count.
  const std::vector<double> pi3 = {1.0, 0.0, 0.0}, b3 = {0.5, 0.5, 0.0};
  EXPECT_DOUBLE_EQ(experiments::abtd_psi(pi3, b3).second, 2.0);
}

TEST(ThesisCollision, RandomPixelsAreDistinctAndDeterministic) {
  const auto a = col::random_pixels(2018, 20, 15, 50);
  const auto b = col::random_pixels(2018, 20, 15, 50);
  const auto c = col::random_pixels(2019, 20, 15, 50);
  ASSERT_EQ(a.size(), 50u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  std::set<std::pair<int, int>> distinct(a.begin(), a.end());
  EXPECT_EQ(distinct.size(), 50u);
  for (const auto& [r, col] : a) {
    EXPECT_GE(r, 0);
    EXPECT_LT(r, 15);
    EXPECT_GE(col, 0);
    EXPECT_LT(col, 20);
  }
}

TEST(ThesisCollision, HordeFileHasThePixelsOfSeed2018AndTheThesisFeatures) {
  auto spec = experiments::shipped_horde("thesis_collision.toml");
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  const HordeSpec& s = spec.value();
  // The 150 tile-coded inputs are the r, g, b of random_pixels(2018, 20, 15, 50).
  std::vector<std::string> want;
  for (const auto& [r, c] : col::random_pixels(2018, 20, 15, 50))
    for (const char* ch : {"r", "g", "b"})
      want.push_back("cam_" + std::to_string(r) + "_" + std::to_string(c) + "_" + ch);
  ASSERT_EQ(s.feature_sets.size(), 1u);
  const FeatureSetConfig& cfg = s.feature_sets[0].config;
  ASSERT_EQ(cfg.components.size(), 1u);
  const auto* tiles = std::get_if<TileCoderConfig>(&cfg.components[0]);
  ASSERT_NE(tiles, nullptr);
  ASSERT_EQ(tiles->inputs.size(), 150u);
  for (std::size_t k = 0; k < 150; ++k) {
    EXPECT_EQ(s.signals[tiles->inputs[k].index].sensor, want[k]) << k;
    EXPECT_EQ(tiles->inputs[k].tiles, 4);
  }
  EXPECT_EQ(tiles->num_tilings, 8);
  EXPECT_EQ(tiles->layout, TilingLayout::kIndependent);
  auto fs = FeatureSet::create(cfg);
  ASSERT_TRUE(fs.ok()) << fs.status().message();
  EXPECT_EQ(fs.value().size(), 9600u);
  EXPECT_EQ(fs.value().max_active(), 1200u);
  // The question: forward, gamma 0.97 and 0 at a bump, cumulant = bump.
  ASSERT_EQ(s.demons.size(), 1u);
  EXPECT_EQ(s.policies[s.demons[0].policy].probabilities, (std::vector<double>{1.0, 0.0}));
  EXPECT_EQ(s.policies[s.behaviour].probabilities, (std::vector<double>{0.9, 0.1}));
  // Every pixel is a sensor of the Kobuki with the 20 x 15 camera.
  auto robot = make_robot("kobuki", {.seed = 1, .settings = {{"camera", "20x15"}}});
  ASSERT_TRUE(robot.ok());
  std::set<std::string> sensors;
  for (const SensorInfo& i : robot.value()->info().sensors) sensors.insert(i.name);
  for (const std::string& w : want) EXPECT_TRUE(sensors.count(w)) << w;
}

TEST(ThesisCollision, RecordedStatesHave1200ActiveOf9600Features) {
  if (kSlowBuild) GTEST_SKIP() << "simulates a run: Release only";
  ASSERT_NE(SmallRun(), nullptr);
  const SweepRunData& d = *SmallRun();
  EXPECT_EQ(col::feature_count(d), 9600u);
  const auto xs = col::recorded_features(d);
  ASSERT_GT(xs.size(), 100u);
  for (const auto& x : xs) {
    ASSERT_EQ(x.size(), 1200u);  // 150 inputs x 8 tilings: the IHT never collides
    for (FeatureIndex i : x) ASSERT_LT(i, 9600u);
    EXPECT_EQ(std::set<FeatureIndex>(x.begin(), x.end()).size(), 1200u);
  }
}

TEST(ThesisCollision, SameSeedGivesTheSameRun) {
  if (kSlowBuild) GTEST_SKIP() << "simulates a run: Release only";
  ASSERT_NE(SmallRun(), nullptr);
  auto again = col::prepare_excursions(7, kExcursions);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(col::recorded_features(*again.value()), col::recorded_features(*SmallRun()));
  EXPECT_EQ(col::sample_returns(*again.value()), col::sample_returns(*SmallRun()));
  EXPECT_EQ(col::run_cycles(*again.value()), col::run_cycles(*SmallRun()));
  // Another seed, another run.
  auto other = col::prepare_excursions(8, kExcursions);
  ASSERT_TRUE(other.ok());
  EXPECT_NE(col::sample_returns(*other.value()), col::sample_returns(*SmallRun()));
}

TEST(ThesisCollision, PhasesHaveTheThesisLengths) {
  if (kSlowBuild) GTEST_SKIP() << "simulates a run: Release only";
  ASSERT_NE(SmallRun(), nullptr);
  const SweepRunData& d = *SmallRun();
  const auto cycles = col::run_cycles(d);
  ASSERT_EQ(cycles.size(), kExcursions);
  std::size_t learning = 0;
  for (const auto& [learn, excursion, recovery, reflex, bumps, first_bump] : cycles) {
    learning += learn;
    // Excursion: the target policy for at most 100 steps, ending at the
    // first bump (the return is then known).
    EXPECT_GE(excursion, 1u);
    EXPECT_LE(excursion, 100u);
    EXPECT_EQ(first_bump == 0 ? 100u : first_bump, excursion);
    // Recovery: U(100, 200) behaviour steps.
    EXPECT_GE(recovery, 100u);
    EXPECT_LE(recovery, 200u);
    // Each bump costs one reflex turn of 25 to 50 steps.
    EXPECT_GE(reflex, 25 * bumps);
    EXPECT_LE(reflex, 50 * bumps);
  }
  // Every recorded transition is a learning-phase step.
  EXPECT_EQ(learning, col::learning_steps(d));
}

TEST(ThesisCollision, SampleReturnsAreComputedFromTheExcursionsBumps) {
  if (kSlowBuild) GTEST_SKIP() << "simulates a run: Release only";
  ASSERT_NE(SmallRun(), nullptr);
  const SweepRunData& d = *SmallRun();
  const auto cycles = col::run_cycles(d);
  const auto returns = col::sample_returns(d);
  ASSERT_EQ(returns.size(), cycles.size());
  for (std::size_t e = 0; e < cycles.size(); ++e) {
    const std::size_t k = cycles[e][5];  // the step of the first bump, 0 if none
    const double by_hand = k == 0 ? 0.0 : std::pow(0.97, static_cast<double>(k - 1));
    EXPECT_NEAR(returns[e], by_hand, 1e-12) << "excursion " << e;
  }
}

TEST(ThesisCollision, EvaluateRowsStartAtZeroAndRejectControlLearners) {
  if (kSlowBuild) GTEST_SKIP() << "simulates a run: Release only";
  SweepTask task = experiments::collision_task();
  EXPECT_EQ(task.name, "thesis-collision");
  EXPECT_EQ(task.metrics, std::vector<std::string>{"msre"});
  ASSERT_NE(SmallRun(), nullptr);
  const SweepRunData& d = *SmallRun();
  SweepCell cell{.learner = "td", .params = {{"alpha", 0.1 / 8 / 16}, {"lambda", 0.0}}};
  auto rows = task.evaluate(cell, d, true);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  // ~100 learning steps per excursion, a point every 4 steps.
  ASSERT_GT(rows.value().size(), 20u);
  // Before learning, w = 0: the MSRE is the mean squared return.
  double g2 = 0.0;
  for (double g : col::sample_returns(d)) g2 += g * g / static_cast<double>(kExcursions);
  EXPECT_DOUBLE_EQ(rows.value()[0].x, 0.0);
  EXPECT_NEAR(rows.value()[0].metrics[0], g2, 1e-12);
  // Evaluation points every 4 steps (as many as the excursions: ~100 points).
  for (std::size_t i = 1; i < rows.value().size(); ++i)
    EXPECT_DOUBLE_EQ(rows.value()[i].x, 4.0 * static_cast<double>(i));
  EXPECT_LE(rows.value().back().x, static_cast<double>(col::learning_steps(d)));
  EXPECT_GT(rows.value().back().x + 4.0, static_cast<double>(col::learning_steps(d)));
  // A step size far too big diverges: its rows turn +inf and stay so.
  SweepCell big{.learner = "td", .params = {{"alpha", 1.0}, {"lambda", 0.0}}};
  auto bad = task.evaluate(big, d, true);
  ASSERT_TRUE(bad.ok());
  EXPECT_EQ(bad.value().size(), rows.value().size());
  EXPECT_TRUE(std::isinf(bad.value().back().metrics[0]));
  SweepCell control{.learner = "greedy-gq", .params = {{"alpha", 0.01}}};
  EXPECT_FALSE(task.evaluate(control, d, true).ok());
}

TEST(ThesisCollision, QuickMsreFallsOverTraining) {
  if (kSlowBuild) GTEST_SKIP() << "the quick experiment runs in Release only";
  const std::string dir = ::testing::TempDir() + "/thesis_collision_quick";
  std::filesystem::remove_all(dir);
  ExperimentOptions o{
      .quick = true, .out_dir = dir, .threads = 1, .seed = 1, .plots = false, .progress = false};
  auto r = experiments::run_thesis_collision(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const ExperimentResult& res = r.value();
  for (const char* l : {"td", "gtd"}) {
    const std::string p = std::string(l) + "_lambda0_";
    const double start = res.number(p + "initial_msre");
    const double end = res.number(p + "final_msre");
    ASSERT_TRUE(std::isfinite(start)) << l;
    ASSERT_TRUE(std::isfinite(end)) << l;
    EXPECT_LT(end, 0.8 * start) << l;
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/report.md"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/learning_curves.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/best_settings.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/step_size_sensitivity.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/sweep/results.csv"));
  EXPECT_EQ(res.number("runs"), 2.0);
  EXPECT_EQ(res.number("excursions_per_run"), 10.0);
}

}  // namespace
}  // namespace horde
