// `horde sweep`, run as a process: the task list, and a bad sweep file's
// exit code and file:line:column message. (The runner itself is tested with
// a toy task in tests/experiments/sweep_test.cc.)
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli/cli_test_util.h"

namespace horde {
namespace {

using testing::RunHorde;
using testing::TempDir;

TEST(SweepCli, ListTasksListsTheThesisTasks) {
  const testing::CommandResult r = RunHorde("sweep --list-tasks");
  EXPECT_EQ(r.rc, 0) << r.err;
  for (const char* task : {"thesis-dynamixel", "thesis-collision", "thesis-time-to-align"})
    EXPECT_NE(r.out.find(task), std::string::npos) << task << "\n" << r.out;
}

TEST(SweepCli, BadSweepFileExitsTwoWithItsPosition) {
  TempDir dir;
  const std::string file = dir.Write("bad.toml", R"(task = "thesis-dynamixel"
runs = 2
[[learner]]
algorithm = "td"
beta = [0.5]
)");
  const testing::CommandResult r =
      RunHorde("sweep " + file + " --out " + (dir.path() / "out").string() + " --quiet");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("horde sweep: " + file + ":5:1: td does not read parameter \"beta\""),
            std::string::npos)
      << r.err;
}

TEST(SweepCli, UnknownTaskIsReportedAtItsPosition) {
  TempDir dir;
  const std::string file = dir.Write("task.toml",
                                     "runs = 1\ntask = \"nope\"\n[[learner]]\n"
                                     "algorithm = \"td\"\nalpha = [0.1]\n");
  const testing::CommandResult r = RunHorde("sweep " + file + " --quiet");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find(file + ":2:8: unknown sweep task \"nope\": expected one of "
                              "thesis-dynamixel"),
            std::string::npos)
      << r.err;
}

TEST(SweepCli, MissingFileAndMissingArgumentAreUsageErrors) {
  EXPECT_EQ(RunHorde("sweep /nonexistent/sweep.toml").rc, 2);
  const testing::CommandResult r = RunHorde("sweep");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--list-tasks"), std::string::npos) << r.err;
}

TEST(SweepCli, QuickShippedSweepRunsByItsNameWithOrWithoutToml) {
  TempDir dir;
  const std::string out = (dir.path() / "out").string();
  testing::CommandResult r =
      RunHorde("sweep thesis-dynamixel-quick --quick --runs 1 --no-plots --quiet --out " + out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(out + "/results.csv"));
  EXPECT_TRUE(std::filesystem::exists(out + "/best.csv"));
  // The same name with ".toml" is the same sweep: every cell is found on disk.
  r = RunHorde("sweep thesis-dynamixel-quick.toml --quick --runs 1 --no-plots --quiet --out " +
               out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(RunHorde("sweep no-such-sweep --quiet").rc, 2);
}

// A user sweep of a shipped horde (found by its base name), run twice: the
// second call reuses every cell and prints the same best setting.
TEST(SweepCli, UserSweepRunsAndResumes) {
  TempDir dir;
  const std::string file = dir.Write("nex.toml", R"([sweep]
horde = "nexting.toml"
robot = "critterbot"
steps = 200
evaluation = "returns"
demons = "ir0_in_*"
[[sweep.grid]]
demons = "*"
alpha = [0.001, 0.01]
)");
  const std::string out = (dir.path() / "out").string();
  testing::CommandResult r = RunHorde("sweep " + file + " --no-plots --quiet --out " + out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("2 cells (2 computed, 0 reused)"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(out + "/sensitivity.csv"));
  const std::string best = r.out.substr(r.out.find("best setting"));
  r = RunHorde("sweep " + file + " --no-plots --quiet --out " + out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("2 cells (0 computed, 2 reused)"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.substr(r.out.find("best setting")), best);
}

TEST(SweepCli, BadUserSweepKeyExitsTwoNamingFileAndKey) {
  TempDir dir;
  const std::string file = dir.Write("bad.toml", R"([sweep]
horde = "nexting.toml"
robot = "critterbot"
steps = 200
demons = "ir0_in_*"
[[sweep.grid]]
demons = "*"
zeta = [0.5]
)");
  const testing::CommandResult r = RunHorde("sweep " + file + " --quiet");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("horde sweep: " + file +
                       ":8:1: zeta: demon \"ir0_in_1\" (demons = \"*\") cannot take it"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace horde
