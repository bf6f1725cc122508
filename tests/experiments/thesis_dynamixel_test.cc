// thesis-dynamixel (thesis chapter 6, AAMAS section 4): the features of the
// shipped horde file (2 x 8 x 4 = 64, 8 active), the behaviour's
// probabilities and ratios, the evaluation samples' returns, the MSRE, one
// cell's learning curve, and the quick experiment's finding (the MSRE of each
// learner's best setting falls over training).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "experiments/common.h"
#include "experiments/dynamixel/dynamixel.h"
#include "experiments/experiments.h"
#include "horde/features/feature_set.h"

namespace horde::experiments {
namespace {

using dynamixel::EvalSample;
using dynamixel::RunData;

// One short run shared by the tests (simulating it is the slow part).
const RunData& ShortRun() {
  static const std::shared_ptr<const RunData> run = [] {
    dynamixel::RunShape shape{.steps = 1500, .samples = 4, .eval_every = 50};
    auto r = dynamixel::record_run(7, shape);
    EXPECT_TRUE(r.ok()) << r.status().message();
    return r.ok() ? r.value() : std::make_shared<const RunData>();
  }();
  return *run;
}

// x(S) of the shipped feature set for an angle and a direction, computed
// through the horde file's signals.
class Features {
 public:
  Features() {
    auto spec = shipped_horde(dynamixel::kHordeFile);
    EXPECT_TRUE(spec.ok()) << spec.status().message();
    spec_ = spec.value();
    auto fs = FeatureSet::create(spec_.feature_sets[spec_.demons[0].feature_set].config);
    EXPECT_TRUE(fs.ok()) << fs.status().message();
    fs_ = std::make_unique<FeatureSet>(std::move(fs).value());
  }
  std::set<FeatureIndex> at(double angle, bool up) {
    std::vector<double> signals(spec_.signals.size(), 0.0);
    signals[spec_.find_signal("angle")] = angle;
    signals[spec_.find_signal("up")] = up ? 1.0 : 0.0;
    SparseVector x = fs_->make_vector();
    EXPECT_TRUE(fs_->compute(signals, &x));
    return {x.indices().begin(), x.indices().end()};
  }
  const FeatureSet& set() const { return *fs_; }

 private:
  HordeSpec spec_;
  std::unique_ptr<FeatureSet> fs_;
};

std::size_t Shared(const std::set<FeatureIndex>& a, const std::set<FeatureIndex>& b) {
  std::size_t n = 0;
  for (FeatureIndex i : a) n += b.count(i);
  return n;
}

TEST(ThesisDynamixel, AngleTiledWithEightTilingsOfFourTilesStackedPerDirection) {
  Features f;
  EXPECT_EQ(f.set().size(), 64u);
  EXPECT_EQ(f.set().max_active(), 8u);
  std::set<FeatureIndex> all;
  for (double a = -0.1; a <= 1.6 + 1e-9; a += 0.01) {
    for (bool up : {false, true}) {
      const std::set<FeatureIndex> x = f.at(a, up);
      EXPECT_EQ(x.size(), 8u) << a;
      all.insert(x.begin(), x.end());
    }
  }
  // Every tile of every tiling is reached over [-0.1, 1.6], and no more.
  EXPECT_EQ(all.size(), 64u);
  EXPECT_LT(*all.rbegin(), 64u);
  // The two directions never share a feature; nearby angles share most.
  EXPECT_EQ(Shared(f.at(0.7, true), f.at(0.7, false)), 0u);
  EXPECT_GE(Shared(f.at(0.7, true), f.at(0.72, true)), 7u);
  // Tiles of 0.55 rad offset by 0.069: 0.3 rad apart share 8 - 0.3/0.069 = 3.6.
  const std::size_t far = Shared(f.at(0.7, true), f.at(1.0, true));
  EXPECT_TRUE(far == 3 || far == 4) << far;
  EXPECT_EQ(Shared(f.at(-0.1, false), f.at(1.6, false)), 0u);
}

TEST(ThesisDynamixel, RecordedStatesHaveEightOfSixtyFourFeatures) {
  const RunData& d = ShortRun();
  ASSERT_EQ(d.n_features, 64u);
  ASSERT_EQ(d.n_active, 8u);
  ASSERT_EQ(d.x.size(), (d.steps + 1) * 8);
  std::set<FeatureIndex> seen;
  for (std::size_t t = 0; t <= d.steps; ++t) {
    const SparseView x = d.features(t);
    std::set<FeatureIndex> s(x.indices.begin(), x.indices.end());
    EXPECT_EQ(s.size(), 8u) << t;
    seen.insert(s.begin(), s.end());
  }
  // 1,500 steps sweep the arm up and down about 25 times. The readings stay
  // within [-0.03, 1.53], so a few edge tiles of [-0.1, 1.6] are never seen
  // (tiling 0's last tile starts at 1.55).
  EXPECT_GE(seen.size(), 56u);
  EXPECT_LT(*seen.rbegin(), 64u);
}

TEST(ThesisDynamixel, BehaviourTakesTheOppositeDirectionTenPercentOfTheTime) {
  const RunData& d = ShortRun();
  ASSERT_EQ(d.rho.size(), d.steps);
  std::size_t reversed = 0;
  for (std::size_t t = 0; t < d.steps; ++t) {
    if (d.action[t] == 0) {  // continue: the target policy's action
      EXPECT_DOUBLE_EQ(d.pi[t], 1.0);
      EXPECT_DOUBLE_EQ(d.mu[t], 0.9);
      EXPECT_DOUBLE_EQ(d.rho[t], 1.0 / 0.9);  // "1.11" (thesis 6.3)
    } else {
      ++reversed;
      EXPECT_DOUBLE_EQ(d.pi[t], 0.0);
      EXPECT_DOUBLE_EQ(d.mu[t], 0.1);
      EXPECT_DOUBLE_EQ(d.rho[t], 0.0);
    }
  }
  // Binomial(1500, 0.1): sd 0.0077.
  EXPECT_NEAR(static_cast<double>(reversed) / static_cast<double>(d.steps), 0.1, 0.03);
  // ABTD's constants: max(pi, b) is 1 for continue and 0.1 for reverse.
  EXPECT_DOUBLE_EQ(d.psi0, 1.0);
  EXPECT_DOUBLE_EQ(d.psi_max, 10.0);
}

TEST(ThesisDynamixel, CumulantIsOneAndGammaZeroExactlyAtTheTarget) {
  const RunData& d = ShortRun();
  ASSERT_EQ(d.gamma.size(), d.steps + 1);
  std::size_t arrivals = 0;
  for (std::size_t t = 0; t < d.steps; ++t) {
    const bool at = d.cumulant[t] == 1.0;
    EXPECT_TRUE(at || d.cumulant[t] == 0.0);
    EXPECT_DOUBLE_EQ(d.gamma[t + 1], at ? 0.0 : 0.9);  // gamma(S_{t+1}) with C_{t+1}
    arrivals += at && d.gamma[t] != 0.0 ? 1 : 0;
  }
  // A cycle is about 60 steps; reversals stretch some.
  EXPECT_GT(arrivals, 10u);
  EXPECT_LT(arrivals, 30u);
}

TEST(ThesisDynamixel, TruncatedReturnByHand) {
  // G = C1 + g1 C2 + g1 g2 C3 = 0 + 0.9 * 0 + 0.81 * 1, then nothing after g3 = 0.
  const std::vector<double> c = {0, 0, 1, 1};
  const std::vector<double> g = {0.9, 0.9, 0, 0.9};
  EXPECT_DOUBLE_EQ(dynamixel::truncated_return(c, g), 0.81);
  EXPECT_DOUBLE_EQ(
      dynamixel::truncated_return(std::vector<double>{0.5, 2.0}, std::vector<double>{0.5, 0.0}),
      0.5 + 0.5 * 2.0);
}

TEST(ThesisDynamixel, EachSampleReturnIsGammaToTheStepsBeforeTheTarget) {
  const RunData& d = ShortRun();
  ASSERT_EQ(d.samples.size(), 4u);
  for (const EvalSample& e : d.samples) {
    ASSERT_EQ(e.cumulants.size(), 70u);
    ASSERT_EQ(e.gammas.size(), 70u);
    EXPECT_EQ(e.x.size(), 8u);
    // Following the target policy the arm reaches 1.5 rad within a cycle.
    const auto first = std::find(e.cumulants.begin(), e.cumulants.end(), 1.0);
    ASSERT_NE(first, e.cumulants.end());
    const auto k = static_cast<double>(first - e.cumulants.begin());  // steps before it
    for (std::size_t j = 0; j < static_cast<std::size_t>(k); ++j)
      EXPECT_DOUBLE_EQ(e.gammas[j], 0.9);
    EXPECT_DOUBLE_EQ(e.gammas[static_cast<std::size_t>(k)], 0.0);
    EXPECT_NEAR(e.ret, std::pow(0.9, k), 1e-12);
    EXPECT_LE(k, 62.0);
  }
}

TEST(ThesisDynamixel, MsreOfATinyExample) {
  std::vector<EvalSample> samples(2);
  samples[0].x = {0, 1};
  samples[0].ret = 1.0;
  samples[1].x = {2};
  samples[1].ret = 0.5;
  const std::vector<double> w = {0.25, 0.5, 1.0};
  // v = 0.75 and 1.0: ((0.75 - 1)^2 + (1 - 0.5)^2) / 2 = (0.0625 + 0.25) / 2.
  const double m =
      dynamixel::msre(samples, [&](SparseView x) { return x.dot(std::span<const double>(w)); });
  EXPECT_DOUBLE_EQ(m, 0.15625);
}

TEST(ThesisDynamixel, ACellLearnsAndEvaluatesEveryFiftySteps) {
  const RunData& d = ShortRun();
  SweepCell td{.learner = "td", .params = {{"alpha", 0.1 / 8}, {"lambda", 0.0}}};
  auto rows = dynamixel::learn_cell(td, d);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  ASSERT_EQ(rows.value().size(), 1500u / 50 + 1);
  EXPECT_EQ(rows.value().front().x, 0.0);
  EXPECT_EQ(rows.value().back().x, 1500.0);
  // w = 0 at first: the MSRE is the mean squared return.
  double g2 = 0.0;
  for (const EvalSample& e : d.samples) g2 += e.ret * e.ret / 4.0;
  EXPECT_DOUBLE_EQ(rows.value().front().metrics[0], g2);
  EXPECT_LT(rows.value().back().metrics[0], 0.5 * g2);
  // A sweep cell keeps fewer points (every 400 steps, and the end), the same
  // learning: its points are the same numbers.
  auto sparse = dynamixel::learn_cell(td, d, 400);
  ASSERT_TRUE(sparse.ok());
  ASSERT_EQ(sparse.value().size(), 5u);  // 0, 400, 800, 1200, 1500
  EXPECT_EQ(sparse.value()[2].x, 800.0);
  EXPECT_EQ(sparse.value()[2].metrics[0], rows.value()[16].metrics[0]);
  EXPECT_EQ(sparse.value().back().metrics[0], rows.value().back().metrics[0]);

  // Every learner of the thesis runs; ABTD without a lambda.
  for (const char* name : {"gtd", "gtd2", "htd", "pgtd", "pgtd2", "etd", "etdb", "ptd"}) {
    SweepCell c{.learner = name, .params = {{"alpha", 0.1 / 8}, {"lambda", 0.6}}};
    if (std::string(name) == "etdb") c.params.push_back({"beta", 0.4});
    if (std::string(name).find("gtd") != std::string::npos || std::string(name) == "htd")
      c.params.push_back({"eta", 0.25});
    auto r = dynamixel::learn_cell(c, d);
    ASSERT_TRUE(r.ok()) << name << ": " << r.status().message();
    EXPECT_TRUE(std::isfinite(r.value().back().metrics[0])) << name;
  }
  SweepCell abtd{.learner = "abtd", .params = {{"alpha", 0.1 / 8}, {"zeta", 0.5}}};
  EXPECT_TRUE(dynamixel::learn_cell(abtd, d).ok());
  SweepCell no_lambda{.learner = "td", .params = {{"alpha", 0.1 / 8}}};
  EXPECT_FALSE(dynamixel::learn_cell(no_lambda, d).ok());
  SweepCell control{.learner = "q", .params = {{"alpha", 0.1}, {"lambda", 0.0}}};
  EXPECT_FALSE(dynamixel::learn_cell(control, d).ok());
}

TEST(ThesisDynamixel, ADivergingCellGivesNaNFromThenOn) {
  const RunData& d = ShortRun();
  SweepCell etd{.learner = "etd", .params = {{"alpha", 0.1 * 8 / 8}, {"lambda", 0.0}}};
  auto rows = dynamixel::learn_cell(etd, d);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  bool nan = false;
  for (const SweepRow& r : rows.value()) {
    if (nan) {
      EXPECT_TRUE(std::isnan(r.metrics[0]));
    }
    nan = nan || std::isnan(r.metrics[0]);
  }
}

TEST(ThesisDynamixel, QuickMsreFallsOverTraining) {
  const std::string dir = ::testing::TempDir() + "/thesis-dynamixel-quick";
  std::filesystem::remove_all(dir);
  auto r = run_thesis_dynamixel(
      {.quick = true, .out_dir = dir, .threads = 1, .plots = false, .progress = false});
  ASSERT_TRUE(r.ok()) << r.status().message();
  const ExperimentResult& res = r.value();
  // w = 0 predicts 0 for returns of 0.9^k: its MSRE is the mean squared return.
  EXPECT_GT(res.number("msre_initial"), 0.01);
  for (const char* l :
       {"td", "gtd", "gtd2", "htd", "pgtd", "pgtd2", "etd", "etdb", "abtd", "ptd"}) {
    for (const char* lambda : {"lambda0", "lambda0.95"}) {
      const double first = res.number(std::string("msre_first_") + l + "_" + lambda);
      const double final = res.number(std::string("msre_final_") + l + "_" + lambda);
      EXPECT_DOUBLE_EQ(first, res.number("msre_initial")) << l << " " << lambda;
      EXPECT_LT(final, 0.5 * first) << l << " " << lambda;
    }
  }
  // The thesis' findings, which even the quick mode shows: ETD(0) ends below
  // TD(0) (figure 6.2), and traces help TD (figure 6.6).
  EXPECT_LT(res.number("msre_final_etd_lambda0"), res.number("msre_final_td_lambda0"));
  EXPECT_GT(res.number("traces_gain_td"), 1.0);
  for (const char* f : {"report.md", "best.csv", "curves.csv", "step_size.csv", "lambda.csv",
                        "numbers.csv", "sweep/results.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
}

}  // namespace
}  // namespace horde::experiments
