// horde-light-seeking (Sutton et al. 2011, section 5.3): the feature counts of
// the paper on real observations, the test's start heading, and the quick
// run's finding.
#include "experiments/horde_light_seeking.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "experiments/experiments.h"
#include "horde/features/feature_set.h"
#include "horde/questions/horde_file.h"
#include "horde/robots/robot.h"

namespace horde {
namespace {

TEST(HordeLightSeeking, FacingAwayFromTheLampLooksFromItThroughTheCentre) {
  using experiments::heading_away_from;
  EXPECT_NEAR(heading_away_from(0, 0, 0, -1), 90.0, 1e-12);  // a lamp due south: face north
  EXPECT_NEAR(heading_away_from(0, 0, 1, 0), 180.0, 1e-12);  // due east: face west
  // The simulated pen's lamp at (-0.5, -1.18): atan2(1.18, 0.5).
  EXPECT_NEAR(heading_away_from(0, 0, -0.5, -1.18), 67.036, 1e-3);
}

// On the robot's own readings x(s) has the paper's 32 x 4 + 1 = 129 active
// features, and phi(s, a) over the 27 actions its 27,675 (section 5.3).
TEST(HordeLightSeeking, EveryObservationActivates129OfThe27675Features) {
  const HordeSpec spec =
      load_horde_file(std::string(HORDE_SOURCE_DIR) + "/examples/hordes/light_seeking.toml")
          .value();
  const FeatureSetSpec& fs = spec.feature_sets[spec.demons[0].feature_set];
  FeatureSet set = FeatureSet::create(fs.config).value();
  EXPECT_EQ(feature_set_layout(fs).value().phi_size(spec.actions.size()), 27675u);
  auto robot =
      make_robot("critterbot", {.seed = 3, .time_step = 0.5, .action_set = "wheels27"}).value();
  std::vector<double> readings(robot->info().sensors.size());
  std::vector<double> signals(spec.signals.size(), std::nan(""));
  SparseVector x = set.make_vector();
  for (int t = 0; t < 20; ++t) {
    robot->observe(readings);
    for (std::size_t i : spec.sensor_signals())
      for (std::size_t r = 0; r < readings.size(); ++r)
        if (robot->info().sensors[r].name == spec.signals[i].sensor) signals[i] = readings[r];
    ASSERT_TRUE(set.compute(signals, &x));
    EXPECT_EQ(x.size(), 129u);
    robot->step(static_cast<std::size_t>(t * 7 % 27));
  }
}

TEST(HordeLightSeeking, QuickLearnedEndsNearerTheLightThanRandom) {
  const std::string dir = ::testing::TempDir() + "/horde_light_seeking_quick";
  std::filesystem::remove_all(dir);
  const Result<ExperimentResult> r = experiments::run_horde_light_seeking(
      {.quick = true, .out_dir = dir, .threads = 1, .seed = 1, .plots = false, .progress = false});
  ASSERT_TRUE(r.ok()) << r.status().message();
  const double learned = r.value().number("learned_final_light");
  const double random = r.value().number("random_final_light");
  EXPECT_GT(learned, 2.0 * random) << "learned " << learned << ", random " << random;
  EXPECT_GT(learned, r.value().number("start_light"));
  for (const char* file : {"report.md", "light_per_step.csv", "test_runs.csv", "numbers.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + file)) << file;
}

}  // namespace
}  // namespace horde
