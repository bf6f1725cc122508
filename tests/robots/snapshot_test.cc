// Snapshots of every simulated robot: restoring one and stepping gives the
// observations, bit for bit, that stepping on from where it was taken gave;
// a snapshot fits only the robot kind and configuration it came from.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "horde/robots/robot.h"
#include "horde/robots/robot_snapshot.h"

namespace horde {
namespace {

using Settings = std::vector<std::pair<std::string, std::string>>;

std::unique_ptr<Robot> Make(const std::string& name, Settings settings = {}, std::uint64_t seed = 5,
                            double noise = 1.0) {
  Result<std::unique_ptr<Robot>> r =
      make_robot(name, {.seed = seed, .noise = noise, .settings = std::move(settings)});
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r).value() : nullptr;
}

// A fixed but varied action sequence: every action, in runs.
std::size_t ActionAt(std::size_t t, std::size_t n_actions) { return (t / 3 + t * t) % n_actions; }

// `m` steps from `t0` on: the observations (with the one before the first
// step), the times and the counters, as raw bytes so that -0.0 != 0.0 and a
// NaN equals itself.
struct Trace {
  std::vector<std::uint64_t> bits;
  std::vector<std::pair<std::string, std::uint64_t>> counters;
};
Trace Follow(Robot& robot, std::size_t t0, std::size_t m) {
  Trace trace;
  std::vector<double> s(robot.info().sensors.size());
  auto record = [&] {
    robot.observe(s);
    for (double x : s) {
      std::uint64_t b;
      std::memcpy(&b, &x, sizeof b);
      trace.bits.push_back(b);
    }
    const double t = robot.time();
    std::uint64_t b;
    std::memcpy(&b, &t, sizeof b);
    trace.bits.push_back(b);
  };
  record();
  for (std::size_t t = t0; t < t0 + m; ++t) {
    robot.step(ActionAt(t, robot.n_actions()));
    record();
  }
  trace.counters = robot.counters();
  return trace;
}

struct Case {
  std::string robot;
  Settings settings;
  std::size_t n, m;  // steps before the snapshot, steps after
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.robot << " after " << c.n << " steps"; }

class SnapshotTest : public ::testing::TestWithParam<Case> {};

TEST_P(SnapshotTest, RestoreThenStepRepeatsBitForBit) {
  const Case& c = GetParam();
  std::unique_ptr<Robot> robot = Make(c.robot, c.settings);
  ASSERT_NE(robot, nullptr);
  for (std::size_t t = 0; t < c.n; ++t) robot->step(ActionAt(t, robot->n_actions()));
  const RobotSnapshot snap = robot->snapshot();
  EXPECT_EQ(snap.time(), robot->time());
  const Trace first = Follow(*robot, c.n, c.m);
  // Twice from the same snapshot, and once from a copy of it.
  ASSERT_TRUE(robot->restore(snap).ok());
  const Trace second = Follow(*robot, c.n, c.m);
  const RobotSnapshot copy = snap;
  ASSERT_TRUE(robot->restore(copy).ok());
  const Trace third = Follow(*robot, c.n, c.m);
  ASSERT_EQ(first.bits.size(), second.bits.size());
  EXPECT_TRUE(first.bits == second.bits) << c.robot << ": the restored run differs";
  EXPECT_TRUE(first.bits == third.bits) << c.robot << ": the run from a copy differs";
  EXPECT_EQ(first.counters, second.counters);
  // The runs must not be trivially equal: the robot moved and its readings
  // changed after the snapshot.
  const std::size_t width = robot->info().sensors.size() + 1;
  EXPECT_FALSE(std::equal(first.bits.begin(), first.bits.begin() + width,
                          first.bits.end() - static_cast<std::ptrdiff_t>(width)));
}

TEST_P(SnapshotTest, RestoreUndoesAResetAndAnotherSeed) {
  const Case& c = GetParam();
  std::unique_ptr<Robot> robot = Make(c.robot, c.settings);
  ASSERT_NE(robot, nullptr);
  for (std::size_t t = 0; t < c.n; ++t) robot->step(ActionAt(t, robot->n_actions()));
  const RobotSnapshot snap = robot->snapshot();
  const Trace first = Follow(*robot, c.n, c.m);
  // A fresh robot of the same kind and configuration, on another episode,
  // takes the snapshot as well as the robot it came from.
  std::unique_ptr<Robot> other = Make(c.robot, c.settings, /*seed=*/99);
  ASSERT_NE(other, nullptr);
  for (std::size_t t = 0; t < 7; ++t) other->step(ActionAt(t + 1, other->n_actions()));
  ASSERT_TRUE(other->restore(snap).ok());
  const Trace second = Follow(*other, c.n, c.m);
  EXPECT_TRUE(first.bits == second.bits) << c.robot << ": the run in another robot differs";
  EXPECT_EQ(first.counters, second.counters);
}

INSTANTIATE_TEST_SUITE_P(Robots, SnapshotTest,
                         ::testing::Values(Case{"critterbot", {}, 40, 30},
                                           Case{"critterbot", {{"floor", "air"}}, 10, 10},
                                           Case{"kobuki", {{"camera", "20x15"}}, 30, 30},
                                           Case{"dynamixel", {}, 20, 30}, Case{"lego", {}, 12, 30},
                                           Case{"lego", {{"start", "random"}}, 12, 30}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return i.param.robot + std::to_string(i.index);
                         });

// A setting changed after the snapshot is put back too: the floor under the
// Critterbot is part of its state.
TEST(Snapshot, RestoresTheCritterbotsFloor) {
  std::unique_ptr<Robot> robot = Make("critterbot");
  ASSERT_NE(robot, nullptr);
  for (std::size_t t = 0; t < 20; ++t) robot->step(0);
  const RobotSnapshot snap = robot->snapshot();
  const Trace on_carpet = Follow(*robot, 0, 10);
  ASSERT_TRUE(robot->restore(snap).ok());
  ASSERT_TRUE(robot->set("floor", "air").ok());
  const Trace in_air = Follow(*robot, 0, 10);
  EXPECT_FALSE(on_carpet.bits == in_air.bits);  // the floor does change the readings
  ASSERT_TRUE(robot->restore(snap).ok());
  EXPECT_TRUE(Follow(*robot, 0, 10).bits == on_carpet.bits);
}

TEST(Snapshot, RefusesAnotherRobotKind) {
  std::unique_ptr<Robot> critterbot = Make("critterbot");
  std::unique_ptr<Robot> kobuki = Make("kobuki", {{"camera", "off"}});
  ASSERT_NE(critterbot, nullptr);
  ASSERT_NE(kobuki, nullptr);
  std::vector<double> before(kobuki->info().sensors.size()), after(before.size());
  kobuki->step(0);
  kobuki->observe(before);
  const Status s = kobuki->restore(critterbot->snapshot());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find("critterbot"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("kobuki"), std::string::npos) << s.message();
  kobuki->observe(after);
  EXPECT_EQ(before, after);  // refused: nothing changed
}

TEST(Snapshot, RefusesAnotherModelSizeOrConfiguration) {
  std::unique_ptr<Robot> small = Make("kobuki", {{"camera", "20x15"}});
  std::unique_ptr<Robot> large = Make("kobuki", {{"camera", "40x30"}});
  ASSERT_NE(small, nullptr);
  ASSERT_NE(large, nullptr);
  const Status s = large->restore(small->snapshot());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("909 sensors"), std::string::npos) << s.message();   // 9 + 20*15*3
  EXPECT_NE(s.message().find("3609 sensors"), std::string::npos) << s.message();  // 9 + 40*30*3

  std::unique_ptr<Robot> drive = Make("critterbot");
  Result<std::unique_ptr<Robot>> rotate = make_robot("critterbot", {.action_set = "rotate"});
  ASSERT_TRUE(rotate.ok()) << rotate.status().message();
  EXPECT_FALSE(rotate.value()->restore(drive->snapshot()).ok());
  std::unique_ptr<Robot> noiseless = Make("dynamixel", {}, 5, 0.0);
  EXPECT_FALSE(noiseless->restore(Make("dynamixel")->snapshot()).ok());
}

TEST(Snapshot, RefusesAnEmptySnapshot) {
  std::unique_ptr<Robot> robot = Make("lego");
  ASSERT_NE(robot, nullptr);
  const RobotSnapshot empty;
  EXPECT_TRUE(empty.empty());
  const Status s = robot->restore(empty);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("empty snapshot"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace horde
