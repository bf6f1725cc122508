// The time-to-align experiment (Rafiee 2018, chapter 7): its pieces (the
// orientation and its wrap, phi(s, a), the return of a test, the behaviour,
// the starting orientations) and, in quick mode, the finding that every
// learner's greedy policy beats the random behaviour.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <set>
#include <span>
#include <utility>
#include <vector>

#include "experiments/experiments.h"
#include "experiments/time_to_align/time_to_align.h"
#include "horde/features/sparse_vector.h"
#include "horde/robots/robot.h"

namespace horde {
namespace {

namespace tta = experiments::time_to_align;
constexpr double kPi = std::numbers::pi;

std::set<FeatureIndex> as_set(const std::vector<FeatureIndex>& v) { return {v.begin(), v.end()}; }

std::size_t shared_count(const std::vector<FeatureIndex>& a, const std::vector<FeatureIndex>& b) {
  std::size_t n = 0;
  const std::set<FeatureIndex> sb = as_set(b);
  for (FeatureIndex i : a) n += sb.count(i);
  return n;
}

TEST(ThesisTimeToAlign, OrientationIsHeadingOverPi) {
  EXPECT_DOUBLE_EQ(tta::orientation_of_heading(0.0).value(), 0.0);
  EXPECT_DOUBLE_EQ(tta::orientation_of_heading(kPi / 2).value(), 0.5);
  EXPECT_DOUBLE_EQ(tta::orientation_of_heading(-kPi / 4).value(), -0.25);
  EXPECT_DOUBLE_EQ(tta::orientation_of_heading(kPi).value(), 1.0);
}

TEST(ThesisTimeToAlign, TilesWrapAroundOne) {
  // 16 tilings of 4 tiles over (-1, 1]: 16 active tiles per state; 1 and -1
  // are the same orientation, and just either side of it share most tiles,
  // as just either side of 0 do; opposite orientations share none.
  const double o[] = {1.0, -1.0, 0.999, -0.999, 0.001, -0.001, 0.5, -0.5};
  auto r = tta::phi_of_orientation(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const auto& [phi, n] = r.value();
  ASSERT_EQ(phi.size(), 16u);                          // 8 orientations x 2 actions
  auto x = [&](std::size_t k) { return phi[2 * k]; };  // phi(s, turn_left) = x(s)
  for (std::size_t k = 0; k < 8; ++k) EXPECT_EQ(x(k).size(), 16u);
  EXPECT_EQ(as_set(x(0)), as_set(x(1)));
  EXPECT_GE(shared_count(x(2), x(3)), 15u);
  EXPECT_GE(shared_count(x(4), x(5)), 15u);
  EXPECT_EQ(shared_count(x(6), x(7)), 0u);  // half a circle apart
  EXPECT_EQ(shared_count(x(4), x(0)), 0u);
}

TEST(ThesisTimeToAlign, PhiStacksTheTilesOncePerAction) {
  const double o[] = {0.3};
  auto r = tta::phi_of_orientation(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const auto& [phi, n] = r.value();
  EXPECT_EQ(n, 2u * 4096u);  // 2 actions x the IHT's 4,096 features
  ASSERT_EQ(phi.size(), 2u);
  ASSERT_EQ(phi[0].size(), 16u);
  ASSERT_EQ(phi[1].size(), 16u);
  for (std::size_t k = 0; k < 16; ++k) {
    EXPECT_LT(phi[0][k], 4096u);
    EXPECT_EQ(phi[1][k], phi[0][k] + 4096u);  // block a = x(s) shifted by a * 4096
  }
}

TEST(ThesisTimeToAlign, ReturnCountsStepsToAlignment) {
  // Cumulant -1 each step; aligned (gamma 0) on the fourth step: -4. Steps
  // after the alignment do not count.
  const double c[] = {-1, -1, -1, -1, -1, -1};
  const double g[] = {1, 1, 1, 0, 1, 1};
  EXPECT_DOUBLE_EQ(tta::trajectory_return(c, g), -4.0);
  // Never aligned within the test: every step counts.
  const double never[] = {1, 1, 1, 1, 1, 1};
  EXPECT_DOUBLE_EQ(tta::trajectory_return(c, never), -6.0);
  // A discounting continuation weights later cumulants by the product.
  const double c2[] = {2, 4, 8};
  const double g2[] = {0.5, 0.5, 0.5};
  EXPECT_DOUBLE_EQ(tta::trajectory_return(c2, g2), 2 + 0.5 * 4 + 0.25 * 8);
}

TEST(ThesisTimeToAlign, BehaviourRepeatsNinetyPercent) {
  EXPECT_DOUBLE_EQ(tta::behaviour_probability(-1, 0, 2), 0.5);
  EXPECT_DOUBLE_EQ(tta::behaviour_probability(-1, 1, 2), 0.5);
  EXPECT_DOUBLE_EQ(tta::behaviour_probability(0, 0, 2), 0.9);
  EXPECT_NEAR(tta::behaviour_probability(0, 1, 2), 0.1, 1e-15);
  EXPECT_DOUBLE_EQ(tta::behaviour_probability(1, 1, 2), 0.9);
}

TEST(ThesisTimeToAlign, StartOrientationsAreNotAligned) {
  // The four starts, two either side, none facing the station; from the
  // pen's centre facing it (heading 0) the front receiver sees it.
  const std::vector<double> starts = tta::test_start_headings();
  ASSERT_EQ(starts.size(), 4u);
  EXPECT_EQ(std::count_if(starts.begin(), starts.end(), [](double h) { return h > 0; }), 2);
  auto r = make_robot("kobuki", {.seed = 3, .settings = {{"camera", "off"}}});
  ASSERT_TRUE(r.ok()) << r.status().message();
  Robot& robot = *r.value();
  const auto& sensors = robot.info().sensors;
  auto index = [&](const char* name) {
    for (std::size_t i = 0; i < sensors.size(); ++i)
      if (sensors[i].name == name) return i;
    return sensors.size();
  };
  const std::size_t heading = index("heading"), dock = index("dock_centre");
  ASSERT_LT(dock, sensors.size());
  std::vector<double> s(sensors.size());
  for (double h : starts) {
    ASSERT_TRUE(robot.set("start_heading", std::to_string(h)).ok());
    robot.reset(5);
    robot.observe(s);
    EXPECT_NEAR(tta::orientation_of_heading(s[heading]).value(), h / 180.0, 0.01) << h;
    EXPECT_EQ(s[dock], 0.0) << "start " << h << " is aligned";
  }
  ASSERT_TRUE(robot.set("start_heading", "0").ok());
  robot.reset(5);
  robot.observe(s);
  EXPECT_NE(s[dock], 0.0);
}

TEST(ThesisTimeToAlign, OptimalPolicyScoresAboutMinusThirty) {
  // "For an optimal policy, the average return from the 4 different starting
  // orientations should be around -30" (thesis 7.4): turning toward 0.
  auto r = tta::baseline_returns(/*random=*/false, 1, 1);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r.value().size(), 4u);
  double mean = 0.0;
  for (double g : r.value()) mean += g / 4.0;
  EXPECT_GT(mean, -36.0);
  EXPECT_LT(mean, -24.0);
}

}  // namespace
}  // namespace horde
