// `horde run --live`: a horde learning from a fake robot on the loopback
// address (tests/support/fake_robot.h), run as a process: the session, a
// malformed line, the robot's goodbye, the checkpoint at the disconnect and a
// resumed second session.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/fake_robot.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::FakeRobot;
using testing::FakeRobotScript;
using testing::FakeRobotStep;
using testing::HordeBinary;
using testing::RunCommand;

// Predicts the distance to the wall, and the time to reach it driving forward.
constexpr const char* kHorde = R"(
[clock]
step = 0.1
[actions]
names = ["forward", "reverse", "rest"]
[[signal]]
name = "position"
[[signal]]
name = "distance"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "position", min = 0, max = 1.0001, tiles = 11 }]
  tilings = 1
  memory = 16
[[policy]]
name = "random"
uniform = true
[[policy]]
name = "forward"
action = "forward"
[behaviour]
policy = "random"
[[demon]]
name = "distance_next"
policy = "random"
features = "f"
cumulant = "distance"
gamma = 0.5
learner = { algorithm = "td", alpha = 0.1 }
[[demon]]
name = "steps_to_wall"
policy = "forward"
features = "f"
cumulant = 1
gamma = "distance > 0"
learner = { algorithm = "gtd", alpha = 0.1, alpha_h = 0.01 }
)";

class HordeRunLive : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("horde_runlive_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    std::ofstream(Path("h.toml")) << kHorde;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& n) const { return (dir_ / n).string(); }
  std::filesystem::path dir_;
};

TEST_F(HordeRunLive, ASessionEndsCleanlyWithACheckpointAndResumes) {
  std::string out, err;
  {
    auto robot = FakeRobot::ServeTrack({.steps = 150});
    ASSERT_EQ(RunCommand(HordeBinary() + " run " + Path("h.toml") + " --live " + robot->address() +
                             " --checkpoint " + Path("ck") + " --quiet",
                         &out, &err),
              0)
        << err;
    robot->join();
    EXPECT_EQ(robot->error(), "");
    EXPECT_EQ(robot->actions().size(), 150u);  // every observation was answered
  }
  EXPECT_NE(out.find("150 rows (150 learned from this run)"), std::string::npos) << out;
  EXPECT_NE(out.find("0 malformed lines skipped"), std::string::npos) << out;
  ASSERT_TRUE(std::filesystem::exists(Path("ck/horde.ckpt")));
  // The robot comes back: the learning state goes on from where it was.
  {
    auto robot = FakeRobot::ServeTrack({.steps = 100, .start = 4});
    ASSERT_EQ(RunCommand(HordeBinary() + " run " + Path("h.toml") + " --live " + robot->address() +
                             " --resume " + Path("ck") + " --checkpoint " + Path("ck") + " --quiet",
                         &out, &err),
              0)
        << err;
    robot->join();
    EXPECT_EQ(robot->error(), "");
  }
  EXPECT_NE(out.find("250 rows (100 learned from this run)"), std::string::npos) << out;
  // Two trajectories, 149 + 99 transitions: nothing is learned across the
  // reconnection (the first session's last state never leads to the second's first).
  EXPECT_NE(out.find("248 transitions learned"), std::string::npos) << out;
}

TEST_F(HordeRunLive, MalformedLinesAreCountedAndSkippedAndADisconnectIsNotAnError) {
  FakeRobotScript script;
  script.hello =
      testing::FakeHello({"position", "distance", "bump"}, {"forward", "reverse", "rest"}, 0.1);
  for (int k = 0; k < 20; ++k) {
    const double p = 0.05 * k;
    script.steps.push_back(
        FakeRobotStep::Observation({{"t", 0.1 * (k + 1)}, {"sensors", {p, 1.0 - p, 0.0}}}));
    if (k == 5) script.steps.push_back(FakeRobotStep::Raw("{not json"));
    if (k == 9)
      script.steps.push_back(FakeRobotStep::Raw(R"({"type":"observation","sensors":[1]})"));
  }
  script.steps.push_back(FakeRobotStep::Close());  // no goodbye: the cable is pulled
  auto robot = FakeRobot::Serve(script);
  std::string out, err;
  ASSERT_EQ(RunCommand(HordeBinary() + " run " + Path("h.toml") + " --live " + robot->address() +
                           " --checkpoint " + Path("ck") + " --quiet",
                       &out, &err),
            0)
      << err;
  robot->join();
  EXPECT_NE(out.find("20 rows"), std::string::npos) << out;
  EXPECT_NE(out.find("2 malformed lines skipped"), std::string::npos) << out;
  EXPECT_NE(err.find("line 8"), std::string::npos) << err;  // the warning names the line
  EXPECT_TRUE(std::filesystem::exists(Path("ck/horde.ckpt")));
}

TEST_F(HordeRunLive, ARobotThatIsNotThereIsNamed) {
  std::string out, err;
  EXPECT_EQ(RunCommand(HordeBinary() + " run " + Path("h.toml") + " --live tcp://127.0.0.1:1", &out,
                       &err),
            2);
  EXPECT_NE(err.find("tcp://127.0.0.1:1"), std::string::npos) << err;
  // A robot whose sensors the horde cannot read.
  FakeRobotScript script;  // the default hello: ir0, ir1, light
  script.steps.push_back(FakeRobotStep::Bye());
  auto robot = FakeRobot::Serve(script);
  EXPECT_EQ(RunCommand(HordeBinary() + " run " + Path("h.toml") + " --live " + robot->address(),
                       &out, &err),
            2);
  robot->join();
  EXPECT_NE(err.find("\"position\""), std::string::npos) << err;
}

}  // namespace
}  // namespace horde
