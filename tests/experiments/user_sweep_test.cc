// User sweeps: a [sweep] table over any horde file and source. Each cell's
// metric in results.csv is checked against a direct run of the Runner with
// the same parameters and seed, computed here on its own (counted online
// returns, rollouts, a log), and the runner's resume and thread-independence
// and the parser's messages are checked.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/experiments/sweep.h"
#include "horde/questions/horde_file.h"
#include "horde/run/evaluation.h"
#include "horde/run/observers.h"
#include "horde/run/runner.h"
#include "horde/run/sources.h"

namespace horde {
namespace {

namespace fs = std::filesystem;

// Two sensors at two timescales: ir0_in_2, ir0_in_5, light0_in_2, light0_in_5.
constexpr const char* kHorde = R"(
[clock]
step = 0.1
[actions]
names = ["forward", "reverse", "left", "right", "stop"]
[[signal]]
name = "ir0"
missing = "hold"
[[signal]]
name = "light0"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [
    { signal = "ir0", min = 0, max = 256, tiles = 8 },
    { signal = "light0", min = 0, max = 1024, tiles = 8 },
  ]
  tilings = 4
  layout = "independent"
  [[feature_set.component]]
  type = "bias"
[[policy]]
name = "wander"
uniform = true
[behaviour]
policy = "wander"
[[generate]]
each = { s = "@sensors", T = [2, 5] }
  [generate.demon]
  name = "{s}_in_{T}"
  policy = "wander"
  features = "f"
  cumulant = "{s}"
  gamma = "1 - 1/{T}"
  lambda = 0.9
  learner = { algorithm = "td", alpha = 0.01 }
  returns = "on-policy"
)";

constexpr std::uint64_t kSteps = 300;

class UserSweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("user_sweep_") + info->name() + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "hordes");
    write("hordes/tiny.toml", kHorde);
  }
  void TearDown() override { fs::remove_all(dir_); }

  void write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
  }
  std::string read(const fs::path& p) const {
    std::ifstream in(p);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::string sweep_path() const { return (dir_ / "s.toml").string(); }

  Result<SweepSpec> parse(const std::string& text) const {
    write("s.toml", text);
    return parse_user_sweep(text, sweep_path());
  }
  std::string error(const std::string& text) const {
    Result<SweepSpec> r = parse(text);
    EXPECT_FALSE(r.ok()) << text;
    return r.ok() ? std::string() : r.status().message();
  }

  SweepResult run(const SweepSpec& spec, const std::string& out, std::size_t threads) const {
    Result<SweepResult> r = run_sweep(
        spec,
        {.out_dir = (dir_ / out).string(), .threads = threads, .progress = false, .plots = false});
    EXPECT_TRUE(r.ok()) << r.status().message();
    return r.ok() ? r.value() : SweepResult{};
  }

  fs::path dir_;
};

// results.csv as rows of named fields.
std::vector<std::map<std::string, std::string>> ReadCsv(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> header;
  std::getline(in, line);
  for (std::istringstream h(line); std::getline(h, line, ',');) header.push_back(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::map<std::string, std::string> row;
    std::istringstream f(line);
    for (const std::string& name : header) {
      std::string v;
      std::getline(f, v, ',');
      row[name] = v;
    }
    rows.push_back(row);
  }
  return rows;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The judged demons' final NRMSE, computed here from a direct run: every
// demon gets alpha and lambda, the robot and the runner the seed.
struct Direct {
  double alpha = 0.01, lambda = 0.9;
  std::uint64_t seed = 1;
  std::string log = {};  // else the simulated critterbot
  bool rollout = false;  // else counted online returns
  std::uint64_t every = 3;
};

double DirectMetric(const std::string& horde_file, const Direct& d,
                    const std::vector<std::string>& judged) {
  HordeSpec spec = load_horde_file(horde_file).value();
  for (DemonSpec& demon : spec.demons) {
    demon.learner.params.alpha = d.alpha;
    demon.lambda = Expression::constant(d.lambda);
  }
  std::unique_ptr<Horde> horde = Horde::create(spec, {.threads = 1}).value();
  SourceOptions source;
  if (d.log.empty())
    source = {.robot = "critterbot", .seed = d.seed, .steps = kSteps};
  else
    source.log = d.log;
  std::unique_ptr<Stream> stream = open_source(source, horde->spec()).value();
  std::unique_ptr<RolloutEvaluator> eval;
  if (d.rollout)
    eval = RolloutEvaluator::create(*horde, *stream->simulator(),
                                    {.every = d.every, .seed = d.seed, .repeats = 1})
               .value();
  std::unique_ptr<Runner> runner =
      Runner::create(
          *horde, {.steps = d.log.empty() ? kSteps : 0, .seed = d.seed, .state_hook = eval.get()})
          .value();
  ReportCollector collector;
  if (!d.rollout) runner->add_observer(&collector);
  EXPECT_TRUE(runner->run(*stream).ok());
  std::vector<double> values;
  for (std::size_t k = 0; k < spec.demons.size(); ++k) {
    if (std::find(judged.begin(), judged.end(), spec.demons[k].name) == judged.end()) continue;
    double v = 0.0;
    if (d.rollout) {
      // RMSE over the windows ending in the last 10 % of the run, over the
      // deviation of all the demon's evaluation returns.
      const EvaluationCurves& c = eval->curves();
      const std::uint64_t last = c.window_end.back(), from = last - last / 10;
      double n = 0.0, sse = 0.0;
      for (std::size_t w = 0; w < c.window_end.size(); ++w)
        if (c.window_end[w] > from || w + 1 == c.window_end.size()) {
          n += c.n[w * c.n_demons + k];
          sse += c.sse[w * c.n_demons + k];
        }
      v = std::sqrt(sse / n) / c.normaliser(k);
    } else {
      v = collector.groups().final_nrmse(k);
    }
    EXPECT_TRUE(std::isfinite(v)) << spec.demons[k].name;
    values.push_back(v);
  }
  return Median(values);
}

std::string GridSweep(const std::string& source, const std::string& extra) {
  return R"([sweep]
horde = "hordes/tiny.toml"
)" + source +
         R"(
runs = 2
demons = "ir0_in_*"
)" + extra +
         R"(
[[sweep.grid]]
demons = "*_in_*"
alpha = [0.01, 0.03]
lambda = [0, 0.9]
)";
}

std::string RobotSource() { return "robot = \"critterbot\"\nsteps = 300"; }

TEST_F(UserSweepTest, EachCellIsTheMetricOfADirectRunWithCountedReturns) {
  const SweepSpec spec = parse(GridSweep(RobotSource(), "evaluation = \"returns\"")).value();
  const SweepResult r = run(spec, "out", 2);
  EXPECT_EQ(r.cells, 8u);
  EXPECT_EQ(r.computed, 8u);
  const auto rows = ReadCsv(read(dir_ / "out" / "results.csv"));
  ASSERT_EQ(rows.size(), 8u);
  for (const auto& row : rows) {
    Direct d{.alpha = std::stod(row.at("alpha")),
             .lambda = std::stod(row.at("lambda")),
             .seed = 1 + std::stoull(row.at("run"))};
    EXPECT_EQ(std::stod(row.at("nrmse")),
              DirectMetric((dir_ / "hordes/tiny.toml").string(), d, {"ir0_in_2", "ir0_in_5"}))
        << row.at("alpha") << " " << row.at("lambda") << " run " << row.at("run");
    EXPECT_EQ(row.at("step"), "300");
    EXPECT_EQ(row.at("learner"), "tiny");
  }
  // The settings differ: the grid reached the demons.
  EXPECT_NE(rows[0].at("nrmse"), rows[1].at("nrmse"));
  EXPECT_NE(rows[0].at("nrmse"), rows[2].at("nrmse"));
}

TEST_F(UserSweepTest, EachCellIsTheMetricOfADirectRunWithRollouts) {
  const SweepSpec spec = parse(GridSweep(RobotSource(), "every = 3")).value();
  ASSERT_TRUE(spec.user->rollout);
  run(spec, "out", 2);
  const auto rows = ReadCsv(read(dir_ / "out" / "results.csv"));
  ASSERT_EQ(rows.size(), 8u);
  for (const auto& row : rows) {
    Direct d{.alpha = std::stod(row.at("alpha")),
             .lambda = std::stod(row.at("lambda")),
             .seed = 1 + std::stoull(row.at("run")),
             .rollout = true};
    EXPECT_EQ(std::stod(row.at("nrmse")),
              DirectMetric((dir_ / "hordes/tiny.toml").string(), d, {"ir0_in_2", "ir0_in_5"}))
        << row.at("alpha") << " " << row.at("lambda") << " run " << row.at("run");
  }
}

TEST_F(UserSweepTest, RolloutsEveryHundredthOfTheRunByDefault) {
  EXPECT_EQ(parse(GridSweep(RobotSource(), "")).value().user->every, 3u);
  EXPECT_EQ(parse(GridSweep("robot = \"critterbot\"\nsteps = 50", "")).value().user->every, 1u);
}

TEST_F(UserSweepTest, ARerunSkipsEveryCellAndAnyThreadCountGivesTheSameResults) {
  const SweepSpec spec = parse(GridSweep(RobotSource(), "evaluation = \"returns\"")).value();
  run(spec, "a", 3);
  const std::string first = read(dir_ / "a" / "results.csv");
  const SweepResult again = run(spec, "a", 3);
  EXPECT_EQ(again.computed, 0u);
  EXPECT_EQ(again.reused, 8u);
  EXPECT_EQ(read(dir_ / "a" / "results.csv"), first);
  run(spec, "b", 1);
  EXPECT_EQ(read(dir_ / "b" / "results.csv"), first);
  // A changed horde file names other cells: nothing stale is reused.
  write("hordes/tiny.toml", std::string(kHorde) + "\n# changed\n");
  const SweepSpec changed = parse(GridSweep(RobotSource(), "evaluation = \"returns\"")).value();
  EXPECT_EQ(run(changed, "a", 3).computed, 8u);
}

TEST_F(UserSweepTest, ALogSourceIsJudgedByCountedReturns) {
  // Record a log of the simulated robot, then sweep over it.
  {
    std::unique_ptr<Horde> h =
        Horde::create(load_horde_file((dir_ / "hordes/tiny.toml").string()).value()).value();
    std::unique_ptr<Stream> s =
        open_source({.robot = "critterbot", .seed = 4, .steps = kSteps}, h->spec()).value();
    std::unique_ptr<Runner> runner =
        Runner::create(*h, {.steps = kSteps, .seed = 4, .record = (dir_ / "run.csv").string()})
            .value();
    ASSERT_TRUE(runner->run(*s).ok());
  }
  const std::string text = R"([sweep]
horde = "hordes/tiny.toml"
log = "run.csv"
demons = "light0_in_5"
[[sweep.grid]]
demons = "*"
alpha = [0.003, 0.03]
)";
  const SweepSpec spec = parse(text).value();
  EXPECT_FALSE(spec.user->rollout);
  run(spec, "out", 2);
  const auto rows = ReadCsv(read(dir_ / "out" / "results.csv"));
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& row : rows) {
    Direct d{.alpha = std::stod(row.at("alpha")), .log = (dir_ / "run.csv").string()};
    EXPECT_EQ(std::stod(row.at("nrmse")),
              DirectMetric((dir_ / "hordes/tiny.toml").string(), d, {"light0_in_5"}));
  }
  EXPECT_NE(rows[0].at("nrmse"), rows[1].at("nrmse"));
  // Rollouts need a simulator.
  std::string rollout = text;
  rollout.insert(rollout.find("demons"), "evaluation = \"rollout\"\n");
  EXPECT_NE(error(rollout).find("s.toml:4:14: evaluation = \"rollout\": rollouts need a "
                                "simulated robot"),
            std::string::npos)
      << error(rollout);
}

TEST_F(UserSweepTest, ErrorsNameTheFileTheKeyAndWhatWasExpected) {
  auto expect = [&](const std::string& text, std::vector<std::string> parts) {
    const std::string m = error(text);
    EXPECT_EQ(m.rfind(sweep_path() + ":", 0), 0u) << m;
    for (const std::string& p : parts) EXPECT_NE(m.find(p), std::string::npos) << p << " in " << m;
  };
  const std::string head =
      "[sweep]\nhorde = \"hordes/tiny.toml\"\nrobot = \"critterbot\"\n"
      "steps = 300\n";
  expect(head + "demons = \"ir9_*\"\n[[sweep.grid]]\ndemons = \"*\"\nalpha = [0.1]\n",
         {":5:", "demons = \"ir9_*\"", "no demon", "\"ir0_in_2\""});
  expect(head + "demons = \"*\"\n[[sweep.grid]]\ndemons = \"ir9*\"\nalpha = [0.1]\n",
         {":7:", "demons = \"ir9*\"", "no demon"});
  expect(head + "demons = \"*\"\n[[sweep.grid]]\ndemons = \"*\"\nalpah = [0.1]\n",
         {":8:", "unknown key \"alpah\"", "alpha"});
  expect(head + "demons = \"*\"\n[[sweep.grid]]\ndemons = \"*\"\nbeta = [0.1]\n",
         {":8:", "beta", "td does not read beta", "it takes alpha, lambda"});
  expect(head + "demons = \"*\"\n[[sweep.grid]]\ndemons = \"*\"\nalpha = [0.1, -1]\n",
         {":8:", "alpha = -1"});
  expect(head + "demons = \"*\"\n[[sweep.grid]]\ndemons = \"*\"\nlambda = [1.5]\n",
         {"lambda = 1.5", "[0, 1]"});
  expect(head +
             "demons = \"*\"\nmetric = \"greedy_score\"\n[[sweep.grid]]\ndemons = \"*\"\n"
             "alpha = [0.1]\n",
         {"demons = \"*\"", "not a control demon"});
  expect(
      head + "demons = \"*\"\nmetric = \"msre\"\n[[sweep.grid]]\ndemons = \"*\"\nalpha = [0.1]\n",
      {"metric = \"msre\"", "\"nrmse\" or \"greedy_score\""});
  expect(head + "demons = \"*\"\nrun = 3\n[[sweep.grid]]\ndemons = \"*\"\nalpha = [0.1]\n",
         {":6:", "unknown key \"run\" in [sweep]", "runs"});
  expect(
      "[sweep]\nhorde = \"hordes/tiny.toml\"\nlog = \"nope.csv\"\ndemons = \"*\"\n"
      "[[sweep.grid]]\ndemons = \"*\"\nalpha = [0.1]\n",
      {":3:", "log = \"nope.csv\"", "no such log"});
  expect("[sweep]\nhorde = \"hordes/none.toml\"\nrobot = \"critterbot\"\nsteps = 3\n",
         {":2:", "horde = \"hordes/none.toml\"", "no such horde file"});
  expect(head + "demons = \"*\"\n", {"no [[sweep.grid]]"});
  expect(head +
             "demons = \"*\"\n[[sweep.grid]]\ndemons = \"*\"\nalpha = [0.1]\n"
             "[[sweep.grid]]\ndemons = \"ir0_*\"\nalpha = [0.2]\n",
         {"alpha: already an axis", "name = "});
  expect(head +
             "demons = \"*\"\n[[sweep.grid]]\ndemons = \"*\"\nalpha = [0.1]\n"
             "[[sweep.grid]]\nname = \"ir\"\ndemons = \"ir0_*\"\nalpha = [0.2]\n",
         {"demon \"ir0_in_2\" already takes it"});
}

TEST_F(UserSweepTest, NamedEntriesGiveSeparateAxes) {
  const SweepSpec s = parse(R"([sweep]
horde = "hordes/tiny.toml"
robot = "critterbot"
steps = 300
demons = "ir0_in_*"
x = "fast.alpha"
[[sweep.grid]]
name = "fast"
demons = "*_in_2"
alpha = { powers_of_two = [-6, -4] }
[[sweep.grid]]
name = "slow"
demons = "*_in_5"
alpha = [0.01]
)")
                          .value();
  ASSERT_EQ(s.user->axes.size(), 2u);
  EXPECT_EQ(s.user->axes[0].name, "fast.alpha");
  EXPECT_EQ(s.user->axes[0].values, (std::vector<double>{1.0 / 64, 1.0 / 32, 1.0 / 16}));
  EXPECT_EQ(s.user->axes[0].selected, (std::vector<std::size_t>{0, 2}));
  EXPECT_EQ(s.user->axes[1].selected, (std::vector<std::size_t>{1, 3}));
  EXPECT_EQ(s.cells().size(), 3u);
  EXPECT_EQ(s.user->x, "fast.alpha");
}

// One control demon on the simulated Critterbot, short-sighted (gamma 0.5)
// so that its greedy rollouts are short.
constexpr const char* kControlHorde = R"(
[clock]
step = 0.1
[actions]
names = ["forward", "reverse", "left", "right", "stop"]
[[signal]]
name = "ir0"
missing = "hold"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "ir0", min = 0, max = 256, tiles = 8 }]
  tilings = 4
  [[feature_set.component]]
  type = "bias"
[[policy]]
name = "wander"
uniform = true
[behaviour]
policy = "wander"
[[control]]
name = "max_ir0"
features = "f"
cumulant = "ir0 / 256"
gamma = 0.5
lambda = 0.4
learner = { algorithm = "greedy-gq", alpha = 0.1, alpha_h = 0.001 }
)";

TEST_F(UserSweepTest, AGreedyScoreIsTheEvaluatorsWithEtaTimesAlpha) {
  write("hordes/control.toml", kControlHorde);
  const SweepSpec spec = parse(R"([sweep]
horde = "hordes/control.toml"
robot = "critterbot"
steps = 200
metric = "greedy_score"
demons = "max_*"
every = 10
[[sweep.grid]]
demons = "max_ir0"
alpha = [0.02, 0.2]
eta = [0.5]
)")
                             .value();
  const SweepResult r = run(spec, "out", 2);
  ASSERT_EQ(r.best.size(), 1u);
  const auto rows = ReadCsv(read(dir_ / "out" / "results.csv"));
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& row : rows) {
    HordeSpec h = load_horde_file((dir_ / "hordes/control.toml").string()).value();
    h.demons[0].learner.params.alpha = std::stod(row.at("alpha"));
    h.demons[0].learner.params.alpha_h = 0.5 * std::stod(row.at("alpha"));
    std::unique_ptr<Horde> horde = Horde::create(h, {.threads = 1}).value();
    std::unique_ptr<Stream> stream =
        open_source({.robot = "critterbot", .seed = 1, .steps = 200}, horde->spec()).value();
    std::unique_ptr<RolloutEvaluator> eval =
        RolloutEvaluator::create(*horde, *stream->simulator(),
                                 {.every = 10, .seed = 1, .repeats = 1})
            .value();
    std::unique_ptr<Runner> runner =
        Runner::create(*horde, {.steps = 200, .seed = 1, .state_hook = eval.get()}).value();
    ASSERT_TRUE(runner->run(*stream).ok());
    ASSERT_TRUE(std::isfinite(eval->greedy_score(0)));
    EXPECT_EQ(std::stod(row.at("greedy_score")), eval->greedy_score(0)) << row.at("alpha");
  }
  // Higher is better: the best setting has the larger score.
  const double a = std::stod(rows[0].at("greedy_score")), b = std::stod(rows[1].at("greedy_score"));
  EXPECT_EQ(r.settings[r.best[0].setting].asymptotic, std::max(a, b));
}

TEST(GlobMatch, StarsAndQuestionMarks) {
  EXPECT_TRUE(glob_match("ir0_in_*", "ir0_in_10"));
  EXPECT_TRUE(glob_match("*_in_*", "light0_in_2"));
  EXPECT_TRUE(glob_match("*", ""));
  EXPECT_TRUE(glob_match("ir?_in_2", "ir1_in_2"));
  EXPECT_TRUE(glob_match("a*b*c", "aXbYbZc"));
  EXPECT_FALSE(glob_match("ir0_in_*", "ir1_in_2"));
  EXPECT_FALSE(glob_match("ir?_in_2", "ir10_in_2"));
  EXPECT_FALSE(glob_match("a*b", "abc"));
  EXPECT_FALSE(glob_match("", "a"));
}

}  // namespace
}  // namespace horde
