// `horde run` and `horde check` end to end: a horde file and a sensorimotor
// log written by the test, the command run as a process, its files read back.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/features/feature_set.h"
#include "horde/questions/horde_file.h"
#include "horde/streams/sensorimotor_log.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::HordeBinary;
using testing::RunCommand;

// One TD(lambda) and one off-policy GTD(lambda) demon over two tile-coded
// sensors; a third demon reads the first's prediction.
constexpr const char* kHorde = R"(
[clock]
step = 0.1
[actions]
names = ["left", "right"]
[engine]
precision = "double"

[[signal]]
name = "a"
[[signal]]
name = "c"
missing = "hold"

[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "a", min = 0, max = 1, tiles = 4 }, { signal = "c", min = 0, max = 1, tiles = 4 }]
  tilings = 4
  layout = "independent"
  [[feature_set.component]]
  type = "bias"

[[policy]]
name = "random"
probabilities = { left = 0.5, right = 0.5 }
[[policy]]
name = "go_left"
action = "left"
[behaviour]
policy = "random"

[[demon]]
name = "td_a"
policy = "random"
features = "f"
cumulant = "a"
gamma = 0.9
lambda = 0.8
learner = { algorithm = "td", alpha = 0.05 }

[[demon]]
name = "gtd_c"
policy = "go_left"
features = "f"
cumulant = "c"
gamma = 0.8
lambda = 0.5
learner = { algorithm = "gtd", alpha = 0.05, alpha_h = 0.005 }

[[demon]]
name = "twice_td_a"
policy = "random"
features = "f"
cumulant = "2 * td_a"
gamma = 0.5
learner = { algorithm = "td", alpha = 0.05 }
)";

class HordeRunCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("horde_run_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    std::ofstream(Path("h.toml")) << kHorde;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& n) const { return (dir_ / n).string(); }

  // A log of `rows` steps: sensors a, b random walks; actions uniform.
  void WriteLog(const std::string& name, std::size_t rows, bool with_missing = false) {
    auto w = SensorimotorLogWriter::create(Path(name), {"a", "c", "extra"},
                                           {.action_names = {"left", "right"}});
    ASSERT_TRUE(w.ok()) << w.status().message();
    std::mt19937 rng(3);
    std::normal_distribution<double> step(0.0, 0.1);
    double a = 0.5, b = 0.5;
    std::vector<double> sensors(3);
    for (std::size_t t = 0; t < rows; ++t) {
      a = std::clamp(a + step(rng), 0.0, 1.0);
      b = std::clamp(b + step(rng), 0.0, 1.0);
      sensors = {a, b, 7.0};
      if (with_missing && t % 50 == 7) sensors[1] = std::nan("");
      SensorimotorRow row{.time = 0.1 * static_cast<double>(t + 1),
                          .action = static_cast<std::size_t>(rng() % 2),
                          .b = 0.5,
                          .sensors = sensors};
      ASSERT_TRUE(w.value().write(row).ok());
    }
    ASSERT_TRUE(w.value().close().ok());
  }

  int Run(const std::string& args, std::string* out, std::string* err) {
    return RunCommand(HordeBinary() + " " + args, out, err);
  }

  static std::string Slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    std::string s(static_cast<std::size_t>(in.tellg()), '\0');
    in.seekg(0);
    in.read(s.data(), static_cast<std::streamsize>(s.size()));
    return s;
  }

  std::filesystem::path dir_;
};

TEST_F(HordeRunCli, CheckPrintsDemonsUnitsAndMemory) {
  std::string out, err;
  ASSERT_EQ(Run("check " + Path("h.toml"), &out, &err), 0) << err;
  EXPECT_NE(out.find("3 demons"), std::string::npos) << out;
  EXPECT_NE(out.find("units"), std::string::npos);
  EXPECT_NE(out.find("stage 1"), std::string::npos) << out;  // twice_td_a reads td_a
  EXPECT_NE(out.find("memory: weights"), std::string::npos);
}

TEST_F(HordeRunCli, WritesPredictionsReturnsAndASummary) {
  WriteLog("log.csv", 400);
  std::string out, err;
  ASSERT_EQ(
      Run("run " + Path("h.toml") + " --log " + Path("log.csv") + " --out " + Path("pred.csv"),
          &out, &err),
      0)
      << err;
  std::ifstream pred(Path("pred.csv"));
  std::string header, line;
  std::getline(pred, header);
  EXPECT_EQ(header, "step,time,td_a,gtd_c,twice_td_a");
  std::size_t rows = 0;
  while (std::getline(pred, line)) ++rows;
  EXPECT_EQ(rows, 400u);
  std::ifstream ret(Path("pred.csv.returns.csv"));
  std::getline(ret, header);
  EXPECT_EQ(header, "demon,step,closed_at,prediction,return,weight");
  std::size_t n_returns = 0;
  while (std::getline(ret, line)) ++n_returns;
  EXPECT_GT(n_returns, 500u);
  EXPECT_NE(out.find("400 rows"), std::string::npos) << out;
  EXPECT_NE(out.find("td_a,"), std::string::npos) << out;
  EXPECT_NE(out.find("behaviour followed the target"), std::string::npos) << out;  // gtd_c
}

TEST_F(HordeRunCli, ResumeGivesTheSameStateAndPredictionsAsOneRun) {
  WriteLog("log.csv", 600);
  std::string out, err;
  const std::string base = "run " + Path("h.toml") + " --log " + Path("log.csv");
  ASSERT_EQ(Run(base + " --out " + Path("full.csv") + " --checkpoint " + Path("full"), &out, &err),
            0)
      << err;
  ASSERT_EQ(Run(base + " --steps 250 --out " + Path("part.csv") + " --checkpoint " + Path("part") +
                    " --every 100",
                &out, &err),
            0)
      << err;
  ASSERT_EQ(Run(base + " --resume " + Path("part") + " --out " + Path("part.csv") +
                    " --checkpoint " + Path("part") + " --threads 2",
                &out, &err),
            0)
      << err;
  EXPECT_EQ(Slurp(Path("full.csv")), Slurp(Path("part.csv")));
  EXPECT_EQ(Slurp(Path("full.csv.returns.csv")), Slurp(Path("part.csv.returns.csv")));
  EXPECT_EQ(Slurp(Path("full/horde.ckpt")), Slurp(Path("part/horde.ckpt")));
}

TEST_F(HordeRunCli, MissingReadingsAreCountedAndHeld) {
  WriteLog("log.csv", 300, /*with_missing=*/true);
  std::string out, err;
  ASSERT_EQ(Run("run " + Path("h.toml") + " --log " + Path("log.csv"), &out, &err), 0) << err;
  EXPECT_NE(out.find("readings held: 6"), std::string::npos) << out;
}

TEST_F(HordeRunCli, BadInputIsNamed) {
  std::string out, err;
  // A log without a sensor the horde reads.
  {
    auto w =
        SensorimotorLogWriter::create(Path("nob.csv"), {"a"}, {.action_names = {"left", "right"}});
    ASSERT_TRUE(w.ok());
    std::vector<double> s = {0.5};
    ASSERT_TRUE(w.value().write({.time = 1, .action = 0, .b = 0.5, .sensors = s}).ok());
    ASSERT_TRUE(w.value().close().ok());
  }
  EXPECT_EQ(Run("run " + Path("h.toml") + " --log " + Path("nob.csv"), &out, &err), 2);
  EXPECT_NE(err.find("no column \"c\""), std::string::npos) << err;
  // A horde file with an error: its position.
  std::ofstream(Path("bad.toml"))
      << "[clock]\nstep = 0.1\n[actions]\nnames = [\"l\"]\n[[demon]]\nname = \"x\"\ngama = 1\n";
  EXPECT_EQ(Run("check " + Path("bad.toml"), &out, &err), 2);
  EXPECT_NE(err.find("bad.toml:7:"), std::string::npos) << err;
  // Unknown demon in --demons; --every without --checkpoint; a missing resume.
  WriteLog("log.csv", 10);
  EXPECT_EQ(
      Run("run " + Path("h.toml") + " --log " + Path("log.csv") + " --demons nope", &out, &err), 2);
  EXPECT_NE(err.find("nope"), std::string::npos) << err;
  EXPECT_EQ(Run("run " + Path("h.toml") + " --log " + Path("log.csv") + " --every 5", &out, &err),
            2);
  EXPECT_EQ(
      Run("run " + Path("h.toml") + " --log " + Path("log.csv") + " --resume " + Path("nowhere"),
          &out, &err),
      2);
  EXPECT_NE(err.find("nowhere"), std::string::npos) << err;
}

// A horde file of one demon learns the same weights as `horde learn` on the
// transition log of the same features, rho, gamma and lambda.
TEST_F(HordeRunCli, OneDemonHordeEqualsHordeLearn) {
  constexpr const char* kOne = R"(
[clock]
step = 0.1
[actions]
names = ["left", "right"]
[engine]
precision = "double"
[[signal]]
name = "a"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "a", min = 0, max = 1, tiles = 5 }]
  tilings = 4
[[policy]]
name = "go_left"
action = "left"
[[demon]]
name = "d"
policy = "go_left"
features = "f"
cumulant = "a"
gamma = 0.9
lambda = 0.7
learner = { algorithm = "gtd", alpha = 0.05, alpha_h = 0.01 }
)";
  auto spec = parse_horde_file(kOne, "one.toml");
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  auto h = Horde::create(spec.value());
  ASSERT_TRUE(h.ok()) << h.status().message();
  auto fs = FeatureSet::create(spec.value().feature_sets[0].config);
  ASSERT_TRUE(fs.ok());
  std::ofstream log(Path("t.jsonl"));
  std::mt19937 rng(5);
  std::normal_distribution<double> step(0.0, 0.1);
  double a = 0.5;
  SparseVector x = fs.value().make_vector(), xp = fs.value().make_vector();
  std::size_t a_prev = 0;
  for (std::size_t t = 0; t < 500; ++t) {
    a = std::clamp(a + step(rng), 0.0, 1.0);
    const std::size_t act = rng() % 2;
    const std::vector<double> obs = {a};
    h.value()->observe(obs);
    h.value()->act(act, 0.5);
    fs.value().compute(obs, &xp);
    if (t > 0) {
      nlohmann::json line;
      line["x"] = std::vector<FeatureIndex>(x.indices().begin(), x.indices().end());
      line["xp"] = std::vector<FeatureIndex>(xp.indices().begin(), xp.indices().end());
      line["r"] = a;
      line["gamma"] = 0.9;
      line["rho"] = a_prev == 0 ? 2.0 : 0.0;
      line["lambda"] = 0.7;
      log << line.dump() << "\n";
    }
    std::swap(x, xp);
    a_prev = act;
  }
  log.close();
  std::string out, err;
  ASSERT_EQ(Run("learn " + Path("t.jsonl") + " --algorithm gtd --alpha 0.05 --alpha-h 0.01 " +
                    "--features " + std::to_string(fs.value().size()),
                &out, &err),
            0)
      << err;
  const nlohmann::json j = nlohmann::json::parse(out);
  const std::vector<double> expected = j["w"].get<std::vector<double>>();
  const std::vector<double> got = h.value()->weights(0);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], expected[i]) << "w" << i;
}

}  // namespace
}  // namespace horde
