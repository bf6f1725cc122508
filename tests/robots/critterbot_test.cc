// The simulated Critterbot (docs/robots/critterbot.md): each sensor answers
// its physics -- the front IR and the bumper at a wall, the gyro's sign, the
// floor's stopping time, the light and thermal sensors and the lamp, the
// flashing beacon, the magnetometer and the heading, the motor model -- the
// 27 wheel actions, determinism, the option errors, and a long random run
// that stays finite and in range.
#include "robots/critterbot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "horde/robots/robot.h"

namespace horde {
namespace {

struct Options {
  std::string action_set = "move";
  double time_step = 0.1;
  double noise = 1.0;
  std::uint64_t seed = 1;
  std::vector<std::pair<std::string, std::string>> settings = {};
};

std::unique_ptr<Critterbot> Make(const Options& o) {
  RobotOptions ro;
  ro.seed = o.seed;
  ro.time_step = o.time_step;
  ro.action_set = o.action_set;
  ro.noise = o.noise;
  ro.settings = o.settings;
  Result<std::unique_ptr<Critterbot>> r = Critterbot::create(ro);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r).value() : nullptr;
}

std::size_t Sensor(const Robot& robot, const std::string& name) {
  const auto& s = robot.info().sensors;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s[i].name == name) return i;
  ADD_FAILURE() << "no sensor " << name;
  return 0;
}

std::size_t Action(const Robot& robot, const std::string& name) {
  const auto& a = robot.action_set().actions;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] == name) return i;
  ADD_FAILURE() << "no action " << name << " in " << robot.action_set().name;
  return 0;
}

// The reading `name` now.
double Read(const Robot& robot, const std::string& name) {
  std::vector<double> s(robot.info().sensors.size());
  robot.observe(s);
  return s[Sensor(robot, name)];
}

// Steps `action` `n` times and returns the mean of `name` over the n states.
double MeanOver(Robot& robot, std::size_t action, int n, const std::string& name) {
  double sum = 0.0;
  for (int t = 0; t < n; ++t) {
    robot.step(action);
    sum += Read(robot, name);
  }
  return sum / n;
}

TEST(CritterbotTest, ListsTheSensorsActionSetsAndTimeStepsByTheirExactNames) {
  auto robot = Make({});
  ASSERT_NE(robot, nullptr);
  std::vector<std::string> expected;
  for (int k = 0; k < 10; ++k) expected.push_back("ir" + std::to_string(k));
  for (int k = 0; k < 4; ++k) expected.push_back("light" + std::to_string(k));
  for (const char* n : {"mag_x", "mag_y", "mag_z", "rot_vel", "accel_x", "accel_y", "accel_z",
                        "wheel0_velocity", "wheel1_velocity", "wheel2_velocity", "motor0_current",
                        "motor1_current", "motor2_current", "motor0_temperature",
                        "motor1_temperature", "motor2_temperature", "thermal0", "beacon", "bump"})
    expected.push_back(n);
  std::vector<std::string> names;
  for (const SensorInfo& s : robot->info().sensors) names.push_back(s.name);
  EXPECT_EQ(names, expected);

  const auto& sets = robot->info().action_sets;
  ASSERT_EQ(sets.size(), 5u);
  EXPECT_EQ(sets[0].name, "move");
  EXPECT_EQ(sets[0].actions,
            (std::vector<std::string>{"forward", "reverse", "left", "right", "stop"}));
  EXPECT_EQ(sets[1].actions, (std::vector<std::string>{"forward", "reverse", "rest"}));
  EXPECT_EQ(sets[2].actions, (std::vector<std::string>{"rotate_right", "rotate_left", "stop"}));
  EXPECT_EQ(sets[3].actions, (std::vector<std::string>{"spin", "stop"}));
  ASSERT_EQ(sets[4].name, "wheels27");
  ASSERT_EQ(sets[4].actions.size(), 27u);
  EXPECT_EQ(sets[4].actions[0], "+10/+10/+10");
  EXPECT_EQ(sets[4].actions[1], "+10/+10/-10");
  EXPECT_EQ(sets[4].actions[2], "+10/+10/0");
  EXPECT_EQ(sets[4].actions[3], "+10/-10/+10");
  EXPECT_EQ(sets[4].actions[26], "0/0/0");
  EXPECT_EQ(robot->info().time_steps, (std::vector<double>{0.1, 0.03, 0.5}));
  EXPECT_DOUBLE_EQ(robot->time_step(), 0.1);
}

TEST(CritterbotTest, DrivingForwardAtAWallRaisesTheFrontIrAndThenFiresTheBumper) {
  // The Horde paper's time-to-obstacle set-up: 30 ms steps, straight at the
  // east wall from the centre of the pen.
  auto robot = Make({.action_set = "drive", .time_step = 0.03, .noise = 0.0});
  ASSERT_NE(robot, nullptr);
  const std::size_t forward = Action(*robot, "forward");
  EXPECT_LT(Read(*robot, "ir0"), 5.0);  // 1 m away
  EXPECT_EQ(Read(*robot, "bump"), 0.0);
  double last_ir = Read(*robot, "ir0");
  int bump_step = -1, steps_from_190 = -1;
  int in_190s = 0, in_210s = 0, in_230s = 0;
  for (int t = 0; t < 200 && bump_step < 0; ++t) {
    robot->step(forward);
    const double ir = Read(*robot, "ir0");
    EXPECT_GE(ir, last_ir - 1e-9) << "the front IR falls while approaching, step " << t;
    last_ir = ir;
    if (ir >= 190 && steps_from_190 < 0) steps_from_190 = t;
    in_190s += ir >= 190 && ir < 200;
    in_210s += ir >= 210 && ir < 220;
    in_230s += ir >= 230 && ir < 240;
    if (Read(*robot, "bump") == 1.0) bump_step = t;
  }
  ASSERT_GE(bump_step, 0) << "never bumped";
  EXPECT_GT(Read(*robot, "ir0"), 245.0);
  EXPECT_GT(robot->pose().x, 1.0);  // the shell (radius 0.22) at the wall (x = 1.25)
  ASSERT_GE(steps_from_190, 0);
  // The paper's three IR regions are each crossed before the impact.
  EXPECT_GE(in_190s, 1);
  EXPECT_GE(in_210s, 1);
  EXPECT_GE(in_230s, 1);
  EXPECT_GE(bump_step - steps_from_190, 10) << "time-to-obstacle from IR 190 is too short";
  // Pressed against the wall, the robot stays there and keeps bumping.
  for (int t = 0; t < 10; ++t) robot->step(forward);
  EXPECT_EQ(Read(*robot, "bump"), 1.0);
  // Backing off clears the bumper and the IR reading drops.
  for (int t = 0; t < 30; ++t) robot->step(Action(*robot, "reverse"));
  EXPECT_EQ(Read(*robot, "bump"), 0.0);
  EXPECT_LT(Read(*robot, "ir0"), 200.0);
}

TEST(CritterbotTest, SpinningLeftGivesAPositiveGyroReadingAndRightANegativeOne) {
  auto robot = Make({.action_set = "rotate"});
  ASSERT_NE(robot, nullptr);
  const double left = MeanOver(*robot, Action(*robot, "rotate_left"), 10, "rot_vel");
  const double heading_left = robot->pose().heading;
  EXPECT_GT(left, 1.0);
  EXPECT_GT(heading_left, 0.5);             // counter-clockwise seen from above
  EXPECT_NEAR(robot->pose().x, 0.0, 0.01);  // in place
  for (int t = 0; t < 5; ++t) robot->step(Action(*robot, "stop"));
  EXPECT_NEAR(Read(*robot, "rot_vel"), 0.0, 0.1);
  const double right = MeanOver(*robot, Action(*robot, "rotate_right"), 10, "rot_vel");
  EXPECT_LT(right, -1.0);
  EXPECT_LT(robot->pose().heading, heading_left - 0.5);
  // The three wheels turn together, and the same way as the gyro.
  EXPECT_LT(Read(*robot, "wheel0_velocity"), -5.0);
  EXPECT_LT(Read(*robot, "wheel1_velocity"), -5.0);
  EXPECT_LT(Read(*robot, "wheel2_velocity"), -5.0);
}

// Seconds from the stop command until |wheel0_velocity| < 0.5 rad/s, after
// spinning up at full speed (the Horde paper's time-to-stop experiment).
double StopTime(Critterbot& robot) {
  for (int t = 0; t < 60; ++t) robot.step(0);  // spin
  EXPECT_GT(std::abs(Read(robot, "wheel0_velocity")), 8.0);
  for (int t = 1; t <= 200; ++t) {
    robot.step(1);  // stop
    if (std::abs(Read(robot, "wheel0_velocity")) < 0.5) return t * robot.time_step();
  }
  return 1e9;
}

TEST(CritterbotTest, ChangingTheFloorChangesTheStoppingTime) {
  // One robot, the floor changed at run time as in the paper (carpet, air,
  // wood).
  auto robot = Make({.action_set = "spin", .time_step = 0.03, .noise = 0.0});
  ASSERT_NE(robot, nullptr);
  const double carpet = StopTime(*robot);
  ASSERT_TRUE(robot->set("floor", "air").ok());
  const Critterbot::Pose lifted = robot->pose();
  const double air = StopTime(*robot);
  // Lifted, the wheels spin but the robot stays where it is.
  EXPECT_EQ(robot->pose().x, lifted.x);
  EXPECT_EQ(robot->pose().heading, lifted.heading);
  ASSERT_TRUE(robot->set("floor", "wood").ok());
  const double wood = StopTime(*robot);
  EXPECT_LT(carpet, 0.45);
  EXPECT_GT(air, 1.8 * carpet);
  EXPECT_GT(wood, 1.5 * air);
  EXPECT_LT(wood, 3.0);
  // Back on carpet, stopping is fast again.
  ASSERT_TRUE(robot->set("floor", "carpet").ok());
  EXPECT_NEAR(StopTime(*robot), carpet, 0.061);
}

TEST(CritterbotTest, LightSensorsReadMoreFacingTheLampThanFacingAway) {
  // The lamp is at (-0.5, -1.18): due south (-90 degrees) of (-0.5, 0).
  auto facing = Make({.settings = {{"start_x", "-0.5"}, {"start_heading", "-90"}}});
  auto away = Make({.settings = {{"start_x", "-0.5"}, {"start_heading", "90"}}});
  ASSERT_NE(facing, nullptr);
  ASSERT_NE(away, nullptr);
  const std::size_t stop = Action(*facing, "stop");
  const double front_facing = MeanOver(*facing, stop, 10, "light0");
  const double back_facing = MeanOver(*facing, stop, 10, "light2");
  const double front_away = MeanOver(*away, stop, 10, "light0");
  const double back_away = MeanOver(*away, stop, 10, "light2");
  EXPECT_GT(front_facing, front_away + 30.0);
  EXPECT_GT(back_away, back_facing + 30.0);
  EXPECT_NEAR(front_facing, back_away, 8.0);  // front and back sensors alike
  EXPECT_NEAR(front_away, 40.0, 3.0);         // the ambient level only
  // The thermal sensor faces forward too.
  EXPECT_GT(MeanOver(*facing, stop, 10, "thermal0"), MeanOver(*away, stop, 10, "thermal0") + 0.5);
}

TEST(CritterbotTest, TheFrontLightRisesWhenApproachingTheLampAndSaturatesThere) {
  auto robot = Make({.settings = {{"start_x", "-0.5"}, {"start_heading", "-90"}}});
  ASSERT_NE(robot, nullptr);
  const std::size_t forward = Action(*robot, "forward");
  double last = MeanOver(*robot, Action(*robot, "stop"), 3, "light0");
  double last_thermal = Read(*robot, "thermal0");
  for (int leg = 0; leg < 4; ++leg) {
    const double now = MeanOver(*robot, forward, 5, "light0");
    EXPECT_GT(now, last + 10.0) << "leg " << leg << " at y = " << robot->pose().y;
    last = now;
  }
  EXPECT_GT(Read(*robot, "thermal0"), last_thermal + 1.0);
  last_thermal = Read(*robot, "thermal0");
  for (int t = 0; t < 20; ++t) robot->step(forward);  // on to the lamp
  EXPECT_EQ(Read(*robot, "bump"), 1.0);
  EXPECT_GT(Read(*robot, "light0"), 1015.0);  // saturated (1023 less noise)
  EXPECT_NEAR(Read(*robot, "light2"), 40.0, 10.0);
  EXPECT_GT(Read(*robot, "thermal0"), last_thermal + 5.0);
}

TEST(CritterbotTest, TheBeaconIsSeenOnlyFacingTheStationAndFlashes) {
  // The beacon is at (0.6, 1.09), due north (90 degrees) of (0.6, 0).
  auto facing = Make({.settings = {{"start_x", "0.6"}, {"start_heading", "90"}}});
  ASSERT_NE(facing, nullptr);
  const std::size_t stop = Action(*facing, "stop");
  int on = 0, off = 0, switches = 0;
  bool was_on = Read(*facing, "beacon") > 0;
  for (int t = 0; t < 80; ++t) {  // 8 s: four flashes
    facing->step(stop);
    const bool seen = Read(*facing, "beacon") > 0;
    (seen ? on : off) += 1;
    switches += seen != was_on;
    was_on = seen;
  }
  EXPECT_EQ(on, 40);
  EXPECT_EQ(off, 40);
  EXPECT_EQ(switches, 8);

  for (const char* heading : {"-90", "0", "180", "135"}) {
    auto other = Make({.settings = {{"start_x", "0.6"}, {"start_heading", heading}}});
    ASSERT_NE(other, nullptr);
    double most = 0;
    for (int t = 0; t < 40; ++t) {
      other->step(stop);
      most = std::max(most, Read(*other, "beacon"));
    }
    EXPECT_EQ(most, 0.0) << "seen at heading " << heading;
  }
}

TEST(CritterbotTest, MagnetometerXAndYFollowTheHeading) {
  auto robot = Make({.action_set = "rotate"});
  ASSERT_NE(robot, nullptr);
  double min_x = 1e9, max_x = -1e9, min_y = 1e9, max_y = -1e9;
  for (int t = 0; t < 45; ++t) {  // more than a full turn
    robot->step(Action(*robot, "rotate_left"));
    const double mx = Read(*robot, "mag_x"), my = Read(*robot, "mag_y");
    // The field points north (+y): x forward reads its sine, y its cosine.
    const double h = robot->pose().heading;
    EXPECT_NEAR(mx, 13.0 * std::sin(h), 2.5);
    EXPECT_NEAR(my, 13.0 * std::cos(h), 2.5);
    EXPECT_NEAR(Read(*robot, "mag_z"), -56.0, 2.5);  // the vertical part does not turn
    min_x = std::min(min_x, mx), max_x = std::max(max_x, mx);
    min_y = std::min(min_y, my), max_y = std::max(max_y, my);
  }
  EXPECT_GT(max_x - min_x, 20.0);
  EXPECT_GT(max_y - min_y, 20.0);
}

TEST(CritterbotTest, MotorCurrentRisesWithADriveCommandAndTemperatureRisesSlowly) {
  auto robot = Make({.action_set = "drive", .noise = 0.0});
  ASSERT_NE(robot, nullptr);
  EXPECT_LT(MeanOver(*robot, Action(*robot, "rest"), 5, "motor0_current"), 0.01);
  const double ambient = Read(*robot, "motor0_temperature");
  EXPECT_NEAR(ambient, 22.0, 0.5);
  robot->step(Action(*robot, "forward"));
  EXPECT_GT(Read(*robot, "motor0_current"), 0.3);  // accelerating
  EXPECT_GT(Read(*robot, "motor2_current"), 0.3);
  EXPECT_LT(Read(*robot, "motor1_current"), 0.1);                 // the back wheel is held still
  EXPECT_NEAR(Read(*robot, "motor0_temperature"), ambient, 0.4);  // not yet warm
  // 30 s forward: 3 s to the wall, then stalled against it.
  const double stalled = MeanOver(*robot, Action(*robot, "forward"), 300, "motor0_current");
  EXPECT_GT(Read(*robot, "motor0_current"), 1.0);
  EXPECT_GT(stalled, 1.0);
  const double warm = Read(*robot, "motor0_temperature");
  EXPECT_GT(warm, ambient + 2.0);
  EXPECT_LT(warm, ambient + 15.0);  // slow: a 200 s time constant
  EXPECT_NEAR(Read(*robot, "motor1_temperature"), ambient, 0.5);
  // Resting, it cools, slowly.
  const double rested = MeanOver(*robot, Action(*robot, "rest"), 300, "motor0_temperature");
  EXPECT_LT(Read(*robot, "motor0_temperature"), warm - 0.3);
  EXPECT_GT(rested, ambient + 1.0);
}

TEST(CritterbotTest, TheTwentySevenWheelActionsMoveTheRobotDistinctly) {
  struct Move {
    double dx, dy, dh;
  };
  auto robot = Make({.action_set = "wheels27", .noise = 0.0});
  ASSERT_NE(robot, nullptr);
  std::vector<Move> moves;
  for (std::size_t a = 0; a < 27; ++a) {
    robot->reset(1);                              // at the centre, facing +x
    for (int t = 0; t < 10; ++t) robot->step(a);  // 1 s
    const Critterbot::Pose p = robot->pose();
    moves.push_back({p.x, p.y, p.heading});
  }
  auto at = [&](const std::string& name) { return moves[Action(*robot, name)]; };
  // Opposite commands, opposite straight lines.
  const Move a = at("+10/-10/0"), b = at("-10/+10/0");
  const double la = std::hypot(a.dx, a.dy), lb = std::hypot(b.dx, b.dy);
  EXPECT_GT(la, 0.2);
  EXPECT_NEAR(la, lb, 0.01);
  EXPECT_LT((a.dx * b.dx + a.dy * b.dy) / (la * lb), -0.99);
  EXPECT_NEAR(a.dh, 0.0, 0.01);
  // All the same way: a turn in place; none: no motion.
  EXPECT_GT(at("+10/+10/+10").dh, 1.0);
  EXPECT_LT(std::hypot(at("+10/+10/+10").dx, at("+10/+10/+10").dy), 0.01);
  EXPECT_LT(at("-10/-10/-10").dh, -1.0);
  const Move none = at("0/0/0");
  EXPECT_EQ(std::hypot(none.dx, none.dy) + std::abs(none.dh), 0.0);
  // Every action ends somewhere else.
  for (std::size_t i = 0; i < moves.size(); ++i)
    for (std::size_t j = i + 1; j < moves.size(); ++j) {
      const double dist = std::hypot(moves[i].dx - moves[j].dx, moves[i].dy - moves[j].dy,
                                     0.2 * (moves[i].dh - moves[j].dh));
      EXPECT_GT(dist, 0.05) << "actions " << i << " and " << j;
    }
}

// Readings of `steps` random actions from a robot reset to `seed`.
std::vector<double> RandomRun(std::uint64_t seed, int steps) {
  auto robot = Make({.action_set = "wheels27", .seed = seed});
  std::vector<double> all, s(robot->info().sensors.size());
  std::mt19937 actions(99);
  for (int t = 0; t < steps; ++t) {
    robot->step(actions() % 27);
    robot->observe(s);
    all.insert(all.end(), s.begin(), s.end());
  }
  return all;
}

TEST(CritterbotTest, IsDeterministicForASeedAndDiffersAcrossSeeds) {
  const std::vector<double> a = RandomRun(5, 200), b = RandomRun(5, 200), c = RandomRun(6, 200);
  EXPECT_TRUE(a == b);  // bit for bit
  EXPECT_FALSE(a == c);
  // reset() starts the same episode again on the same robot.
  auto robot = Make({.action_set = "wheels27", .seed = 5});
  std::vector<double> first(robot->info().sensors.size()), again(first.size());
  robot->observe(first);
  for (int t = 0; t < 50; ++t) robot->step(t % 27);
  robot->reset(5);
  robot->observe(again);
  EXPECT_TRUE(first == again);
  EXPECT_EQ(robot->time(), 0.0);
}

TEST(CritterbotTest, BadOptionsAndSettingsGiveClearErrors) {
  auto fails = [](RobotOptions o, const std::string& needle) {
    Result<std::unique_ptr<Robot>> r = make_robot("critterbot", o);
    ASSERT_FALSE(r.ok()) << needle;
    EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument) << r.status().message();
    EXPECT_NE(r.status().message().find(needle), std::string::npos) << r.status().message();
  };
  fails({.action_set = "dance"}, "dance");
  fails({.action_set = "dance"}, "wheels27");  // the message lists the sets
  fails({.time_step = 0.2}, "0.2");
  fails({.time_step = 0.2}, "0.03");
  fails({.settings = {{"floor", "ice"}}}, "ice");
  fails({.settings = {{"floor", "ice"}}}, "carpet, wood, air");
  fails({.settings = {{"start_x", "abc"}}}, "start_x");
  fails({.settings = {{"start_y", "2"}}}, "start_y");
  fails({.settings = {{"start_heading", "nan"}}}, "start_heading");

  Result<std::unique_ptr<Robot>> r = make_robot("critterbot", {.time_step = 0.5});
  ASSERT_TRUE(r.ok()) << r.status().message();
  Robot& robot = *r.value();
  EXPECT_DOUBLE_EQ(robot.time_step(), 0.5);
  EXPECT_EQ(robot.set("floor", "ice").code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(robot.set("gravity", "1").code(), Status::Code::kNotFound);
  EXPECT_TRUE(robot.set("floor", "wood").ok());
  EXPECT_TRUE(robot.set("start_heading", "-45.5").ok());
}

TEST(CritterbotTest, ALongRandomRunStaysFiniteAndInRange) {
  auto robot = Make({.action_set = "wheels27"});
  ASSERT_NE(robot, nullptr);
  const auto& info = robot->info().sensors;
  std::vector<double> s(info.size());
  std::mt19937 rng(7);
  const char* floors[] = {"carpet", "wood", "air", "carpet"};
  int bumps = 0;
  for (int t = 0; t < 3000; ++t) {
    if (t % 750 == 0) {
      ASSERT_TRUE(robot->set("floor", floors[t / 750]).ok());
    }
    robot->step(rng() % 27);
    robot->observe(s);
    for (std::size_t k = 0; k < s.size(); ++k) {
      ASSERT_TRUE(std::isfinite(s[k])) << info[k].name << " at step " << t;
      ASSERT_GE(s[k], info[k].min) << info[k].name << " at step " << t;
      ASSERT_LE(s[k], info[k].max) << info[k].name << " at step " << t;
    }
    bumps += s[Sensor(*robot, "bump")] > 0;
    const Critterbot::Pose p = robot->pose();
    ASSERT_LT(std::abs(p.x), 1.25) << "left the pen at step " << t;
    ASSERT_LT(std::abs(p.y), 1.25) << "left the pen at step " << t;
  }
  EXPECT_GT(bumps, 0);  // it did meet the walls
  EXPECT_EQ(robot->counters().at(0).first, "physics_resets");
  EXPECT_EQ(robot->counters().at(0).second, 0u);
}

TEST(CritterbotTest, PictureShowsTheRobotInItsPen) {
  auto robot = Make({});
  ASSERT_NE(robot, nullptr);
  std::vector<std::uint8_t> rgb;
  robot->picture(64, 48, rgb);
  ASSERT_EQ(rgb.size(), 64u * 48u * 3u);
  int green = 0;  // the shell's colour: green well above red and blue
  for (std::size_t i = 0; i < rgb.size(); i += 3)
    green += rgb[i + 1] > rgb[i] + 40 && rgb[i + 1] > rgb[i + 2] + 40;
  EXPECT_GT(green, 10);
}

}  // namespace
}  // namespace horde
