// horde-time-to-obstacle (Horde section 5.1, figure 2): the behaviour's
// timer, the visits to a region, and the quick experiment's finding (the
// prediction on entering each region approaches the actual return).
#include "experiments/horde_time_to_obstacle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "experiments/experiments.h"

namespace horde::experiments {
namespace {

using time_to_obstacle::cycle_phase;
using time_to_obstacle::region_entries;

TEST(HordeTimeToObstacle, TimerCyclesForwardReverseRest) {
  // 70 forward, 50 reverse, 20 rest, then again.
  EXPECT_EQ(cycle_phase(0), 0);
  EXPECT_EQ(cycle_phase(69), 0);
  EXPECT_EQ(cycle_phase(70), 1);
  EXPECT_EQ(cycle_phase(119), 1);
  EXPECT_EQ(cycle_phase(120), 2);
  EXPECT_EQ(cycle_phase(139), 2);
  EXPECT_EQ(cycle_phase(140), 0);
  EXPECT_EQ(cycle_phase(140 * 7 + 75), 1);
}

TEST(HordeTimeToObstacle, RegionEntryIsTheFirstStepOfEachApproachInTheRegion) {
  // Actions: 0 forward, 1 reverse. Two approaches (steps 0-4 and 7-10); the
  // second skips over [190, 200). A reverse step in the region is no entry.
  const std::vector<int> a = {0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0};
  const std::vector<double> ir = {50, 185, 191, 198, 240, 195, 60, 120, 188, 201, 230};
  EXPECT_EQ(region_entries(ir, a, 0, 190, 200), (std::vector<std::int64_t>{2, -1}));
  EXPECT_EQ(region_entries(ir, a, 0, 230, 240), (std::vector<std::int64_t>{-1, 10}));
  EXPECT_EQ(region_entries(ir, a, 0, 0, 100), (std::vector<std::int64_t>{0, -1}));
  // Reverse "approaches" are the runs of action 1.
  EXPECT_EQ(region_entries(ir, a, 1, 190, 200), (std::vector<std::int64_t>{5}));
}

TEST(HordeTimeToObstacle, QuickPredictionApproachesReturn) {
  const std::string dir = ::testing::TempDir() + "/horde_time_to_obstacle_quick";
  std::filesystem::remove_all(dir);
  ExperimentOptions o{
      .quick = true, .out_dir = dir, .threads = 2, .seed = 1, .plots = false, .progress = false};
  Result<ExperimentResult> r = run_horde_time_to_obstacle(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const ExperimentResult& e = r.value();
  for (const char* region : {"190", "210", "230"}) {
    SCOPED_TRACE(region);
    const double early = e.number(std::string("abs_error_first_visits_") + region);
    const double late = e.number(std::string("abs_error_last_visits_") + region);
    const double ret = e.number(std::string("mean_return_") + region);
    const double pred = e.number(std::string("mean_prediction_") + region);
    ASSERT_TRUE(std::isfinite(early) && std::isfinite(late));
    // Most approaches enter each region (the noise may jump one).
    EXPECT_GT(e.number(std::string("visits_") + region), 25.0);
    // Learned: the late error is well below the early one (the first
    // predictions are 0) and a fraction of the return itself. What is left
    // is mostly the constant step size's bias (alpha = 0.3: the value on
    // entering a region is its lowest of the visit), about 2 steps.
    EXPECT_LT(late, 0.5 * early);
    EXPECT_LT(late, 0.4 * ret);
    EXPECT_NEAR(pred, ret, 0.4 * ret);
    EXPECT_GT(ret, 1.0);
  }
  // The nearer region is nearer the wall: fewer steps to go.
  EXPECT_GT(e.number("mean_return_190"), e.number("mean_return_210"));
  EXPECT_GT(e.number("mean_return_210"), e.number("mean_return_230"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/report.md"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/visits.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/summary.csv"));
}

}  // namespace
}  // namespace horde::experiments
