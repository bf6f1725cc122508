// The Lego light seeker (the Lego light-seeker paper): the light sensor reads more facing the
// lamp and closer to it, its noise has Figure 2's two levels, the three
// readings tell left from right; obstacles fire the touch sensors and a
// manual reset, so does driving behind the lamp; a forward reading of 80
// is the goal; Table 1's hand-coded agent reaches it; determinism; a long
// run stays finite.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "horde/robots/robot.h"

namespace horde {
namespace {

// The sensors in info() order and the actions in the "seek" set's order.
enum { kForward, kLeft, kRight, kTouchLeft, kTouchRight, kAtGoal, kManualReset };
enum Action : std::size_t { kGoForward, kLeftForward, kRightForward, kTurnLeft, kTurnRight };

using Settings = std::vector<std::pair<std::string, std::string>>;

std::unique_ptr<Robot> Make(Settings settings = {}, double noise = 1.0, std::uint64_t seed = 1) {
  RobotOptions o;
  o.seed = seed;
  o.noise = noise;
  o.settings = std::move(settings);
  Result<std::unique_ptr<Robot>> r = make_robot("lego", o);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r).value() : nullptr;
}

Settings At(double x, double y, double heading) {
  return {{"start_x", std::to_string(x)},
          {"start_y", std::to_string(y)},
          {"start_heading", std::to_string(heading * 180.0 / M_PI)}};
}

std::vector<double> Observe(const Robot& robot) {
  std::vector<double> s(robot.info().sensors.size());
  robot.observe(s);
  return s;
}

std::uint64_t Counter(const Robot& robot, const std::string& name) {
  for (const auto& [n, v] : robot.counters())
    if (n == name) return v;
  ADD_FAILURE() << "no counter " << name;
  return 0;
}

// The forward reading with `robot` placed at (x, 0) facing the lamp.
double ForwardAt(Robot& robot, double x, std::uint64_t seed = 1) {
  EXPECT_TRUE(robot.set("start_x", std::to_string(x)).ok());
  EXPECT_TRUE(robot.set("start_y", "0").ok());
  EXPECT_TRUE(robot.set("start_heading", "180").ok());
  robot.reset(seed);
  return Observe(robot)[kForward];
}

TEST(LegoTest, SensorsAndActionsAreNamedAsThePaperHasThem) {
  auto robot = Make();
  ASSERT_NE(robot, nullptr);
  std::vector<std::string> names;
  for (const SensorInfo& s : robot->info().sensors) names.push_back(s.name);
  EXPECT_EQ(names,
            (std::vector<std::string>{"light_forward", "light_left", "light_right", "touch_left",
                                      "touch_right", "at_goal", "manual_reset"}));
  EXPECT_EQ(
      robot->action_set().actions,
      (std::vector<std::string>{"forward", "left_forward", "right_forward", "left", "right"}));
  EXPECT_DOUBLE_EQ(robot->time_step(), 0.45);
}

TEST(LegoTest, FacingTheLampReadsMoreThanFacingAwayAndMoreWhenCloser) {
  auto facing = Make(At(1.1, 0.0, M_PI), 0.0);
  auto away = Make(At(1.1, 0.0, 0.0), 0.0);
  ASSERT_NE(facing, nullptr);
  ASSERT_NE(away, nullptr);
  const double f = Observe(*facing)[kForward];
  const double a = Observe(*away)[kForward];
  EXPECT_GT(f, a + 10.0) << f << " vs " << a;
  double prev = 0.0;
  for (double x : {2.2, 1.6, 1.1, 0.7, 0.4, 0.2}) {
    const double r = ForwardAt(*facing, x);
    EXPECT_GT(r, prev) << "at x = " << x;
    prev = r;
  }
  EXPECT_GE(ForwardAt(*facing, 0.15), 80.0);  // the goal is within reach of the lamp
  EXPECT_LT(ForwardAt(*facing, 1.1), 50.0);   // and far from the start
}

// Bisection on the distance for the noiseless reading's step across `level`
// (readings are whole numbers): the distance at which the mean is `level`.
double DistanceFor(Robot& noiseless, double level) {
  double near = 0.2, far = 2.3;  // reads above, below
  for (int i = 0; i < 14; ++i) {
    const double mid = 0.5 * (near + far);
    (ForwardAt(noiseless, mid) > level ? near : far) = mid;
  }
  return 0.5 * (near + far);
}

TEST(LegoTest, NoiseHasFigureTwosTwoLevelsAndSpread) {
  // Figure 2: 150 samples at each of two light levels, averaging 22.5 and
  // 60.0. At the distances where the noiseless reading crosses those levels,
  // many noisy readings average the level with the documented spread,
  // sd = 1 + 0.05 x level.
  struct Level {
    double mean, sd;
  };
  auto noiseless = Make({}, 0.0);
  auto robot = Make();
  ASSERT_NE(noiseless, nullptr);
  ASSERT_NE(robot, nullptr);
  for (const Level level : {Level{22.5, 2.125}, Level{60.0, 4.0}}) {
    // The noiseless readings are whole numbers: the step from 22 to 23 is
    // where the mean is 22.5; for 60, the middle of the distances reading 60.
    const double x = level.mean == 60.0
                         ? 0.5 * (DistanceFor(*noiseless, 59.5) + DistanceFor(*noiseless, 60.5))
                         : DistanceFor(*noiseless, level.mean);
    std::vector<double> r;
    for (std::uint64_t seed = 1; seed <= 200; ++seed)
      r.push_back(ForwardAt(*robot, x, seed));  // each start reads once before it moves
    const double mean = std::accumulate(r.begin(), r.end(), 0.0) / r.size();
    double var = 0.0;
    for (double v : r) var += (v - mean) * (v - mean);
    const double sd = std::sqrt(var / (r.size() - 1));
    std::printf(
        "[ lego     ] level %.1f, sensor %.3f m from the lamp: mean %.2f, sd %.2f, %g..%g\n",
        level.mean, x - 0.08, mean, sd, *std::min_element(r.begin(), r.end()),
        *std::max_element(r.begin(), r.end()));
    EXPECT_NEAR(mean, level.mean, 3.0 * level.sd / std::sqrt(r.size()));
    EXPECT_NEAR(sd, level.sd, 0.2 * level.sd);
    for (double v : r) EXPECT_EQ(v, std::round(v));  // whole readings, as the RCX gives
  }
}

TEST(LegoTest, TheThreeReadingsTellWhereTheLampIs) {
  // The robot faces -x, whose left is -y: from y = +0.15 the lamp (at the
  // origin) is 14 degrees to its left, from y = -0.15 to its right.
  auto left = Make(At(0.6, 0.15, M_PI), 0.0);
  auto right = Make(At(0.6, -0.15, M_PI), 0.0);
  auto ahead = Make(At(0.6, 0.0, M_PI), 0.0);
  ASSERT_NE(left, nullptr);
  ASSERT_NE(right, nullptr);
  ASSERT_NE(ahead, nullptr);
  const std::vector<double> l = Observe(*left), r = Observe(*right), a = Observe(*ahead);
  EXPECT_GT(l[kLeft], l[kForward]);
  EXPECT_GT(l[kForward], l[kRight]);
  EXPECT_GT(r[kRight], r[kForward]);
  EXPECT_GT(r[kForward], r[kLeft]);
  EXPECT_GT(a[kForward], a[kLeft]);
  EXPECT_GT(a[kForward], a[kRight]);
  EXPECT_NEAR(a[kLeft], a[kRight], 1.0);
}

TEST(LegoTest, TheActionsMoveAsSectionFourSays) {
  // With the lamp ahead, a left turn of about 40 degrees leaves it to the
  // right, so the right reading rises above the forward one, and forward
  // steps raise the forward reading.
  auto robot = Make({}, 0.0);
  ASSERT_NE(robot, nullptr);
  const std::vector<double> start = Observe(*robot);
  robot->step(kTurnLeft);
  std::vector<double> s = Observe(*robot);
  EXPECT_LT(s[kForward], start[kForward] - 5.0);
  EXPECT_GT(s[kRight], s[kForward]);
  robot->step(kTurnRight);  // and back
  s = Observe(*robot);
  EXPECT_NEAR(s[kForward], start[kForward], 1.0);
  for (int i = 0; i < 10; ++i) robot->step(kGoForward);
  EXPECT_GT(Observe(*robot)[kForward], start[kForward] + 3.0);
  EXPECT_EQ(Counter(*robot, "manual_resets"), 0u);
}

TEST(LegoTest, DrivingIntoAnObstacleFiresATouchSensorAndAManualReset) {
  // Facing the front wall (x = 2.5) from 2.25 m, turned a little right
  // (clockwise): the bumper's left half is ahead and meets the wall first;
  // turned left, the right half.
  for (const bool left_first : {true, false}) {
    auto robot = Make(At(2.25, 0.0, left_first ? -0.25 : 0.25), 0.0);
    ASSERT_NE(robot, nullptr);
    const std::vector<double> start = Observe(*robot);
    int t = 0;
    std::vector<double> s;
    for (; t < 30; ++t) {
      robot->step(kGoForward);
      s = Observe(*robot);
      if (s[kManualReset] == 1.0) break;
      EXPECT_EQ(s[kTouchLeft] + s[kTouchRight], 0.0) << "touch without a reset at step " << t;
    }
    ASSERT_LT(t, 30) << "never hit the wall";
    EXPECT_GT(t, 3);  // 20 cm at 3 cm a step
    EXPECT_EQ(s[left_first ? kTouchLeft : kTouchRight], 1.0);
    EXPECT_EQ(s[left_first ? kTouchRight : kTouchLeft], 0.0);
    EXPECT_EQ(s[kAtGoal], 0.0);
    EXPECT_EQ(Counter(*robot, "manual_resets"), 1u);
    // The next step is the experimenter's: back at the start, as it began.
    robot->step(kGoForward);
    EXPECT_EQ(Observe(*robot), start);
    robot->step(kGoForward);
    EXPECT_EQ(Observe(*robot)[kManualReset], 0.0);
    EXPECT_EQ(Counter(*robot, "manual_resets"), 1u);
  }
}

TEST(LegoTest, DrivingBehindTheLampIsAManualReset) {
  // Beside the lamp, 0.3 m to its side, driving along -x past its front.
  auto robot = Make(At(0.3, 0.3, M_PI), 0.0);
  ASSERT_NE(robot, nullptr);
  int t = 0;
  for (; t < 40; ++t) {
    robot->step(kGoForward);
    const std::vector<double> s = Observe(*robot);
    if (s[kManualReset] == 1.0) {
      EXPECT_EQ(s[kTouchLeft] + s[kTouchRight], 0.0);  // nothing hit
      break;
    }
  }
  // 0.3 m to the lamp's plane at 3 cm a step.
  EXPECT_GE(t, 8);
  EXPECT_LE(t, 12);
  EXPECT_EQ(Counter(*robot, "manual_resets"), 1u);
  EXPECT_EQ(Counter(*robot, "goals"), 0u);
}

TEST(LegoTest, AForwardReadingOfEightyEndsTheEpisodeAndCountsAGoal) {
  auto robot = Make(At(0.4, 0.0, M_PI), 0.0);
  ASSERT_NE(robot, nullptr);
  const std::vector<double> start = Observe(*robot);
  ASSERT_LT(start[kForward], 80.0);
  int t = 0;
  std::vector<double> s;
  for (; t < 20; ++t) {
    robot->step(kGoForward);
    s = Observe(*robot);
    if (s[kAtGoal] == 1.0) break;
    EXPECT_LT(s[kForward], 80.0);
  }
  ASSERT_LT(t, 20);
  EXPECT_GE(s[kForward], 80.0);
  EXPECT_EQ(s[kManualReset], 0.0);
  EXPECT_EQ(Counter(*robot, "goals"), 1u);
  EXPECT_EQ(Counter(*robot, "manual_resets"), 0u);
  robot->step(kGoForward);  // the restart
  EXPECT_EQ(Observe(*robot), start);
}

// Table 1's hand-coded agent: one row of weights per action over the
// (left, middle, right) readings; the greedy action.
std::size_t HandCoded(const std::vector<double>& s) {
  static constexpr double kW[5][3] = {
      {0.1, 0.8, 0.1},  // forward
      {0.6, 0.3, 0.1},  // left/forward
      {0.1, 0.3, 0.6},  // right/forward
      {0.6, 0.2, 0.2},  // left
      {0.2, 0.2, 0.6},  // right
  };
  std::size_t best = 0;
  double best_q = -1.0;
  for (std::size_t a = 0; a < 5; ++a) {
    const double q = kW[a][0] * s[kLeft] + kW[a][1] * s[kForward] + kW[a][2] * s[kRight];
    if (q > best_q) best = a, best_q = q;
  }
  return best;
}

TEST(LegoTest, TableOnesHandCodedAgentReachesTheGoal) {
  // Ten episodes, as the paper ran (its average: 19.3 steps).
  auto robot = Make({}, 1.0, 7);
  ASSERT_NE(robot, nullptr);
  std::vector<int> lengths;
  for (int episode = 0; episode < 10; ++episode) {
    int steps = 0;
    for (; steps < 300; ++steps) {
      robot->step(HandCoded(Observe(*robot)));
      const std::vector<double> s = Observe(*robot);
      if (s[kAtGoal] == 1.0) break;
      if (s[kManualReset] == 1.0) robot->step(kGoForward);  // put back; the episode goes on
    }
    lengths.push_back(steps + 1);
    robot->step(kGoForward);  // the restart for the next episode
  }
  const double mean = std::accumulate(lengths.begin(), lengths.end(), 0.0) / lengths.size();
  std::string all;
  for (int n : lengths) all += std::to_string(n) + " ";
  std::printf("[ lego     ] hand-coded agent: %.1f steps on average (%s), %llu manual resets\n",
              mean, all.c_str(), static_cast<unsigned long long>(Counter(*robot, "manual_resets")));
  EXPECT_EQ(Counter(*robot, "goals"), 10u);
  // At least the 28 forward steps of 3 cm the paper's geometry needs, and
  // not the hundreds of a wandering robot.
  EXPECT_GE(mean, 25.0);
  EXPECT_LE(mean, 60.0);
}

TEST(LegoTest, RandomStartsVaryAndStayInFrontOfTheLamp) {
  auto robot = Make({{"start", "random"}}, 0.0);
  ASSERT_NE(robot, nullptr);
  std::vector<std::vector<double>> starts;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    robot->reset(seed);
    const std::vector<double> s = Observe(*robot);
    EXPECT_GT(s[kForward] + s[kLeft] + s[kRight], 3 * 15.0);  // the lamp is in view
    starts.push_back(s);
  }
  std::sort(starts.begin(), starts.end());
  EXPECT_GT(std::unique(starts.begin(), starts.end()) - starts.begin(), 4);
  robot->reset(3);
  const std::vector<double> a = Observe(*robot);
  robot->reset(3);
  EXPECT_EQ(Observe(*robot), a);
}

TEST(LegoTest, SameSeedGivesTheSameReadingsBitForBit) {
  auto run = [](std::uint64_t seed) {
    auto robot = Make({}, 1.0, seed);
    std::vector<double> all;
    std::mt19937_64 rng(4);
    for (int t = 0; t < 40; ++t) {
      robot->step(rng() % 5);
      const std::vector<double> s = Observe(*robot);
      all.insert(all.end(), s.begin(), s.end());
    }
    return all;
  };
  const std::vector<double> a = run(5), b = run(5), c = run(6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(LegoTest, BadOptionsAreErrors) {
  RobotOptions o;
  o.time_step = 0.5;
  EXPECT_FALSE(make_robot("lego", o).ok());
  o = {};
  o.action_set = "drive";
  EXPECT_FALSE(make_robot("lego", o).ok());
  const Settings bad[] = {
      {{"start_x", "far"}},
      {{"start_x", "-0.2"}},  // behind the lamp
      {{"start_x", "3.0"}},
      {{"start_y", "0.99"}},                     // outside the room
      {{"start_x", "0.9"}, {"start_y", "0.7"}},  // in the bin
      {{"start_heading", "inf"}},
      {{"start", "anywhere"}},
  };
  for (const Settings& s : bad) {
    o = {};
    o.settings = s;
    Result<std::unique_ptr<Robot>> r = make_robot("lego", o);
    ASSERT_FALSE(r.ok()) << s.back().first << " = " << s.back().second;
    EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument) << r.status().message();
  }
  o = {};
  o.settings = {{"floor", "wood"}};
  Result<std::unique_ptr<Robot>> r = make_robot("lego", o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kNotFound);
}

TEST(LegoTest, LongRunStaysFiniteAndInRange) {
  auto robot = Make({{"start", "random"}}, 1.0, 21);
  ASSERT_NE(robot, nullptr);
  std::mt19937_64 rng(8);
  for (int t = 0; t < 400; ++t) {
    robot->step(rng() % 5);
    const std::vector<double> s = Observe(*robot);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const SensorInfo& si = robot->info().sensors[i];
      ASSERT_TRUE(std::isfinite(s[i])) << si.name << " at step " << t;
      ASSERT_GE(s[i], si.min) << si.name;
      ASSERT_LE(s[i], si.max) << si.name;
    }
  }
  EXPECT_EQ(Counter(*robot, "physics_resets"), 0u);
  EXPECT_NEAR(robot->time(), 400 * 0.45, 1e-9);
}

TEST(LegoTest, PictureShowsTheRoom) {
  auto robot = Make({}, 0.0);
  ASSERT_NE(robot, nullptr);
  std::vector<std::uint8_t> rgb;
  robot->picture(96, 72, rgb);
  ASSERT_EQ(rgb.size(), 96u * 72u * 3u);
  EXPECT_NE(std::count(rgb.begin(), rgb.end(), rgb[0]), static_cast<long>(rgb.size()));
}

}  // namespace
}  // namespace horde
