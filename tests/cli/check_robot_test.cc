// `horde check FILE --robot NAME`: the file's sensors, actions and time step
// against a simulated robot, before any run; and the same short message when
// `horde run --robot` meets a sensor the robot lacks. Each run as a process.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/test_util.h"

namespace horde {
namespace {

using testing::HordeBinary;
using testing::RunCommand;

// One sensor signal `sensor` (its [[signal]] on line 7), the actions `actions`, step `step`.
std::string Horde(const std::string& sensor, const std::string& actions, const std::string& step) {
  return "[clock]\nstep = " + step + "\n[actions]\nnames = [" + actions +
         "]\n[behaviour]\npolicy = \"u\"\n[[signal]]\nname = \"" + sensor +
         "\"\n[[feature_set]]\nname = \"f\"\n  [[feature_set.component]]\n  type = \"bias\"\n"
         "[[policy]]\nname = \"u\"\nuniform = true\n[[demon]]\nname = \"d\"\npolicy = \"u\"\n"
         "features = \"f\"\ncumulant = \"" +
         sensor + "\"\ngamma = 0.5\nlearner = { algorithm = \"td\", alpha = 0.1 }\n";
}

const char* kCritterbotActions = R"("forward", "reverse", "rest")";
const char* kKobukiActions = R"("forward", "turn_left", "turn_right", "stop")";

class HordeCheckRobot : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("horde_checkrobot_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  int Run(const std::string& args, std::string* out, std::string* err) {
    return RunCommand(HordeBinary() + " " + args, out, err);
  }
  std::filesystem::path dir_;
};

TEST_F(HordeCheckRobot, AFileThatFitsSaysSo) {
  const std::string f = Write("ok.toml", Horde("ir0", kCritterbotActions, "0.1"));
  std::string out, err;
  ASSERT_EQ(Run("check " + f + " --robot critterbot", &out, &err), 0) << err;
  EXPECT_NE(out.find("fits the critterbot"), std::string::npos) << out;
  // Without --robot nothing is said of a robot.
  ASSERT_EQ(Run("check " + f, &out, &err), 0) << err;
  EXPECT_EQ(out.find("fits the"), std::string::npos) << out;
}

TEST_F(HordeCheckRobot, AMisspelledSensorIsNamedAtItsLineWithWhatWasMeant) {
  const std::string f = Write("typo.toml", Horde("ir00", kCritterbotActions, "0.1"));
  std::string out, err;
  // It loads: a horde file does not know which robot it will meet.
  ASSERT_EQ(Run("check " + f, &out, &err), 0) << err;
  EXPECT_EQ(Run("check " + f + " --robot critterbot", &out, &err), 2);
  EXPECT_NE(err.find(f + ":7:1: "), std::string::npos) << err;
  EXPECT_NE(err.find("signal \"ir00\": the critterbot has no sensor \"ir00\" (did you mean "
                     "\"ir0\"?)"),
            std::string::npos)
      << err;
  // 33 sensors: ten named, then the count.
  EXPECT_NE(err.find("\"ir9\" and 23 more"), std::string::npos) << err;
}

TEST_F(HordeCheckRobot, ThousandsOfCameraChannelsMakeAShortMessage) {
  const std::string f = Write("kobuki.toml", Horde("bump_lef", kKobukiActions, "0.1"));
  std::string out, err;
  EXPECT_EQ(Run("check " + f + " --robot kobuki", &out, &err), 2);
  EXPECT_NE(err.find("did you mean \"bump_left\"?"), std::string::npos) << err;
  EXPECT_NE(err.find("and 3599 more"), std::string::npos) << err;
  EXPECT_LT(err.size(), 1000u) << err.substr(0, 2000);
  // `horde run` says the same, as short.
  std::string run_err;
  EXPECT_EQ(Run("run " + f + " --robot kobuki --steps 5 --out " + (dir_ / "p.csv").string(), &out,
                &run_err),
            2);
  EXPECT_LT(run_err.size(), 1000u) << run_err.substr(0, 2000);
  EXPECT_NE(run_err.find(err.substr(err.find(f))), std::string::npos)
      << "check: " << err << "run: " << run_err;
}

TEST_F(HordeCheckRobot, ActionsAndTimeStepAreCheckedToo) {
  std::string out, err;
  const std::string fly = Write("fly.toml", Horde("ir0", R"("forward", "fly")", "0.1"));
  EXPECT_EQ(Run("check " + fly + " --robot critterbot", &out, &err), 2);
  EXPECT_NE(err.find("are not all in one action set of the critterbot"), std::string::npos) << err;
  const std::string slow = Write("slow.toml", Horde("ir0", kCritterbotActions, "0.07"));
  EXPECT_EQ(Run("check " + slow + " --robot critterbot", &out, &err), 2);
  EXPECT_NE(err.find("a time step of 0.07 s is not one of the robot's"), std::string::npos) << err;
  EXPECT_EQ(Run("check " + slow + " --robot wall-e", &out, &err), 2);
  EXPECT_NE(err.find("no robot \"wall-e\""), std::string::npos) << err;
}

}  // namespace
}  // namespace horde
