// The Dynamixel robot: servo 0 sweeps between 0 and 1.5 rad by 0.05 rad a
// step and turns back at the limits (thesis section 6.1); the load follows
// gravity and the direction of motion; temperature rises under load and the
// supply sags; seeded determinism, bad options, a long run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "horde/robots/robot.h"

namespace horde {
namespace {

std::unique_ptr<Robot> Make(RobotOptions o = {}) {
  Result<std::unique_ptr<Robot>> r = make_robot("dynamixel", o);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r).value() : nullptr;
}

RobotOptions Noiseless(std::string action_set = "sweep") {
  RobotOptions o;
  o.noise = 0.0;
  o.action_set = std::move(action_set);
  return o;
}

std::size_t Index(const Robot& robot, const std::string& name) {
  const auto& s = robot.info().sensors;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s[i].name == name) return i;
  ADD_FAILURE() << "no sensor " << name;
  return 0;
}

double Read(const Robot& robot, const std::string& name) {
  std::vector<double> s(robot.info().sensors.size());
  robot.observe(s);
  return s[Index(robot, name)];
}

// Steps `n` times with `action` and returns servo 0's angle after each step.
std::vector<double> Angles(Robot& robot, std::size_t action, int n) {
  std::vector<double> a;
  for (int t = 0; t < n; ++t) {
    robot.step(action);
    a.push_back(Read(robot, "servo0_angle"));
  }
  return a;
}

constexpr std::size_t kContinue = 0, kReverse = 1;   // the "sweep" set
constexpr std::size_t kDecrease = 0, kIncrease = 1;  // the "move" set

TEST(DynamixelTest, SensorsAndActionsAreNamedAsTheHordeFilesUseThem) {
  auto robot = Make();
  ASSERT_NE(robot, nullptr);
  std::vector<std::string> names;
  for (const SensorInfo& s : robot->info().sensors) names.push_back(s.name);
  for (int i = 0; i < 2; ++i) {
    for (const char* c : {"angle", "velocity", "load", "temperature", "voltage"}) {
      const std::string n = "servo" + std::to_string(i) + "_" + c;
      EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
    }
  }
  EXPECT_EQ(robot->action_set().name, "sweep");
  EXPECT_EQ(robot->action_set().actions, (std::vector<std::string>{"continue", "reverse"}));
  EXPECT_DOUBLE_EQ(robot->time_step(), 0.3);
}

TEST(DynamixelTest, SweepReachesZeroAndOnePointFiveAndTurnsBackEveryThirtySteps) {
  auto robot = Make(Noiseless());
  ASSERT_NE(robot, nullptr);
  const double start = Read(*robot, "servo0_angle");
  EXPECT_NEAR(start, 0.0, 0.03);  // the arm sags a little under its weight
  const std::vector<double> a = Angles(*robot, kContinue, 125);
  EXPECT_GT(*std::max_element(a.begin(), a.end()), 1.47);
  EXPECT_LT(*std::max_element(a.begin(), a.end()), 1.53);
  EXPECT_LT(*std::min_element(a.begin(), a.end()), 0.03);
  EXPECT_GT(*std::min_element(a.begin(), a.end()), -0.05);
  // Up for 30 steps (to 1.5), down for 30 (to 0), and so on: a 60-step cycle.
  std::vector<int> turns;
  double prev = start;
  int dir = 1;
  for (int t = 0; t < static_cast<int>(a.size()); ++t) {
    const int d = a[t] > prev ? 1 : -1;
    if (d != dir) turns.push_back(t);  // step t (0-based) moved the other way
    dir = d;
    prev = a[t];
  }
  EXPECT_EQ(turns, (std::vector<int>{30, 60, 90, 120}));
  EXPECT_GT(a[29], 1.47);  // after 30 steps: at the top
  EXPECT_LT(a[59], 0.03);  // after 60: back at the bottom
}

TEST(DynamixelTest, EachActionMovesTheAngleByAboutFiveHundredthsOfARadian) {
  auto robot = Make();  // with the documented noise
  ASSERT_NE(robot, nullptr);
  std::mt19937_64 rng(5);
  std::bernoulli_distribution opposite(0.1);  // the thesis's behaviour policy
  double prev = Read(*robot, "servo0_angle");
  double sum = 0.0;
  int moving = 0;
  for (int t = 0; t < 600; ++t) {
    robot->step(opposite(rng) ? kReverse : kContinue);
    const double a = Read(*robot, "servo0_angle");
    const double d = std::abs(a - prev);
    if (d < 0.02) {
      // Only a "reverse" pushing out of a limit leaves the arm where it is.
      EXPECT_TRUE(a < 0.05 || a > 1.45) << "step " << t << " at " << a;
    } else {
      EXPECT_NEAR(d, 0.05, 0.02) << "step " << t;
      sum += d;
      ++moving;
    }
    prev = a;
  }
  ASSERT_GT(moving, 500);
  EXPECT_NEAR(sum / moving, 0.05, 0.003);
}

TEST(DynamixelTest, ReverseTurnsTheSweepAndContinueKeepsTheNewDirection) {
  auto robot = Make(Noiseless());
  ASSERT_NE(robot, nullptr);
  Angles(*robot, kContinue, 10);  // up to 0.5 rad
  const double top = Read(*robot, "servo0_angle");
  robot->step(kReverse);
  const double a1 = Read(*robot, "servo0_angle");
  robot->step(kContinue);
  const double a2 = Read(*robot, "servo0_angle");
  EXPECT_NEAR(a1, top - 0.05, 0.01);
  EXPECT_NEAR(a2, top - 0.10, 0.01);
  EXPECT_LT(Read(*robot, "servo0_velocity"), -0.1);
}

TEST(DynamixelTest, MoveSetStopsAtTheLimits) {
  auto robot = Make(Noiseless("move"));
  ASSERT_NE(robot, nullptr);
  const std::vector<double> up = Angles(*robot, kIncrease, 40);
  EXPECT_NEAR(up.back(), 1.5, 0.02);
  EXPECT_NEAR(up[29], up.back(), 0.011);  // at 1.5 after 30 steps, and stays (a count or so)
  const std::vector<double> down = Angles(*robot, kDecrease, 40);
  EXPECT_NEAR(down.back(), 0.0, 0.03);
  EXPECT_NEAR(down[29], down.back(), 0.011);
}

TEST(DynamixelTest, VelocityHasTheSignOfTheMotion) {
  auto robot = Make(Noiseless());
  ASSERT_NE(robot, nullptr);
  robot->step(kContinue);
  // The goal moves 0.05 rad in 0.3 s: about 0.17 rad/s.
  EXPECT_NEAR(Read(*robot, "servo0_velocity"), 0.05 / 0.3, 0.03);
  Angles(*robot, kContinue, 35);  // past the top, on the way down
  EXPECT_NEAR(Read(*robot, "servo0_velocity"), -0.05 / 0.3, 0.03);
  EXPECT_NEAR(Read(*robot, "servo1_velocity"), 0.0, 0.02);  // servo 1 holds
}

TEST(DynamixelTest, LoadChangesSignWithTheDirectionOfMotionNearTheTop) {
  // Near the vertical, gravity hardly loads servo 0: friction and damping
  // set the load's sign, which is the sign of the motion.
  auto robot = Make(Noiseless());
  ASSERT_NE(robot, nullptr);
  Angles(*robot, kContinue, 28);  // going up, at 1.4 rad
  const double up = Read(*robot, "servo0_load");
  Angles(*robot, kContinue, 4);  // over the top, going down at 1.4 rad
  EXPECT_NEAR(Read(*robot, "servo0_angle"), 1.4, 0.02);
  const double down = Read(*robot, "servo0_load");
  EXPECT_GT(up, 0.03);
  EXPECT_LT(down, -0.005);
  // Low down the weight dominates: both ways push up, more when lifting.
  Angles(*robot, kContinue, 24);  // going down at 0.2 rad
  const double low_down = Read(*robot, "servo0_load");
  Angles(*robot, kContinue, 8);  // going up at 0.2 rad
  const double low_up = Read(*robot, "servo0_load");
  EXPECT_GT(low_down, 0.1);
  EXPECT_GT(low_up, low_down + 0.05);
}

TEST(DynamixelTest, LoadFollowsGravityOnEitherSideOfTheVertical) {
  // Servo 1 held at +0.5 rad from the arm: with the arm horizontal its frame
  // points up-forward (gravity pulls it down: positive load), with the arm at
  // 1.5 rad it leans past the vertical (gravity pulls it over: negative).
  RobotOptions o = Noiseless("move");
  o.settings = {{"servo1_angle", "0.5"}};
  auto robot = Make(o);
  ASSERT_NE(robot, nullptr);
  Angles(*robot, kDecrease, 5);  // hold at 0
  const double low0 = Read(*robot, "servo0_load");
  const double low1 = Read(*robot, "servo1_load");
  Angles(*robot, kIncrease, 40);  // hold at 1.5
  const double high0 = Read(*robot, "servo0_load");
  const double high1 = Read(*robot, "servo1_load");
  EXPECT_GT(low0, 0.1);
  EXPECT_GT(low0, high0 + 0.1);  // the weight's moment is largest horizontal
  EXPECT_GT(low1, 0.02);
  EXPECT_LT(high1, -0.02);
  EXPECT_NEAR(Read(*robot, "servo1_angle"), 0.5, 0.03);
}

double HoldAndHeat(std::size_t action, double* voltage) {
  auto robot = Make(Noiseless("move"));
  if (robot == nullptr) return 0.0;
  const double t0 = Read(*robot, "servo0_temperature");
  Angles(*robot, action, 1000);  // 300 s, one time constant
  *voltage = Read(*robot, "servo0_voltage");
  return Read(*robot, "servo0_temperature") - t0;
}

TEST(DynamixelTest, TemperatureRisesUnderSustainedLoadAndTheSupplySags) {
  double v_horizontal = 0.0, v_vertical = 0.0;
  const double horizontal = HoldAndHeat(kDecrease, &v_horizontal);  // the weight's full moment
  const double vertical = HoldAndHeat(kIncrease, &v_vertical);      // almost none
  EXPECT_GE(horizontal, 5.0);
  EXPECT_LE(vertical, 2.0);
  EXPECT_GT(horizontal, vertical + 3.0);
  EXPECT_LT(v_horizontal, v_vertical);
  EXPECT_GT(v_horizontal, 11.5);  // slightly
  EXPECT_LE(v_vertical, 12.0);
}

TEST(DynamixelTest, SameSeedGivesTheSameReadingsBitForBit) {
  auto run = [](std::uint64_t seed) {
    RobotOptions o;
    o.seed = seed;
    auto robot = Make(o);
    std::vector<double> all, s(robot->info().sensors.size());
    std::mt19937_64 rng(9);
    for (int t = 0; t < 200; ++t) {
      robot->step(rng() % 10 == 0 ? kReverse : kContinue);
      robot->observe(s);
      all.insert(all.end(), s.begin(), s.end());
    }
    return all;
  };
  const std::vector<double> a = run(3), b = run(3), c = run(4);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(DynamixelTest, ResetStartsTheSameEpisodeAgain) {
  auto robot = Make();
  ASSERT_NE(robot, nullptr);
  robot->reset(11);
  const std::vector<double> a = Angles(*robot, kContinue, 40);
  EXPECT_NEAR(robot->time(), 40 * 0.3, 1e-9);
  robot->reset(11);
  EXPECT_EQ(robot->time(), 0.0);
  EXPECT_EQ(Angles(*robot, kContinue, 40), a);
}

TEST(DynamixelTest, BadOptionsAreErrors) {
  RobotOptions o;
  o.action_set = "spin";
  Result<std::unique_ptr<Robot>> r = make_robot("dynamixel", o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("sweep"), std::string::npos) << r.status().message();

  o = {};
  o.time_step = 0.1;
  r = make_robot("dynamixel", o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("0.3"), std::string::npos) << r.status().message();

  o = {};
  o.noise = -1.0;
  EXPECT_FALSE(make_robot("dynamixel", o).ok());

  for (const char* bad : {"abc", "2", "-1.6", "nan", "0.5x", ""}) {
    o = {};
    o.settings = {{"servo1_angle", bad}};
    r = make_robot("dynamixel", o);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument);
  }
  o = {};
  o.settings = {{"floor", "wood"}};
  r = make_robot("dynamixel", o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kNotFound);

  auto robot = Make();
  ASSERT_NE(robot, nullptr);
  EXPECT_TRUE(robot->set("servo1_angle", "-1.5").ok());
  EXPECT_FALSE(robot->set("servo1_angle", "1.7").ok());
}

TEST(DynamixelTest, LongRunStaysFiniteAndInRange) {
  auto robot = Make();
  ASSERT_NE(robot, nullptr);
  std::vector<double> s(robot->info().sensors.size());
  std::mt19937_64 rng(17);
  const char* holds[] = {"1.5", "-1.5", "0", "0.7"};
  for (int t = 0; t < 2000; ++t) {
    // Sudden jumps of servo 1's goal between its extremes stress the physics.
    if (t % 250 == 0) {
      ASSERT_TRUE(robot->set("servo1_angle", holds[(t / 250) % 4]).ok());
    }
    robot->step(rng() % 10 == 0 ? kReverse : kContinue);
    robot->observe(s);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const SensorInfo& si = robot->info().sensors[i];
      ASSERT_TRUE(std::isfinite(s[i])) << si.name << " at step " << t;
      ASSERT_GE(s[i], si.min) << si.name;
      ASSERT_LE(s[i], si.max) << si.name;
    }
  }
  for (const auto& [name, count] : robot->counters()) {
    if (name == "physics_resets") {
      EXPECT_EQ(count, 0u);
    }
  }
}

TEST(DynamixelTest, PictureShowsTheArmMoving) {
  auto robot = Make(Noiseless());
  ASSERT_NE(robot, nullptr);
  std::vector<std::uint8_t> low, high;
  robot->picture(80, 60, low);
  ASSERT_EQ(low.size(), 80u * 60u * 3u);
  EXPECT_NE(std::count(low.begin(), low.end(), low[0]), static_cast<long>(low.size()));
  Angles(*robot, kContinue, 30);
  robot->picture(80, 60, high);
  EXPECT_NE(low, high);
}

}  // namespace
}  // namespace horde
