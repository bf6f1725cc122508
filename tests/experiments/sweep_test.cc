// Sweep files (parsing, cells, errors) and the sweep runner (results, the
// per-setting summary, the best setting, resume, threads, failures) with a
// toy task whose numbers are a formula of the parameters and the run.
#include "horde/experiments/sweep.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace horde {
namespace {

namespace fs = std::filesystem;

// ---- sweep files ---------------------------------------------------------------------

SweepSpec Parse(const std::string& text) {
  Result<SweepSpec> r = parse_sweep_file(text, "s.toml");
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? r.value() : SweepSpec{};
}

// The message of a file that must not parse.
std::string Error(const std::string& text) {
  Result<SweepSpec> r = parse_sweep_file(text, "s.toml");
  EXPECT_FALSE(r.ok()) << text;
  return r.ok() ? "" : r.status().message();
}

const std::vector<double>& Values(const SweepLearner& l, const std::string& name) {
  for (const auto& [n, v] : l.grid)
    if (n == name) return v;
  static const std::vector<double> kNone;
  ADD_FAILURE() << "no parameter " << name;
  return kNone;
}

TEST(SweepFile, PowersOfTwoWithScaleAndStepGiveExactValues) {
  const SweepSpec s = Parse(R"(
task = "toy"
[grid]
alpha = { scale = 0.0125, powers_of_two = [-2, 1] }
eta = { powers_of_two = [-4, 2], step = 2 }
[[learner]]
algorithm = "gtd"
params = ["alpha", "eta"]
)");
  ASSERT_EQ(s.learners.size(), 1u);
  EXPECT_EQ(Values(s.learners[0], "alpha"),
            (std::vector<double>{0.0125 / 4, 0.0125 / 2, 0.0125, 0.025}));
  EXPECT_EQ(Values(s.learners[0], "eta"), (std::vector<double>{0.0625, 0.25, 1.0, 4.0}));
  EXPECT_EQ(s.runs, 1u);
  EXPECT_EQ(s.seed, 1u);
}

TEST(SweepFile, InlineKeysOverrideTheGridAndFollowParams) {
  const SweepSpec s = Parse(R"(
task = "toy"
runs = 3
seed = 7
facet = "lambda"
[grid]
alpha = [0.1, 0.2]
lambda = [0, 0.5, 1]
[[learner]]
algorithm = "tdc"          # an alias: stored as gtd
params = ["lambda", "alpha"]
lambda = [0, 0.95]
eta = [1]
)");
  ASSERT_EQ(s.learners.size(), 1u);
  const SweepLearner& l = s.learners[0];
  EXPECT_EQ(l.algorithm, "gtd");
  ASSERT_EQ(l.grid.size(), 3u);
  EXPECT_EQ(l.grid[0].first, "lambda");
  EXPECT_EQ(l.grid[0].second, (std::vector<double>{0, 0.95}));
  EXPECT_EQ(l.grid[1].first, "alpha");
  EXPECT_EQ(l.grid[2].first, "eta");
  EXPECT_EQ(s.runs, 3u);
  EXPECT_EQ(s.seed, 7u);
  EXPECT_EQ(s.facet, "lambda");
}

TEST(SweepFile, CellsAreRunMajorCrossProductsInParamOrder) {
  const SweepSpec s = Parse(R"(
task = "toy"
runs = 2
seed = 10
[grid]
alpha = [0.5, 1]
lambda = [0, 0.5, 1]
[[learner]]
algorithm = "td"
params = ["alpha", "lambda"]
[[learner]]
algorithm = "gtd"
params = ["alpha"]
eta = [1, 2]
)");
  const std::vector<SweepCell> cells = s.cells();
  ASSERT_EQ(cells.size(), 2u * (6 + 4));
  EXPECT_EQ(cells[0].id(), "td alpha=0.5 lambda=0 run=0");
  EXPECT_EQ(cells[1].id(), "td alpha=0.5 lambda=0.5 run=0");
  EXPECT_EQ(cells[3].id(), "td alpha=1 lambda=0 run=0");
  EXPECT_EQ(cells[6].id(), "gtd alpha=0.5 eta=1 run=0");
  EXPECT_EQ(cells[9].setting(), "gtd alpha=1 eta=2");
  EXPECT_EQ(cells[10].id(), "td alpha=0.5 lambda=0 run=1");
  EXPECT_EQ(cells[10].seed, 11u);
  EXPECT_EQ(cells[0].seed, 10u);
  EXPECT_EQ(cells[1].param("lambda"), 0.5);
  EXPECT_TRUE(std::isnan(cells[6].param("lambda")));
  EXPECT_EQ(cells[6].param("lambda", 0.9), 0.9);
}

TEST(SweepFile, ToLearnerSpecMapsEtaTimesAlphaToAlphaH) {
  const SweepCell c{.learner = "gtd", .params = {{"alpha", 0.5}, {"eta", 0.25}, {"lambda", 0.9}}};
  const LearnerSpec spec = to_learner_spec(c);
  EXPECT_EQ(spec.algorithm, "gtd");
  EXPECT_EQ(spec.params.alpha, 0.5);
  EXPECT_EQ(spec.params.alpha_h, 0.125);
  const SweepCell e{.learner = "etdb", .params = {{"alpha", 0.1}, {"beta", 0.3}}};
  EXPECT_EQ(to_learner_spec(e).params.beta, 0.3);
  EXPECT_EQ(to_learner_spec(e).params.alpha_h, 0.0);
  const SweepCell h{.learner = "gtd", .params = {{"alpha", 0.1}, {"alpha_h", 0.01}}};
  EXPECT_EQ(to_learner_spec(h).params.alpha_h, 0.01);
}

// Each case: a file, the position its error must name, and what it must say.
struct ErrorCase {
  const char* text;
  const char* where;
  const char* says;
};

TEST(SweepFile, ErrorsNameFileLineColumnAndWhatWasExpected) {
  const ErrorCase cases[] = {
      {"task = \"toy\"\nwhat = 1\n[[learner]]\nalgorithm = \"td\"\n",
       "s.toml:2:1: ", "unknown key \"what\": expected task, runs"},
      {"task = \"toy\"\n[[learner]]\nalgorithm = \"tdx\"\n",
       "s.toml:3:13: ", "unknown algorithm \"tdx\": expected one of td, gtd"},
      {"task = \"toy\"\n[[learner]]\nalgorithm = \"td\"\nbeta = [0.5]\n", "s.toml:4:1: ",
       "td does not read parameter \"beta\": expected one of the parameters it reads: alpha, "
       "lambda"},
      {"task = \"toy\"\n[[learner]]\nalgorithm = \"td\"\nparams = [\"alpha\", \"eta\"]\n"
       "alpha = [1]\neta = [1]\n",
       "s.toml:4:20: ", "td does not read parameter \"eta\""},
      {"task = \"toy\"\n[grid]\nalpha = []\n[[learner]]\nalgorithm = \"td\"\n",
       "s.toml:3:9: ", "alpha: empty value list: expected an array of numbers or a table"},
      {"task = \"toy\"\n[grid]\nalpha = { powers_of_two = [3] }\n[[learner]]\nalgorithm = \"td\"\n",
       "s.toml:3:27: ", "alpha.powers_of_two: expected two integers [from, to] with from <= to"},
      {"task = \"toy\"\n[grid]\nalpha = { powers_of_two = [3, 1] }\n[[learner]]\n"
       "algorithm = \"td\"\n",
       "s.toml:3:27: ", "expected two integers [from, to] with from <= to"},
      {"task = \"toy\"\n[grid]\nalpha = { powers_of_two = [1, 3], step = 0 }\n[[learner]]\n"
       "algorithm = \"td\"\n",
       "s.toml:3:42: ", "alpha.step = 0: expected an integer >= 1"},
      {"task = \"toy\"\n[grid]\nalpha = { powers_of_two = [1, 3], base = 3 }\n[[learner]]\n"
       "algorithm = \"td\"\n",
       "s.toml:3:35: ", "unknown key \"base\" in the value list of alpha: expected powers_of_two"},
      {"task = \"toy\"\nruns = 0\n[[learner]]\nalgorithm = \"td\"\n",
       "s.toml:2:8: ", "runs = 0: expected an integer >= 1"},
      {"task = \"toy\"\n[[learner]]\nalgorithm = \"td\"\nparams = [\"alpha\"]\n",
       "s.toml:4:11: ", "params: \"alpha\" is not in [grid]: expected a value list"},
      {"task = \"toy\"\n[grid]\nalpha = [-1]\n[[learner]]\nalgorithm = \"td\"\n",
       "s.toml:3:10: ", "parameter alpha = -1 is out of range"},
      {"task = \"toy\"\n[grid]\nlambda = [1.5]\n[[learner]]\nalgorithm = \"td\"\n",
       "s.toml:3:11: ", "lambda = 1.5: expected a number in [0, 1]"},
      {"task = \"toy\"\n[[learner]]\nalgorithm = \"gtd\"\neta = [1]\n",
       "s.toml:4:7: ", "eta is a multiple of alpha (alpha_h = eta * alpha): expected alpha too"},
      {"task = \"toy\"\n[[learner]]\nalgorithm = \"td\"\nalpha = [1]\n[[learner]]\n"
       "algorithm = \"td\"\nalpha = [1]\n",
       "s.toml:5:1: ", "setting \"td alpha=1\" is already in an earlier [[learner]]"},
      {"task = \"toy\"\nfacet = \"beta\"\n[[learner]]\nalgorithm = \"td\"\n",
       "s.toml:2:9: ", "facet \"beta\": expected a parameter some [[learner]] varies"},
      {"[[learner]]\nalgorithm = \"td\"\n", "s.toml:1:1: ", "missing task = \"...\""},
      {"task = \"toy\"\n", "s.toml:1:1: ", "no [[learner]]: expected at least one"},
      {"task = \"toy\"\n[[learner]]\nalgorithm = \"td\"\nalpha = [1,\n",
       "s.toml:4:13: ", "TOML syntax error"},
  };
  for (const ErrorCase& c : cases) {
    const std::string m = Error(c.text);
    EXPECT_EQ(m.rfind(c.where, 0), 0u) << m;
    EXPECT_NE(m.find(c.says), std::string::npos) << m;
  }
}

TEST(SweepFile, LoadNamesAMissingFile) {
  const Result<SweepSpec> r = load_sweep_file("/nonexistent/sweep.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("/nonexistent/sweep.toml"), std::string::npos);
}

// ---- the runner ------------------------------------------------------------------------

struct ToyData : SweepRunData {
  double offset = 0.0;
};

struct ToyCounters {
  std::atomic<int> evaluations{0};
  std::array<std::atomic<int>, 8> prepares{};
  int prepare_ms = 0;  // how long prepare() takes
};

// err at x = 1..4 is alpha + lambda + run / 8 + 1 / x; `other` is 2 err.
// err is NaN for (alpha = diverge_alpha, run 1); alpha = fail_alpha fails.
SweepTask ToyTask(std::shared_ptr<ToyCounters> counters, double diverge_alpha = -1,
                  double fail_alpha = -1) {
  SweepTask t;
  t.name = "toy";
  t.description = "a formula of the parameters";
  t.metrics = {"err", "other"};
  t.tail_fraction = 0.5;
  t.prepare = [counters](std::size_t run, std::uint64_t,
                         bool) -> Result<std::shared_ptr<const SweepRunData>> {
    ++counters->prepares.at(run);
    std::this_thread::sleep_for(std::chrono::milliseconds(counters->prepare_ms));
    auto d = std::make_shared<ToyData>();
    d->offset = static_cast<double>(run) / 8.0;
    return std::shared_ptr<const SweepRunData>(d);
  };
  t.evaluate = [=](const SweepCell& cell, const SweepRunData& data,
                   bool) -> Result<std::vector<SweepRow>> {
    ++counters->evaluations;
    const double alpha = cell.param("alpha");
    if (alpha == fail_alpha) return Status::InvalidArgument("boom");
    const double offset = static_cast<const ToyData&>(data).offset;
    std::vector<SweepRow> rows;
    for (int x = 1; x <= 4; ++x) {
      double err = alpha + cell.param("lambda", 0.0) + offset + 1.0 / x;
      if (alpha == diverge_alpha && cell.run == 1) err = NAN;
      rows.push_back({.x = static_cast<double>(x), .metrics = {err, 2 * err}});
    }
    return rows;
  };
  return t;
}

constexpr const char* kToySweep = R"(
task = "toy"
runs = 2
facet = "lambda"
[grid]
alpha = [0.5, 1]
lambda = [0, 0.5]
[[learner]]
algorithm = "td"
params = ["alpha", "lambda"]
[[learner]]
algorithm = "gtd"
alpha = [0.25]
eta = [1, 2]
)";

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

class SweepRunner : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    // The pid: the Release and sanitizer builds may run this test at once.
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("sweep_") + info->name() + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  SweepOptions Options(const std::string& sub = "out", std::size_t threads = 2) const {
    return {
        .out_dir = (dir_ / sub).string(), .threads = threads, .progress = false, .plots = false};
  }
  fs::path dir_;
};

TEST_F(SweepRunner, ResultsHaveOneRowPerCellAndEvaluationPoint) {
  auto counters = std::make_shared<ToyCounters>();
  const SweepSpec spec = Parse(kToySweep);
  Result<SweepResult> r = run_sweep(spec, ToyTask(counters), Options());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().cells, 12u);
  EXPECT_EQ(r.value().computed, 12u);
  EXPECT_EQ(r.value().reused, 0u);
  EXPECT_EQ(counters->evaluations.load(), 12);
  const std::vector<std::string> lines = Lines(Slurp(dir_ / "out" / "results.csv"));
  ASSERT_EQ(lines.size(), 1u + 12 * 4);
  EXPECT_EQ(lines[0], "learner,alpha,lambda,eta,run,step,err,other");
  EXPECT_EQ(lines[1], "td,0.5,0,,0,1,1.5,3");
  EXPECT_EQ(lines[4], "td,0.5,0,,0,4,0.75,1.5");
  // gtd has no lambda: an empty field. Run 1 adds 1/8.
  EXPECT_EQ(lines[1 + 6 * 4 + 4 * 4], "gtd,0.25,,1,1,1,1.375,2.75");
  for (const char* f :
       {"settings.csv", "best.csv", "curves.csv", "sensitivity.csv", "sweep.toml", "report.md"})
    EXPECT_TRUE(fs::exists(dir_ / "out" / f)) << f;
}

TEST_F(SweepRunner, SettingsSummariseRunsByHand) {
  auto counters = std::make_shared<ToyCounters>();
  Result<SweepResult> r = run_sweep(Parse(kToySweep), ToyTask(counters), Options());
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::vector<SweepSetting>& s = r.value().settings;
  ASSERT_EQ(s.size(), 6u);
  EXPECT_EQ(s[1].learner, "td");
  EXPECT_EQ(s[1].params,
            (std::vector<std::pair<std::string, double>>{{"alpha", 0.5}, {"lambda", 0.5}}));
  EXPECT_EQ(s[1].runs, 2u);
  // The last half of 4 rows: x = 3, 4; run 0 gives 1 + (1/3 + 1/4) / 2, run 1 that + 1/8.
  const double a0 = 1.0 + (1.0 / 3 + 0.25) / 2;
  EXPECT_NEAR(s[1].asymptotic, a0 + 0.0625, 1e-12);
  // The standard error of {a0, a0 + 1/8}: sd (1/8) / sqrt(2), over sqrt(2).
  EXPECT_NEAR(s[1].asymptotic_stderr, 0.0625, 1e-12);
  EXPECT_NEAR(s[1].mean, 1.0 + (1 + 0.5 + 1.0 / 3 + 0.25) / 4 + 0.0625, 1e-12);
  EXPECT_FALSE(s[1].diverged);
  const std::vector<std::string> lines = Lines(Slurp(dir_ / "out" / "settings.csv"));
  ASSERT_EQ(lines.size(), 7u);
  EXPECT_EQ(lines[0].rfind("learner,params,alpha,lambda,eta,runs,asymptotic,asymptotic_stderr,"
                           "mean,diverged",
                           0),
            0u)
      << lines[0];
}

TEST_F(SweepRunner, BestIsPerLearnerAndFacetAndSkipsDivergedSettings) {
  auto counters = std::make_shared<ToyCounters>();
  // alpha = 0.5 is the lowest err for td at each lambda, but diverges in run 1.
  Result<SweepResult> r = run_sweep(Parse(kToySweep), ToyTask(counters, 0.5), Options());
  ASSERT_TRUE(r.ok()) << r.status().message();
  const SweepResult& res = r.value();
  ASSERT_EQ(res.best.size(), 3u);  // td at lambda 0 and 0.5; gtd (no lambda)
  EXPECT_EQ(res.best[0].learner, "td");
  EXPECT_EQ(res.best[0].facet_value, 0.0);
  EXPECT_EQ(res.settings[res.best[0].setting].params[0].second, 1.0);
  EXPECT_EQ(res.best[1].facet_value, 0.5);
  EXPECT_EQ(res.settings[res.best[1].setting].params[0].second, 1.0);
  EXPECT_TRUE(res.settings[0].diverged);
  EXPECT_EQ(res.best[2].learner, "gtd");
  EXPECT_TRUE(std::isnan(res.best[2].facet_value));
  // eta does not change err: the first setting wins the tie.
  EXPECT_EQ(res.settings[res.best[2].setting].params[1].second, 1.0);
  const std::vector<std::string> best = Lines(Slurp(dir_ / "out" / "best.csv"));
  ASSERT_EQ(best.size(), 4u);
  EXPECT_EQ(best[1].rfind("td,0,alpha=1 lambda=0,1,0,", 0), 0u) << best[1];
  // Without diverging, alpha = 0.5 wins.
  Result<SweepResult> plain = run_sweep(Parse(kToySweep), ToyTask(counters), Options("plain"));
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain.value().settings[plain.value().best[0].setting].params[0].second, 0.5);
  // The curves and sensitivity tables hold gtd at both facet values.
  const std::vector<std::string> curves = Lines(Slurp(dir_ / "plain" / "curves.csv"));
  EXPECT_EQ(curves.size(), 1u + 4 * 4);
  EXPECT_EQ(curves[0], "learner,facet,x,mean,stderr");
  const std::vector<std::string> sens = Lines(Slurp(dir_ / "out" / "sensitivity.csv"));
  // td: 2 alphas x 2 lambdas; gtd: 1 alpha at each of 2 lambdas.
  ASSERT_EQ(sens.size(), 1u + 4 + 2);
  EXPECT_EQ(sens[1].rfind("td,0,0.5,nan,nan,1,", 0), 0u) << sens[1];
}

TEST_F(SweepRunner, ResumeReusesEveryCellAndRecomputesOnlyMissingOrBadOnes) {
  auto counters = std::make_shared<ToyCounters>();
  const SweepSpec spec = Parse(kToySweep);
  const SweepTask task = ToyTask(counters);
  ASSERT_TRUE(run_sweep(spec, task, Options()).ok());
  const std::string results = Slurp(dir_ / "out" / "results.csv");

  Result<SweepResult> again = run_sweep(spec, task, Options());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.value().computed, 0u);
  EXPECT_EQ(again.value().reused, 12u);
  EXPECT_EQ(counters->evaluations.load(), 12);
  EXPECT_EQ(Slurp(dir_ / "out" / "results.csv"), results);

  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir_ / "out" / "cells")) files.push_back(e.path());
  ASSERT_EQ(files.size(), 12u);
  std::sort(files.begin(), files.end());
  fs::remove(files[0]);
  Result<SweepResult> one = run_sweep(spec, task, Options());
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one.value().computed, 1u);
  EXPECT_EQ(one.value().reused, 11u);
  EXPECT_EQ(Slurp(dir_ / "out" / "results.csv"), results);

  // A truncated file and one with a bad number are recomputed, never trusted.
  const std::string text = Slurp(files[1]);
  std::ofstream(files[1], std::ios::binary | std::ios::trunc) << text.substr(0, text.size() - 5);
  std::string bad = Slurp(files[2]);
  bad.replace(bad.find('\n', bad.find('\n') + 1) + 1, 1, "x");
  std::ofstream(files[2], std::ios::binary | std::ios::trunc) << bad;
  Result<SweepResult> fixed = run_sweep(spec, task, Options());
  ASSERT_TRUE(fixed.ok());
  EXPECT_EQ(fixed.value().computed, 2u);
  EXPECT_EQ(counters->evaluations.load(), 15);
  EXPECT_EQ(Slurp(dir_ / "out" / "results.csv"), results);
  EXPECT_EQ(Slurp(files[1]), text);
}

TEST_F(SweepRunner, ResultsDoNotDependOnThreadsAndPrepareRunsOncePerRun) {
  auto one = std::make_shared<ToyCounters>(), three = std::make_shared<ToyCounters>();
  SweepSpec spec = Parse(kToySweep);
  spec.runs = 3;
  ASSERT_TRUE(run_sweep(spec, ToyTask(one), Options("t1", 1)).ok());
  ASSERT_TRUE(run_sweep(spec, ToyTask(three), Options("t3", 3)).ok());
  for (const char* f : {"results.csv", "settings.csv", "best.csv", "curves.csv"})
    EXPECT_EQ(Slurp(dir_ / "t1" / f), Slurp(dir_ / "t3" / f)) << f;
  for (int run = 0; run < 3; ++run) {
    EXPECT_EQ(one->prepares[run].load(), 1) << run;
    EXPECT_EQ(three->prepares[run].load(), 1) << run;
  }
  EXPECT_EQ(three->evaluations.load(), 18);
}

// With a slow prepare(), threads waiting for one run's data prepare later
// runs ahead; still once each, with the same results.
TEST_F(SweepRunner, SlowPrepareIsStillOncePerRun) {
  auto slow = std::make_shared<ToyCounters>(), fast = std::make_shared<ToyCounters>();
  slow->prepare_ms = 20;
  SweepSpec spec = Parse(kToySweep);
  spec.runs = 4;
  ASSERT_TRUE(run_sweep(spec, ToyTask(slow), Options("slow", 3)).ok());
  ASSERT_TRUE(run_sweep(spec, ToyTask(fast), Options("fast", 1)).ok());
  for (int run = 0; run < 4; ++run) EXPECT_EQ(slow->prepares[run].load(), 1) << run;
  EXPECT_EQ(slow->evaluations.load(), 24);
  EXPECT_EQ(Slurp(dir_ / "slow" / "results.csv"), Slurp(dir_ / "fast" / "results.csv"));
}

TEST_F(SweepRunner, MaxRunsRunsTheFirstRunsOnly) {
  auto counters = std::make_shared<ToyCounters>();
  SweepOptions o = Options();
  o.max_runs = 1;
  Result<SweepResult> r = run_sweep(Parse(kToySweep), ToyTask(counters), o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.value().cells, 6u);
  EXPECT_EQ(counters->prepares[1].load(), 0);
  // What was run is what sweep.toml says, and it parses back to the same cells.
  const Result<SweepSpec> again = parse_sweep_file(Slurp(dir_ / "out" / "sweep.toml"), "again");
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(again.value().runs, 1u);
  EXPECT_EQ(again.value().cells().size(), 6u);
  EXPECT_EQ(again.value().facet, "lambda");
}

TEST_F(SweepRunner, AFailingCellStopsTheSweepWithItsId) {
  auto counters = std::make_shared<ToyCounters>();
  const SweepSpec spec = Parse(kToySweep);
  Result<SweepResult> r = run_sweep(spec, ToyTask(counters, -1, 0.25), Options("out", 1));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(r.status().message().find("cell \"gtd alpha=0.25 eta=1 run=0\": boom"),
            std::string::npos)
      << r.status().message();
  // One thread: the 4 td cells before it were finished and kept.
  Result<SweepResult> ok = run_sweep(spec, ToyTask(counters), Options("out", 1));
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ok.value().reused, 4u);
  EXPECT_EQ(ok.value().computed, 8u);
}

TEST_F(SweepRunner, UnknownTaskListsTheTasks) {
  SweepSpec spec = Parse(kToySweep);
  Result<SweepResult> r = run_sweep(spec, Options());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kNotFound);
  EXPECT_NE(r.status().message().find("unknown sweep task \"toy\": expected one of"),
            std::string::npos)
      << r.status().message();
}

TEST_F(SweepRunner, PlotsAreDrawn) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "no matplotlib for /usr/bin/python3";
  auto counters = std::make_shared<ToyCounters>();
  SweepOptions o = Options();
  o.plots = true;
  Result<SweepResult> r = run_sweep(Parse(kToySweep), ToyTask(counters), o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const char* f : {"curves-lambda-0.png", "curves-lambda-0.5.png", "sensitivity-lambda-0.png",
                        "sensitivity-lambda-0.5.png"})
    EXPECT_TRUE(fs::exists(dir_ / "out" / f)) << f;
  const std::string md = Slurp(dir_ / "out" / "report.md");
  EXPECT_NE(md.find("curves-lambda-0.5.png"), std::string::npos);
}

}  // namespace
}  // namespace horde
