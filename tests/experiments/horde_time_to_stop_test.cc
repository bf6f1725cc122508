// horde-time-to-stop (Horde section 5.1, figure 3): the behaviour's timer,
// the floor schedule, the error over a window of visits, and the quick
// experiment's finding (the prediction follows each new surface's return).
#include "experiments/horde_time_to_stop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "experiments/experiments.h"

namespace horde::experiments {
namespace {

using time_to_stop::mean_abs_error;
using time_to_stop::resting;
using time_to_stop::surface_of_visit;

TEST(HordeTimeToStop, TimerSpinsThenRestsTwoSecondsEach) {
  EXPECT_FALSE(resting(0));
  EXPECT_FALSE(resting(66));
  EXPECT_TRUE(resting(67));
  EXPECT_TRUE(resting(133));
  EXPECT_FALSE(resting(134));
  EXPECT_TRUE(resting(134 * 9 + 100));
}

TEST(HordeTimeToStop, FloorChangesAfterVisits338And534) {
  // Carpet (0) for visits 1-338, air (1) for 339-534, wood (2) after.
  EXPECT_EQ(surface_of_visit(1, 338, 534), 0);
  EXPECT_EQ(surface_of_visit(338, 338, 534), 0);
  EXPECT_EQ(surface_of_visit(339, 338, 534), 1);
  EXPECT_EQ(surface_of_visit(534, 338, 534), 1);
  EXPECT_EQ(surface_of_visit(535, 338, 534), 2);
  EXPECT_EQ(surface_of_visit(800, 338, 534), 2);
}

TEST(HordeTimeToStop, WindowErrorSkipsUnknownReturns) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> y = {0.0, 5.0, 9.0, 26.0, 20.0};
  const std::vector<double> g = {9.0, 9.0, nan, 26.0, 26.0};
  EXPECT_DOUBLE_EQ(mean_abs_error(y, g, 0, 2), (9.0 + 4.0) / 2.0);
  EXPECT_DOUBLE_EQ(mean_abs_error(y, g, 1, 5), (4.0 + 0.0 + 6.0) / 3.0);  // visit 2 unknown
  EXPECT_DOUBLE_EQ(mean_abs_error(y, g, 3, 10), 3.0);                     // clipped at the end
  EXPECT_TRUE(std::isnan(mean_abs_error(y, g, 2, 3)));
}

TEST(HordeTimeToStop, QuickPredictionTracksTheSurfaceChange) {
  const std::string dir = ::testing::TempDir() + "/horde_time_to_stop_quick";
  std::filesystem::remove_all(dir);
  ExperimentOptions o{
      .quick = true, .out_dir = dir, .threads = 2, .seed = 1, .plots = false, .progress = false};
  Result<ExperimentResult> r = run_horde_time_to_stop(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const ExperimentResult& e = r.value();
  // The surfaces: carpet stops fastest, then the air, then wood
  // (docs/robots/critterbot.md: 9, 26 and 52 steps of 30 ms).
  const double carpet = e.number("mean_return_carpet");
  const double air = e.number("mean_return_air");
  const double wood = e.number("mean_return_wood");
  EXPECT_NEAR(carpet, 9.0, 2.0);
  EXPECT_NEAR(air, 26.0, 3.0);
  EXPECT_NEAR(wood, 52.0, 5.0);
  // The prediction moved up towards each new surface's return after each
  // switch. It ends below the return, more so for the longer stops: while
  // the wheel slows within one tile GQ's h absorbs the self-transitions' TD
  // error (theta - (alpha / alpha_h) h does not move on them), about 15 % on
  // carpet and 35 % on wood with the paper's step sizes; the constant step
  // size adds a little (a tile's value is at its lowest on entry).
  const double y_carpet = e.number("final_prediction_carpet");
  const double y_air = e.number("final_prediction_air");
  const double y_wood = e.number("final_prediction_wood");
  EXPECT_GT(y_air, y_carpet + 0.5 * (air - carpet));
  EXPECT_GT(y_wood, y_air + 0.4 * (wood - air));
  EXPECT_GT(y_carpet, 0.7 * carpet);
  EXPECT_GT(y_air, 0.6 * air);
  EXPECT_GT(y_wood, 0.5 * wood);
  for (double y_over_g : {y_carpet / carpet, y_air / air, y_wood / wood}) EXPECT_LT(y_over_g, 1.05);
  // The twin demon without the gradient correction (alpha_h = 0) is left
  // with the step-size deficit alone: within 20 % of the return (6, 10 and
  // 13 % below in quick mode).
  for (const char* surface : {"carpet", "air", "wood"}) {
    SCOPED_TRACE(surface);
    const double g = e.number(std::string("mean_return_") + surface);
    const double y_gq = e.number(std::string("final_prediction_") + surface);
    const double y_td = e.number(std::string("final_prediction_td_") + surface);
    EXPECT_GT(y_td, y_gq);
    EXPECT_GT(y_td, (1.0 - 0.2) * g);
    EXPECT_LT(y_td, 1.05 * g);
  }
  // ... and the error right after each switch falls well before the next.
  for (const char* s : {"air", "wood"}) {
    SCOPED_TRACE(s);
    const double after = e.number(std::string("error_after_switch_") + s);
    const double before = e.number(std::string("error_before_next_switch_") + s);
    EXPECT_GT(after, 1.4 * before);
  }
  EXPECT_GT(e.number("error_after_switch"), 1.5 * e.number("error_before_next_switch"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/report.md"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/visits.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/summary.csv"));
}

}  // namespace
}  // namespace horde::experiments
