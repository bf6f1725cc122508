// `horde run` stopped from outside, and runs whose disk fails them, each run
// as a process: SIGINT, SIGTERM and SIGHUP end a run after a whole step with
// its checkpoint saved, its CSV in whole rows, its summary printed and the
// exit status 128 + the signal; a live robot is told goodbye; a file size
// limit (ulimit -f) fails the run with the file named and the previous
// checkpoint intact.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "support/fake_robot.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::FakeRobot;
using testing::HordeBinary;
using testing::RunCommand;

// A small horde on the simulated Critterbot's drive actions.
constexpr const char* kRobotHorde = R"(
[clock]
step = 0.1
[actions]
names = ["forward", "reverse", "rest"]
[[signal]]
name = "ir0"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "ir0", min = 0, max = 256, tiles = 8 }]
  tilings = 4
[[policy]]
name = "random"
uniform = true
[behaviour]
policy = "random"
[[demon]]
name = "ir_next"
policy = "random"
features = "f"
cumulant = "ir0"
gamma = 0.8
learner = { algorithm = "td", alpha = 0.02 }
[[demon]]
name = "ir_far"
policy = "random"
features = "f"
cumulant = "ir0"
gamma = 0.95
learner = { algorithm = "td", alpha = 0.02 }
)";

// The same for the fake track robot (tests/support/fake_robot.h).
constexpr const char* kTrackHorde = R"(
[clock]
step = 0.1
[actions]
names = ["forward", "reverse", "rest"]
[[signal]]
name = "position"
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
[behaviour]
policy = "random"
[[demon]]
name = "position_next"
policy = "random"
features = "f"
cumulant = "position"
gamma = 0.5
learner = { algorithm = "td", alpha = 0.1 }
)";

class HordeRunSignal : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("horde_runsignal_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    std::ofstream(Path("robot.toml")) << kRobotHorde;
    std::ofstream(Path("track.toml")) << kTrackHorde;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& n) const { return (dir_ / n).string(); }
  static std::string Slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  // Starts `horde <args>` in the background, waits for its first progress
  // line (the run is then learning), sends it `signals` (e.g. "TERM") and
  // returns its exit status; its stderr is left in err.txt. (A background
  // job of a shell starts with SIGINT ignored: horde must install its own.)
  // With `wait_for`, it also waits for that file to exist.
  // With `input`, a shell command whose output is piped into horde's stdin.
  int RunAndSignal(const std::string& args, const std::string& signals,
                   const std::string& wait_for = "", const std::string& input = "") {
    const std::string err = Path("err.txt");
    const std::string ready = "grep -q \" steps\" " + err + " 2>/dev/null" +
                              (wait_for.empty() ? "" : " && [ -e " + wait_for + " ]");
    std::string script = (input.empty() ? "" : input + " | ") + HordeBinary() + " " + args + " 2>" +
                         err + " & pid=$!; i=0; " + "while ! { " + ready +
                         "; } && [ $i -lt 400 ]; do sleep 0.05; i=$((i+1)); done; ";
    std::istringstream each(signals);
    for (std::string s; each >> s;) script += "kill -" + s + " $pid; ";
    // A process that does not stop within 20 s is killed: the test then
    // fails instead of hanging.
    script += "(sleep 20; kill -9 $pid 2>/dev/null) & w=$!; wait $pid; rc=$?; kill $w; echo rc=$rc";
    std::string out, ignored;
    RunCommand("sh -c '" + script + "'", &out, &ignored);
    const std::size_t at = out.rfind("rc=");
    return at == std::string::npos ? -1 : std::stoi(out.substr(at + 3));
  }

  // Every line of a CSV ends with '\n' and has as many cells as its header.
  static void ExpectWholeRows(const std::string& csv, bool may_be_empty = false) {
    if (may_be_empty && csv.empty()) return;
    ASSERT_FALSE(csv.empty());
    EXPECT_EQ(csv.back(), '\n');
    std::istringstream in(csv);
    std::string line;
    std::getline(in, line);
    const auto cells = std::count(line.begin(), line.end(), ',');
    std::size_t rows = 0;
    while (std::getline(in, line)) {
      ++rows;
      ASSERT_EQ(std::count(line.begin(), line.end(), ','), cells) << "row " << rows << ": " << line;
    }
    EXPECT_GT(rows, 0u);
  }

  // A simulated run of (almost) forever with a checkpoint folder, stopped by
  // `signal`: it saves, exits 128 + the signal, and the checkpoint resumes.
  void ExpectAGracefulStop(const std::string& signal, int signo) {
    const std::string args = "run " + Path("robot.toml") +
                             " --robot critterbot --steps 100000000 --progress 0.05 --checkpoint " +
                             Path("ck") + " --out " + Path("p.csv");
    EXPECT_EQ(RunAndSignal(args, signal), 128 + signo);
    const std::string err = Slurp(Path("err.txt"));
    EXPECT_NE(err.find("stopped by SIG" + signal + " after "), std::string::npos) << err;
    EXPECT_NE(err.find("the state is saved to " + Path("ck/horde.ckpt")), std::string::npos) << err;
    ExpectWholeRows(Slurp(Path("p.csv")));
    ASSERT_TRUE(std::filesystem::exists(Path("ck/horde.ckpt")));
    std::string out, err2;
    ASSERT_EQ(RunCommand(HordeBinary() + " run " + Path("robot.toml") +
                             " --robot critterbot --steps 10 --quiet --resume " + Path("ck"),
                         &out, &err2),
              0)
        << err2;
    EXPECT_NE(out.find("(10 learned from this run)"), std::string::npos) << out;
  }

  std::filesystem::path dir_;
};

TEST_F(HordeRunSignal, SigtermStopsARunThatSavesAndResumes) {
  ExpectAGracefulStop("TERM", SIGTERM);
}
TEST_F(HordeRunSignal, SigintStopsARunThatSavesAndResumes) { ExpectAGracefulStop("INT", SIGINT); }
TEST_F(HordeRunSignal, SighupStopsARunThatSavesAndResumes) { ExpectAGracefulStop("HUP", SIGHUP); }

// A log replay stopped by a signal saves what it learned from the rows read.
// The log is an endless stream on stdin, so the signal always comes mid-run.
TEST_F(HordeRunSignal, ALogReplayStoppedBySigtermSavesAndResumes) {
  std::ofstream(Path("log.sh"))
      << "awk 'BEGIN { print \"time,action,b,ir0\"; "
         "for (i = 1; ; i++) printf \"%.1f,forward,1,%d\\n\", i / 10, i % 256 }'\n";
  const std::string args = "run " + Path("robot.toml") + " --log /dev/stdin --progress 0.05 " +
                           "--checkpoint " + Path("ck") + " --out " + Path("p.csv");
  EXPECT_EQ(RunAndSignal(args, "TERM", "", "sh " + Path("log.sh")), 128 + SIGTERM);
  const std::string err = Slurp(Path("err.txt"));
  EXPECT_NE(err.find("stopped by SIGTERM after "), std::string::npos) << err;
  EXPECT_NE(err.find("the state is saved to " + Path("ck/horde.ckpt")), std::string::npos) << err;
  ExpectWholeRows(Slurp(Path("p.csv")));
  std::string out, err2;
  ASSERT_EQ(RunCommand(HordeBinary() + " run " + Path("robot.toml") +
                           " --robot critterbot --steps 10 --quiet --resume " + Path("ck"),
                       &out, &err2),
            0)
      << err2;
  EXPECT_NE(out.find("(10 learned from this run)"), std::string::npos) << out;
}

TEST_F(HordeRunSignal, WithoutACheckpointFolderTheLossIsSaid) {
  EXPECT_EQ(RunAndSignal("run " + Path("robot.toml") +
                             " --robot critterbot --steps 100000000 --progress 0.05 --out " +
                             Path("p.csv"),
                         "TERM"),
            128 + SIGTERM);
  const std::string err = Slurp(Path("err.txt"));
  EXPECT_NE(err.find("no --checkpoint: the "), std::string::npos) << err;
  EXPECT_NE(err.find(" steps learned are not saved"), std::string::npos) << err;
  ExpectWholeRows(Slurp(Path("p.csv")));
}

TEST_F(HordeRunSignal, ASecondSignalExitsAtOnceLeavingWholeFiles) {
  // The first signal asks for a stop; the second, sent at once, may land
  // while the stop is being written: the process then leaves at once, with
  // the last whole checkpoint and (maybe none yet, else) whole rows.
  const int rc = RunAndSignal("run " + Path("robot.toml") +
                                  " --robot critterbot --steps 100000000 --progress 0.05 "
                                  "--checkpoint " +
                                  Path("ck") + " --every 100 --out " + Path("p.csv"),
                              "TERM TERM", Path("ck/horde.ckpt"));
  EXPECT_EQ(rc, 128 + SIGTERM);
  ExpectWholeRows(Slurp(Path("p.csv")), /*may_be_empty=*/true);
  std::string out, err;
  ASSERT_EQ(RunCommand(HordeBinary() + " run " + Path("robot.toml") +
                           " --robot critterbot --steps 10 --quiet --resume " + Path("ck"),
                       &out, &err),
            0)
      << err;
}

TEST_F(HordeRunSignal, ALiveRobotIsToldGoodbyeAndTheStateIsSaved) {
  auto robot = FakeRobot::ServeTrack({.steps = 100000000, .timeout_s = 20.0});
  EXPECT_EQ(
      RunAndSignal("run " + Path("track.toml") + " --live " + robot->address() +
                       " --progress 0.05 --checkpoint " + Path("ck") + " --out " + Path("p.csv"),
                   "INT"),
      128 + SIGINT);
  robot->join();
  EXPECT_EQ(robot->error(), "");
  EXPECT_TRUE(robot->got_bye());
  const std::string err = Slurp(Path("err.txt"));
  EXPECT_NE(err.find("stopped by SIGINT after "), std::string::npos) << err;
  ExpectWholeRows(Slurp(Path("p.csv")));
  EXPECT_TRUE(std::filesystem::exists(Path("ck/horde.ckpt")));
}

TEST_F(HordeRunSignal, AFileSizeLimitFailsTheRunNamingTheFileAndKeepsTheCheckpoint) {
  std::string out, err;
  const std::string run = HordeBinary() + " run " + Path("robot.toml") +
                          " --robot critterbot --quiet --checkpoint " + Path("ck");
  ASSERT_EQ(RunCommand(run + " --steps 200", &out, &err), 0) << err;
  const std::string before = Slurp(Path("ck/horde.ckpt"));
  ASSERT_GT(before.size(), 8192u);
  // 4 KiB: less than the checkpoint, more than nothing. Without SIGXFSZ
  // ignored the process would die of it, saying nothing.
  const int rc = RunCommand("sh -c 'ulimit -f 4; " + run + " --resume " + Path("ck") +
                                " --steps 300 --out " + Path("p.csv") + "'",
                            &out, &err);
  EXPECT_NE(rc, 0);
  EXPECT_LT(rc, 128) << "killed by a signal: " << err;
  EXPECT_NE(err.find(Path("p.csv") + ": cannot write: File too large"), std::string::npos) << err;
  EXPECT_EQ(Slurp(Path("ck/horde.ckpt")), before);  // the atomic write left it alone
  for (const auto& e : std::filesystem::directory_iterator(Path("ck")))
    EXPECT_EQ(e.path().filename(), "horde.ckpt");  // no temporary left
}

TEST_F(HordeRunSignal, AnOutputThatCannotBeOpenedIsNamedWithTheReason) {
  // /proc refuses new files even to root (a read-only folder would not).
  std::string out, err;
  const int rc = RunCommand(HordeBinary() + " run " + Path("robot.toml") +
                                " --robot critterbot --steps 10 --quiet --out /proc/horde-p.csv",
                            &out, &err);
  EXPECT_NE(rc, 0);
  EXPECT_NE(err.find("/proc/horde-p.csv: cannot open for writing: "), std::string::npos) << err;
}

}  // namespace
}  // namespace horde
