// `horde run` on a simulated robot, `--record` and its replay, the default
// run's report, and `horde robots`, each run as a process.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "support/test_util.h"

namespace horde {
namespace {

using testing::HordeBinary;
using testing::RunCommand;

// A small horde on the Critterbot's "drive" actions at 100 ms: an on-policy
// TD demon, an off-policy GTD demon and a GQ action-value demon.
constexpr const char* kHorde = R"(
[clock]
step = 0.1
[actions]
names = ["forward", "reverse", "rest"]
[[signal]]
name = "ir0"
[[signal]]
name = "wheel0_velocity"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "ir0", min = 0, max = 256, tiles = 8 },
            { signal = "wheel0_velocity", min = -30, max = 30, tiles = 8 }]
  tilings = 4
  layout = "independent"
  [[feature_set.component]]
  type = "bias"
[[policy]]
name = "drive"
  [policy.weights]
  forward = "ir0 < 150 ? 3 : 0.5"
  reverse = "ir0 < 150 ? 0.5 : 3"
  rest = 1
[[policy]]
name = "forward"
action = "forward"
[behaviour]
policy = "drive"
[[demon]]
name = "ir_next"
policy = "drive"
features = "f"
cumulant = "ir0"
gamma = 0.8
lambda = 0.9
learner = { algorithm = "td", alpha = 0.02 }
[[demon]]
name = "ir_if_forward"
policy = "forward"
features = "f"
cumulant = "ir0"
gamma = 0.8
lambda = 0.3
learner = { algorithm = "gtd", alpha = 0.02, alpha_h = 0.002 }
[[demon]]
name = "time_to_obstacle"
policy = "forward"
features = "f"
values = "action"
cumulant = 1
gamma = "ir0 <= 200"
lambda = 0.4
learner = { algorithm = "gq", alpha = 0.1, alpha_h = 0.0001 }
)";

class HordeRunRobot : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("horde_runrobot_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    std::ofstream(Path("h.toml")) << kHorde;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& n) const { return (dir_ / n).string(); }
  int Run(const std::string& args, std::string* out, std::string* err) {
    return RunCommand(HordeBinary() + " " + args, out, err);
  }
  static std::string Slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::filesystem::path dir_;
};

TEST_F(HordeRunRobot, ARecordedRunReplaysBitForBit) {
  std::string out, err;
  ASSERT_EQ(
      Run("run " + Path("h.toml") + " --robot critterbot --steps 400 --seed 9 --record " +
              Path("run.csv") + " --out " + Path("live.csv") + " --checkpoint " + Path("ck_live"),
          &out, &err),
      0)
      << err;
  ASSERT_TRUE(std::filesystem::exists(Path("run.json")));
  const auto side = nlohmann::json::parse(Slurp(Path("run.json")));
  EXPECT_EQ(side["robot"], "critterbot");
  EXPECT_EQ(side["rows"], 400);
  EXPECT_EQ(side["seed"], 9);
  EXPECT_EQ(side["actions"], nlohmann::json({"forward", "reverse", "rest"}));
  ASSERT_EQ(Run("run " + Path("h.toml") + " --log " + Path("run.csv") + " --out " +
                    Path("replay.csv") + " --checkpoint " + Path("ck_replay"),
                &out, &err),
            0)
      << err;
  const std::string live = Slurp(Path("live.csv")), replay = Slurp(Path("replay.csv"));
  EXPECT_GT(live.size(), 1000u);
  EXPECT_EQ(live, replay);
  EXPECT_EQ(Slurp(Path("live.csv.returns.csv")), Slurp(Path("replay.csv.returns.csv")));
  // The learned state, too (the checkpoints differ only in nothing).
  EXPECT_EQ(Slurp(Path("ck_live/horde.ckpt")), Slurp(Path("ck_replay/horde.ckpt")));
  // A sidecar whose time step is not the horde's: a warning, and the same learning.
  auto j = side;
  j["time_step"] = 0.5;
  std::ofstream(Path("run.json")) << j.dump();
  ASSERT_EQ(
      Run("run " + Path("h.toml") + " --log " + Path("run.csv") + " --out " + Path("replay2.csv"),
          &out, &err),
      0)
      << err;
  EXPECT_NE(err.find("steps every 0.5 s but"), std::string::npos) << err;
  EXPECT_EQ(Slurp(Path("replay2.csv")), live);
}

TEST_F(HordeRunRobot, TheSameSeedGivesTheSameRunAndAnotherSeedAnother) {
  std::string out, err;
  for (const char* name : {"a", "b"})
    ASSERT_EQ(Run("run " + Path("h.toml") + " --robot critterbot --steps 200 --seed 4 --out " +
                      Path(std::string(name) + ".csv"),
                  &out, &err),
              0)
        << err;
  ASSERT_EQ(Run("run " + Path("h.toml") + " --robot critterbot --steps 200 --seed 5 --out " +
                    Path("c.csv"),
                &out, &err),
            0)
      << err;
  EXPECT_EQ(Slurp(Path("a.csv")), Slurp(Path("b.csv")));
  EXPECT_NE(Slurp(Path("a.csv")), Slurp(Path("c.csv")));
  // The robot's own event counters are reported.
  EXPECT_NE(out.find("critterbot: physics_resets 0"), std::string::npos) << out;
}

TEST_F(HordeRunRobot, BadRobotOptionsAreNamed) {
  std::string out, err;
  EXPECT_EQ(Run("run " + Path("h.toml") + " --robot wall-e --steps 10", &out, &err), 2);
  EXPECT_NE(err.find("no robot \"wall-e\""), std::string::npos) << err;
  EXPECT_EQ(Run("run " + Path("h.toml") + " --robot critterbot", &out, &err), 2);
  EXPECT_NE(err.find("--steps"), std::string::npos) << err;
  EXPECT_EQ(
      Run("run " + Path("h.toml") + " --robot critterbot --steps 10 --set floor=ice", &out, &err),
      2);
  EXPECT_NE(err.find("floor"), std::string::npos) << err;
  EXPECT_EQ(Run("run " + Path("h.toml") + " --robot critterbot --steps 10 --set floor", &out, &err),
            2);
  EXPECT_NE(err.find("NAME=VALUE"), std::string::npos) << err;
  // Actions no action set has; a time step the robot does not take.
  std::string h = kHorde;
  h.replace(h.find("\"rest\"]"), 7, "\"fly\"]");
  h.replace(h.find("rest = 1"), 8, "fly = 1");
  std::ofstream(Path("fly.toml")) << h;
  EXPECT_EQ(Run("run " + Path("fly.toml") + " --robot critterbot --steps 10", &out, &err), 2);
  EXPECT_NE(err.find("are not all in one action set"), std::string::npos) << err;
  h = kHorde;
  std::ofstream(Path("slow.toml")) << h.replace(h.find("step = 0.1"), 10, "step = 0.2");
  EXPECT_EQ(Run("run " + Path("slow.toml") + " --robot critterbot --steps 10", &out, &err), 2);
  EXPECT_NE(err.find("0.2"), std::string::npos) << err;
  // A horde file without a source.
  EXPECT_EQ(Run("run " + Path("h.toml"), &out, &err), 2);
  EXPECT_NE(err.find("--robot"), std::string::npos) << err;
  EXPECT_EQ(Run("run " + Path("h.toml") + " --robot critterbot --log x.csv --steps 3", &out, &err),
            2);
}

TEST_F(HordeRunRobot, AnOutputThatIsTheLogIsRefusedAndTheLogKept) {
  std::string out, err;
  ASSERT_EQ(
      Run("run " + Path("h.toml") + " --robot critterbot --steps 50 --record " + Path("run.csv"),
          &out, &err),
      0)
      << err;
  const std::string before = Slurp(Path("run.csv"));
  for (const char* flag : {"--record", "--out", "--returns"}) {
    EXPECT_EQ(Run("run " + Path("h.toml") + " --log " + Path("run.csv") + " " + std::string(flag) +
                      " " + Path("run.csv"),
                  &out, &err),
              2)
        << flag;
    EXPECT_NE(err.find("is both an output and the log"), std::string::npos) << err;
  }
  // Recording to run.tsv would overwrite the log's sidecar run.json.
  EXPECT_EQ(
      Run("run " + Path("h.toml") + " --log " + Path("run.csv") + " --record " + Path("run.tsv"),
          &out, &err),
      2);
  EXPECT_EQ(Slurp(Path("run.csv")), before);
}

TEST_F(HordeRunRobot, AResumedSimulationLearnsNothingAcrossTheRestart) {
  std::string out, err;
  ASSERT_EQ(
      Run("run " + Path("h.toml") + " --robot critterbot --steps 100 --checkpoint " + Path("ck"),
          &out, &err),
      0)
      << err;
  EXPECT_NE(out.find("99 transitions learned"), std::string::npos) << out;
  ASSERT_EQ(Run("run " + Path("h.toml") + " --robot critterbot --steps 100 --resume " + Path("ck") +
                    " --checkpoint " + Path("ck"),
                &out, &err),
            0)
      << err;
  EXPECT_NE(out.find("200 rows (100 learned from this run), 198 transitions learned"),
            std::string::npos)
      << out;
}

TEST_F(HordeRunRobot, TheDefaultRunWritesAReportWithPlots) {
  std::string out, err;
  // The main job, shortened: the built-in horde of more than 1,000 demons.
  ASSERT_EQ(Run("run --steps 300 --quiet --report " + Path("rep"), &out, &err), 0) << err;
  const std::string md = Slurp(Path("rep/report.md"));
  EXPECT_NE(md.find("1099"), std::string::npos) << md.substr(0, 600);
  EXPECT_NE(md.find("time_to_obstacle"), std::string::npos);
  EXPECT_NE(md.find("![Prediction against the actual return](predictions.png)"), std::string::npos)
      << md.substr(0, 1500) << "\n"
      << err;
  for (const char* png : {"predictions.png", "group_errors.png", "final_errors.png"})
    EXPECT_GT(std::filesystem::file_size(Path(std::string("rep/") + png)), 1000u) << png;
  // Every demon's error, one row each.
  std::ifstream demons(Path("rep/demons.csv"));
  std::size_t rows = 0;
  for (std::string line; std::getline(demons, line);) ++rows;
  EXPECT_EQ(rows, 1 + 1099u);
  const auto run = nlohmann::json::parse(Slurp(Path("rep/run.json")));
  EXPECT_EQ(run["steps"], 300);
  EXPECT_EQ(run["robot"], "critterbot");
}

TEST_F(HordeRunRobot, RobotsListsEveryRobotWithItsSensorsAndActions) {
  std::string out, err;
  ASSERT_EQ(Run("robots", &out, &err), 0) << err;
  for (const char* r : {"critterbot", "kobuki", "dynamixel", "lego"})
    EXPECT_NE(out.find(r), std::string::npos) << out;
  ASSERT_EQ(Run("robots critterbot --json", &out, &err), 0) << err;
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(j["name"], "critterbot");
  EXPECT_EQ(j["sensors"].size(), 33u);
  EXPECT_EQ(j["sensors"][0]["name"], "ir0");
  ASSERT_EQ(Run("robots critterbot", &out, &err), 0) << err;
  EXPECT_NE(out.find("wheels27"), std::string::npos) << out;
  EXPECT_NE(out.find("floor"), std::string::npos) << out;
  EXPECT_EQ(Run("robots r2d2", &out, &err), 2);
  EXPECT_NE(err.find("the robots: critterbot, kobuki, dynamixel, lego"), std::string::npos) << err;
  ASSERT_EQ(
      Run("robots dynamixel --picture " + Path("d.ppm") + " --width 64 --height 48", &out, &err), 0)
      << err;
  EXPECT_EQ(std::filesystem::file_size(Path("d.ppm")), 64u * 48 * 3 + 13);
}

// The CLI's evaluations reach the report: rollouts judge every demon (the
// verdict and demons.csv say so, evaluation.csv holds a row per demon and
// state), and excursions get their own section, counting the samples of
// excursions.csv.
TEST_F(HordeRunRobot, RolloutsAndExcursionsReachTheReport) {
  std::string out, err;
  ASSERT_EQ(
      Run("run " + Path("h.toml") + " --robot critterbot --steps 600 --evaluate 50 --report " +
              Path("rep") + " --quiet",
          &out, &err),
      0)
      << err;
  EXPECT_NE(err.find("3 demons: 3 evaluated by rollout (12 evaluation states)"), std::string::npos)
      << err;
  const std::string eval = Slurp(Path("rep/evaluation.csv"));
  EXPECT_EQ(std::count(eval.begin(), eval.end(), '\n'), 1 + 3 * 12);
  EXPECT_NE(Slurp(Path("rep/demons.csv")).find(",rollout_final_nrmse,rollout_floor,"),
            std::string::npos);
  // The plotted demons' predictions against their rollout returns.
  EXPECT_NE(Slurp(Path("rep/report.md"))
                .find("## Prediction against the rollout return at each evaluation state"),
            std::string::npos);
  EXPECT_NE(Slurp(Path("rep/plots.json")).find("rollout_predictions.png"), std::string::npos);

  ASSERT_EQ(Run("run " + Path("h.toml") +
                    " --robot critterbot --steps 2000 --evaluate 0 --excursions forward "
                    "--excursion-probability 0.02 --recovery 10:20 --report " +
                    Path("exc") + " --quiet",
                &out, &err),
            0)
      << err;
  const std::string md = Slurp(Path("exc/report.md"));
  ASSERT_NE(md.find("## Excursions"), std::string::npos) << md;
  EXPECT_EQ(md.find("## Rollout evaluation"), std::string::npos);
  const std::string samples = Slurp(Path("exc/excursions.csv"));
  std::size_t tto = 0, pos = 0;
  while ((pos = samples.find("\ntime_to_obstacle,", pos)) != std::string::npos) ++tto, ++pos;
  ASSERT_GT(tto, 5u);
  EXPECT_NE(md.find("| time_to_obstacle | " + std::to_string(tto) + " |"), std::string::npos) << md;
}

}  // namespace
}  // namespace horde
