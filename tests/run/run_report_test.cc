// The run report (horde/run/run_report.h): its tables, its report.md and its
// figures, from a short run of a small horde.
#include "horde/run/run_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "horde/run/observers.h"
#include "horde/run/summary.h"
#include "run/run_test_util.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::MakeHorde;
using testing::RandomScript;
using testing::ScriptStream;
using testing::Slurp;
using testing::TempFolder;

bool HaveMatplotlib() {
  std::string out, err;
  return testing::RunCommand("/usr/bin/python3 -c 'import matplotlib'", &out, &err) == 0;
}

TEST(GroupErrors, GroupsTheDemonsOfOneUnitAndElseOfOneFileEntry) {
  auto h = MakeHorde();  // three [[demon]] entries, each its own unit
  GroupErrors g(*h);
  ASSERT_EQ(g.n_groups(), 3u);
  EXPECT_EQ(g.group_of(2), 2u);
  EXPECT_EQ(g.label(0), "td_a");
  // Samples only the returns completed since the last one; nothing yet.
  g.sample(*h, 100);
  EXPECT_EQ(g.csv(), "step,group,label,returns,rmse,nrmse\n");
  EXPECT_FALSE(g.any_nrmse());
}

// Sampled at every step of a 1,000-step run, the windows are merged once they
// pass the limit: at most kMaxSamples remain, and every completed return is
// still in exactly one window (the group's returns add up to the demon's).
TEST(GroupErrors, MergesWindowsPastItsLimitAndKeepsEveryReturn) {
  auto h = MakeHorde();
  GroupErrors g(*h);
  struct EveryStep final : RunObserver {
    GroupErrors* groups = nullptr;
    const Horde* horde = nullptr;
    Status on_step(const RunStep& step) override {
      groups->sample(*horde, step.t + 1);
      return Status::Ok();
    }
  } every;
  every.groups = &g;
  every.horde = h.get();
  ScriptStream stream(RandomScript(1000, 3, false, /*with_gaps=*/false));
  auto runner = Runner::create(*h, {.steps = 1000}).value();
  runner->add_observer(&every);
  ASSERT_TRUE(runner->run(stream).ok());
  g.finish(*h);
  std::istringstream csv(g.csv());
  std::string line;
  std::getline(csv, line);  // the header
  std::size_t td_windows = 0;
  double td_returns = 0.0;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream cells(line);
    for (std::string c; std::getline(cells, c, ',');) f.push_back(c);
    if (f[1] != "0") continue;
    td_returns += std::stod(f[3]);
    ++td_windows;
  }
  // TD completes a return at almost every step: without merging, ~1,000 windows.
  EXPECT_GT(td_windows, GroupErrors::kMaxSamples / 2);
  EXPECT_LE(td_windows, GroupErrors::kMaxSamples);
  EXPECT_EQ(td_returns, static_cast<double>(h->return_stats(0).count));
  EXPECT_TRUE(std::isfinite(g.final_nrmse(0)));
}

TEST(RunReport, WritesTheTablesAndAReportWhoseNumbersAreTheTablesOnes) {
  TempFolder dir;
  const std::string rep = dir / "rep";
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(600, 3, false, /*with_gaps=*/false));
  auto runner = Runner::create(*h, {.steps = 600}).value();
  ReportCollector collector;
  ReturnsCsv returns(rep + "/returns.csv", {0, 1, 2});
  runner->add_observer(&collector);
  runner->add_observer(&returns);
  auto s = runner->run(stream);
  ASSERT_TRUE(s.ok()) << s.status().message();
  auto r = write_report({.dir = rep,
                         .title = "horde run: a test",
                         .returns_csv = rep + "/returns.csv",
                         .last_step = returns.last_step(),
                         .plotted = {"td_a", "q_left"},
                         .run_json = run_json(*h, stream.info(), s.value(), 1, 1)},
                        *h, collector.groups());
  ASSERT_TRUE(r.ok()) << r.status().message();

  const std::string demons = Slurp(rep + "/demons.csv");
  EXPECT_EQ(demons.substr(0, demons.find('\n')),
            "demon,group,kind,learner,returns,rmse,nrmse,mean_return,std_return,"
            "mean_prediction,bias,frozen_at,final_nrmse,evaluation");
  EXPECT_EQ(testing::Lines(demons), 4u);
  EXPECT_EQ(Slurp(rep + "/groups.csv"), "group,label,demons\n0,td_a,1\n1,gtd_c,1\n2,q_left,1\n");
  EXPECT_EQ(Slurp(rep + "/plotted.csv"), "demon\ntd_a\nq_left\n");
  const auto facts = nlohmann::json::parse(Slurp(rep + "/run.json"));
  EXPECT_EQ(facts["steps"], 600);
  EXPECT_EQ(facts["nonfinite"], 0);
  EXPECT_EQ(facts["clamped"], 0);

  // A group of one demon: its mean RMSE is the demon's, as demons.csv holds
  // it (6 digits); its final NRMSE is the error of the returns that closed in
  // the last 10 % of the run (the window of steps 500 to 599: the report
  // samples every 100 steps) over the deviation of all the demon's returns,
  // computed here from the returns file. report.md shows them to 3 digits.
  const ReturnStats& td = h->return_stats(0);
  ASSERT_GT(td.count, 100u);
  const double rmse = std::stod(fmt::format("{:.6g}", std::sqrt(td.mse)));
  const double var = td.mean_return_sq - td.mean_return * td.mean_return;
  const double nr = std::stod(fmt::format("{:.6g}", std::sqrt(td.mse / var)));
  double sse = 0.0, n_last = 0.0;
  std::istringstream returns_file(Slurp(rep + "/returns.csv"));
  for (std::string line; std::getline(returns_file, line);) {
    std::vector<std::string> f;
    std::stringstream cells(line);
    for (std::string c; std::getline(cells, c, ',');) f.push_back(c);
    if (f.size() != 6 || f[0] != "td_a" || std::stoull(f[2]) < 500) continue;
    const double e = std::stod(f[3]) - std::stod(f[4]);
    sse += e * e;
    n_last += 1.0;
  }
  ASSERT_GT(n_last, 10.0);
  const double fin = std::stod(fmt::format("{:.6g}", std::sqrt(sse / n_last / var)));
  const std::string demons_row = demons.substr(demons.find("\ntd_a,") + 1);
  EXPECT_NE(demons_row.find(fmt::format(",{},counted returns (on-policy)\n", fin)),
            std::string::npos)
      << demons_row.substr(0, demons_row.find('\n')) << " final " << fin;
  EXPECT_NE(Slurp(rep + "/final_errors.csv")
                .find(fmt::format("0,td_a,1,{},{},{},0\n", td.count, rmse, fin)),
            std::string::npos)
      << Slurp(rep + "/final_errors.csv");
  const std::string md = Slurp(rep + "/report.md");
  EXPECT_EQ(md.rfind("# horde run: a test\n\n**3 demons: ", 0), 0u) << md;
  EXPECT_NE(md.find("| steps | 600 |"), std::string::npos);
  EXPECT_NE(md.find(fmt::format("| td_a | 1 | {} | {:.3g} | {:.3g} | 0 |", td.count, rmse, fin)),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("## How each demon was judged"), std::string::npos);
  EXPECT_NE(md.find("## Plotted demons"), std::string::npos);
  EXPECT_NE(md.find(fmt::format("| td_a | td | {} | {:.3g} | {:.3g} |", td.count, rmse, nr)),
            std::string::npos)
      << md;
  if (!HaveMatplotlib()) GTEST_SKIP() << "matplotlib is not installed for /usr/bin/python3";
  EXPECT_EQ(r.value().rfind("3 demons: ", 0), 0u) << r.value();
  EXPECT_NE(md.find("![Prediction against the actual return](predictions.png)"), std::string::npos);
  for (const char* png : {"predictions.png", "group_errors.png", "final_errors.png"})
    EXPECT_GT(std::filesystem::file_size(rep + "/" + png), 1000u) << png;
  EXPECT_TRUE(std::filesystem::exists(rep + "/plot.py"));  // to redraw by hand
}

TEST(RunReport, AReportWithoutPythonStillHasItsTablesAndSaysWhy) {
  TempFolder dir;
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(300, 4, false, /*with_gaps=*/false));
  auto runner = Runner::create(*h, {}).value();
  ReportCollector collector;
  runner->add_observer(&collector);
  auto s = runner->run(stream);
  ASSERT_TRUE(s.ok());
  setenv("HORDE_PYTHON", "/nonexistent/python3", 1);
  auto r =
      write_report({.dir = dir / "rep", .title = "t", .run_json = "{}"}, *h, collector.groups());
  unsetenv("HORDE_PYTHON");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NE(r.value().find("the report has no plots"), std::string::npos) << r.value();
  const std::string md = Slurp(dir / "rep/report.md");
  EXPECT_NE(md.find("The plots were not drawn"), std::string::npos) << md;
  EXPECT_NE(md.find("## Demon groups"), std::string::npos);
}

// A demon whose cumulant is never finite and a policy whose weights are
// always negative: the end-of-run text names both, and the report lists them
// in a table and in checks.csv (docs/horde.md, "Values at run time").
TEST(RunReport, NamesTheDemonsAndPoliciesWhoseValuesWereNeverUsable) {
  std::string text = testing::kRunHorde;
  text += R"toml(
[[policy]]
name = "bad"
weights = { left = "a - 99990", right = 1 }
[[demon]]
name = "never"
policy = "bad"
features = "f"
cumulant = "sqrt(-1 - a)"
gamma = 0.7
learner = { algorithm = "gtd", alpha = 0.05, alpha_h = 0.005 }
)toml";
  auto h = MakeHorde(text);
  ASSERT_NE(h, nullptr);
  ScriptStream stream(RandomScript(300, 4, false, /*with_gaps=*/false));
  auto runner = Runner::create(*h, {}).value();
  ReportCollector collector;
  runner->add_observer(&collector);
  auto s = runner->run(stream);
  ASSERT_TRUE(s.ok()) << s.status().message();
  const std::size_t never = h->spec().find_demon("never");
  const DemonChecks k = h->checks(never);
  EXPECT_EQ(k.states, 300u);
  EXPECT_EQ(k.nonfinite_cumulant, 300u);
  EXPECT_EQ(k.valid_steps, 0u);
  EXPECT_EQ(h->checks(0).valid_steps, 300u);  // td_a: its own unit, untouched
  const PolicyChecks& bad = h->policy_checks(h->spec().find_policy("bad"));
  EXPECT_EQ(bad.negative, 300u);

  const std::string t = checks_text(*h);
  EXPECT_NE(t.find("demon \"never\": never learned: its cumulant was never finite (300 steps)"),
            std::string::npos)
      << t;
  EXPECT_NE(t.find("policy \"bad\": weights unusable at 300 of 300 states (0 not finite, 300 "
                   "negative, 0 all zero); it was uniform there"),
            std::string::npos)
      << t;
  EXPECT_NE(t.find("cumulant not finite 300,"), std::string::npos) << t;
  EXPECT_EQ(checks_text(*MakeHorde()), "");  // nothing to say: nothing said

  TempFolder dir;
  setenv("HORDE_PYTHON", "/nonexistent/python3", 1);  // the tables only
  auto r =
      write_report({.dir = dir / "rep", .title = "t", .run_json = "{}"}, *h, collector.groups());
  unsetenv("HORDE_PYTHON");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::string csv = Slurp(dir / "rep/checks.csv");
  EXPECT_NE(csv.find("\ndemon,never,300,0,300,0,0,0,0,0,,,\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\npolicy,bad,300,0,,,,,,,0,300,0\n"), std::string::npos) << csv;
  EXPECT_EQ(testing::Lines(csv), 3u);
  const std::string md = Slurp(dir / "rep/report.md");
  EXPECT_NE(md.find("## Run-time checks"), std::string::npos) << md;
  EXPECT_NE(md.find("| never | 300 | 0 | 300 |"), std::string::npos) << md;
}

}  // namespace
}  // namespace horde
