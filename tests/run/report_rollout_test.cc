// The run report with a rollout evaluation (run/run_report.h, RolloutResults)
// and its section on counted returns' bias, from curves and returns files
// made by hand, so that every number it writes is known.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "horde/run/evaluation.h"
#include "horde/run/observers.h"
#include "horde/run/run_report.h"
#include "run/run_test_util.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::MakeHorde;
using testing::RandomScript;
using testing::ScriptStream;
using testing::Slurp;
using testing::TempFolder;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The run horde and a control demon: td_a, gtd_c, q_left, max_a.
std::string HordeWithControl() {
  return std::string(testing::kRunHorde) + R"toml(
[[control]]
name = "max_a"
features = "f"
cumulant = "a"
gamma = 0.5
lambda = 0.3
learner = { algorithm = "greedy-gq", alpha = 0.05, alpha_h = 0.001 }
)toml";
}

struct Ran {
  std::unique_ptr<Horde> horde;
  ReportCollector collector;
};

void RunIt(Ran& r, std::size_t steps) {
  r.horde = MakeHorde(HordeWithControl());
  ASSERT_NE(r.horde, nullptr);
  ScriptStream stream(RandomScript(steps, 3, false, /*with_gaps=*/false));
  auto runner = Runner::create(*r.horde, {.steps = steps}).value();
  runner->add_observer(&r.collector);
  ASSERT_TRUE(runner->run(stream).ok());
}

// Two windows (steps up to 100, and to 300) of four demons:
//   td_a:   n 4, 4; sse 4, 1; G mean 2, mean G^2 5: deviation 1. Window
//           NRMSE sqrt(4/4)/1 = 1, sqrt(1/4)/1 = 0.5; final (the windows
//           that end after step 270: the second) 0.5.
//   gtd_c:  no sample: every rollout cut at the horizon.
//   q_left: n 3, 3; G constant 1: no deviation, no NRMSE.
//   max_a:  n 3, 3; sse 3, 12; sum G 1.5, 4.5; mean G 1, mean G^2 2:
//           deviation 1; final sqrt(12/3)/1 = 2; greedy score per window
//           0.5, 1.5.
EvaluationCurves HandMadeCurves() {
  EvaluationCurves c;
  c.n_demons = 4;
  c.window_end = {100, 300};
  c.n = {4, 0, 3, 3, 4, 0, 3, 3};
  c.sse = {4, 0, 0.75, 3, 1, 0, 3, 12};
  c.sum_ret = {8, 0, 3, 1.5, 8, 0, 3, 4.5};
  c.sum_ret2 = {20, 0, 3, 6, 20, 0, 3, 6};
  c.total_n = {8, 0, 6, 6};
  c.total_ret = {16, 0, 6, 6};
  c.total_ret2 = {40, 0, 6, 12};
  c.cut = {0, 3, 0, 0};
  // td_a's repeated rollouts: floor sqrt(0.36 / 4) / 1 = 0.3.
  c.floor_n = {4, 0, 0, 0};
  c.floor_sum = {0.36, 0, 0, 0};
  return c;
}

RolloutResults HandMadeResults(const EvaluationCurves& c) {
  return {.curves = &c,
          .reasons = {"", "every rollout (3) cut at the horizon of 50 steps", "", ""},
          .greedy_scores = {kNaN, kNaN, kNaN, 1.5},
          .policies = {"random", "go_left", "greedy in max_a"},
          .every = 100,
          .states = 3,
          .skipped = 1,
          .rollout_steps = 120,
          .seconds = 0.25,
          .csv = {}};
}

std::string RowOf(const std::string& csv, const std::string& demon) {
  const std::size_t at = csv.find("\n" + demon + ",");
  if (at == std::string::npos) return "";
  return csv.substr(at + 1, csv.find('\n', at + 1) - at - 1);
}

TEST(EvaluationCurves, NormaliserIsTheDeviationOfTheReturns) {
  const EvaluationCurves c = HandMadeCurves();
  EXPECT_DOUBLE_EQ(c.normaliser(0), 1.0);
  EXPECT_TRUE(std::isnan(c.normaliser(1)));  // no sample
  EXPECT_TRUE(std::isnan(c.normaliser(2)));  // constant returns
  EXPECT_DOUBLE_EQ(c.normaliser(3), 1.0);
  EXPECT_TRUE(std::isnan(c.normaliser(9)));  // no such demon
}

TEST(EvaluationCurves, ErrorsOverTheRunAndOverItsLastTenthComeFromTheWindows) {
  const EvaluationCurves c = HandMadeCurves();
  EXPECT_DOUBLE_EQ(c.rmse(0), std::sqrt(5.0 / 8.0));   // sse 4 + 1 over 8 samples
  EXPECT_DOUBLE_EQ(c.nrmse(0), std::sqrt(5.0 / 8.0));  // normaliser 1
  EXPECT_DOUBLE_EQ(c.final_nrmse(0), 0.5);             // only the window ending at 300 > 270
  EXPECT_DOUBLE_EQ(c.final_nrmse(3), 2.0);
  EXPECT_TRUE(std::isnan(c.rmse(1)));         // no sample
  EXPECT_TRUE(std::isnan(c.final_nrmse(2)));  // constant returns: no normaliser
}

TEST(ReportRollout, JudgesEachDemonByItsRolloutsWithKnownNumbers) {
  Ran run;
  RunIt(run, 300);
  TempFolder dir;
  const EvaluationCurves curves = HandMadeCurves();
  const RolloutResults ro = HandMadeResults(curves);
  const std::string rep = dir / "rep";
  setenv("HORDE_PYTHON", "/nonexistent/python3", 1);  // the tables only
  auto r =
      write_report({.dir = rep, .title = "t", .run_json = "{\"seconds\": 1.0}", .rollouts = &ro},
                   *run.horde, run.collector.groups());
  unsetenv("HORDE_PYTHON");
  ASSERT_TRUE(r.ok()) << r.status().message();
  // Two demons judged by rollout, final NRMSE 0.5 and 2: median 1.25.
  EXPECT_EQ(
      r.value().rfind(
          "4 demons: 2 evaluated by rollout (3 evaluation states), median final NRMSE 1.25", 0),
      0u)
      << r.value();

  // q_left's constant returns, gtd_c's cut rollouts (unless its counted
  // returns judge it), each without its particulars.
  EXPECT_NE(r.value().find("; 1 constant returns"), std::string::npos) << r.value();
  if (run.horde->return_stats(1).count < 2) {
    EXPECT_NE(r.value().find("; 1 every rollout cut at the horizon of 50 steps"), std::string::npos)
        << r.value();
  }

  const std::string demons = Slurp(rep + "/demons.csv");
  EXPECT_EQ(demons.substr(0, demons.find('\n')),
            "demon,group,kind,learner,returns,rmse,nrmse,mean_return,std_return,"
            "mean_prediction,bias,frozen_at,final_nrmse,rollout_samples,rollout_final_nrmse,"
            "rollout_floor,greedy_score,evaluation");
  const std::string td = RowOf(demons, "td_a"), mx = RowOf(demons, "max_a");
  EXPECT_NE(td.find(",8,0.5,0.3,,rollout"), std::string::npos) << td;
  EXPECT_EQ(td.substr(td.size() - 8), ",rollout");
  EXPECT_NE(mx.find(",6,2,0,1.5,rollout"), std::string::npos) << mx;  // greedy: floor 0
  const std::string gtd = RowOf(demons, "gtd_c"), q = RowOf(demons, "q_left");
  EXPECT_NE(gtd.find(",0,,,,"), std::string::npos) << gtd;
  EXPECT_NE(gtd.find("every rollout (3) cut at the horizon of 50 steps"), std::string::npos) << gtd;
  EXPECT_NE(q.find("constant returns (NRMSE undefined)"), std::string::npos) << q;

  // Group curves: each demon its own group; a window with no sample has no row.
  const std::string groups = Slurp(rep + "/evaluation_groups.csv");
  EXPECT_NE(groups.find("\n100,0,td_a,4,1,1,1\n"), std::string::npos) << groups;
  EXPECT_NE(groups.find("\n300,0,td_a,4,0.5,0.5,0.5\n"), std::string::npos) << groups;
  EXPECT_NE(groups.find("\n100,2,q_left,3,0.5,,\n"), std::string::npos) << groups;
  EXPECT_EQ(groups.find(",1,gtd_c,"), std::string::npos) << groups;
  EXPECT_EQ(Slurp(rep + "/greedy_scores.csv"),
            "step,demon,samples,score\n100,max_a,3,0.5\n300,max_a,3,1.5\n");
  EXPECT_NE(Slurp(rep + "/final_errors.csv").find(",median_rollout_nrmse,median_rollout_floor\n"),
            std::string::npos);

  const std::string md = Slurp(rep + "/report.md");
  EXPECT_NE(md.find("## Rollout evaluation"), std::string::npos) << md;
  EXPECT_NE(md.find("Rollout cost: 120 rollout steps, 0.25 s, 25 % of the run's time; 1 "
                    "evaluation state skipped"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("3 rollout returns cut at the horizon"), std::string::npos) << md;
  EXPECT_NE(md.find("| rollout | 2 |"), std::string::npos) << md;  // how each was judged
  EXPECT_NE(md.find("| max_a | 6 | 1.5 | 2 | rollout |"), std::string::npos) << md;
  EXPECT_NE(md.find("| td_a | 1 |"), std::string::npos);
  EXPECT_NE(md.find("| 0.5 | 0.3 |\n"), std::string::npos) << md;  // td_a's median, floor
}

// td_a with 4 rollout returns in all (its normaliser would be the deviation
// of 4): judged by its counted returns, saying why not by rollout.
TEST(ReportRollout, AHandfulOfRolloutReturnsDoesNotJudgeADemon) {
  Ran run;
  RunIt(run, 300);
  TempFolder dir;
  EvaluationCurves curves = HandMadeCurves();
  curves.total_n[0] = 4;
  curves.total_ret[0] = 8;
  curves.total_ret2[0] = 20;
  const RolloutResults ro = HandMadeResults(curves);
  setenv("HORDE_PYTHON", "/nonexistent/python3", 1);
  auto r = write_report({.dir = dir / "rep", .title = "t", .run_json = "{}", .rollouts = &ro},
                        *run.horde, run.collector.groups());
  unsetenv("HORDE_PYTHON");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().rfind("4 demons: 1 evaluated by rollout (3 evaluation states), median final "
                            "NRMSE 2; 1 by counted returns only",
                            0),
            0u)
      << r.value();
  const std::string td = RowOf(Slurp(dir / "rep/demons.csv"), "td_a");
  EXPECT_NE(td.find(",4,,,,counted returns (on-policy); not by rollout: fewer than 5 rollout "
                    "returns (4)"),
            std::string::npos)
      << td;
}

TEST(ReportRollout, CurvesThatDoNotFitTheHordeAreAnError) {
  Ran run;
  RunIt(run, 100);
  TempFolder dir;
  EvaluationCurves curves = HandMadeCurves();
  curves.n.pop_back();
  const RolloutResults ro = HandMadeResults(curves);
  auto r = write_report({.dir = dir / "rep", .title = "t", .run_json = "{}", .rollouts = &ro},
                        *run.horde, run.collector.groups());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("rollout evaluation: curves of 4 demons over 2 windows"),
            std::string::npos)
      << r.status().message();
  EXPECT_FALSE(std::filesystem::exists(dir / "rep/report.md"));
}

// gtd_c asks about go_left under a uniform behaviour: a counted return is one
// along which the behaviour kept going left. 8 of 10 counted returns of
// length 1 and 2 of length 5 (the excluded ones, weight 0, do not count).
void WriteReturns(const std::string& path) {
  std::ofstream f(path);
  f << "demon,step,closed_at,prediction,return,weight\n";
  for (int t = 0; t < 8; ++t) f << "gtd_c," << 10 * t << "," << 10 * t + 1 << ",0.1,0.2,1\n";
  f << "gtd_c,100,105,0.1,0.3,1\ngtd_c,110,115,0.1,0.3,1\n";
  for (int t = 0; t < 3; ++t) f << "gtd_c," << 200 + t << "," << 230 + t << ",0.1,0.3,0\n";
  f << "td_a,0,1,0.1,0.2,1\n";  // on-policy: not drawn
}

TEST(ReportBias, HistogramsTheLengthsOfCountedReturnsAndFlagsShortOnes) {
  Ran run;
  RunIt(run, 300);
  TempFolder dir;
  const std::string returns = dir / "returns.csv";
  WriteReturns(returns);
  setenv("HORDE_PYTHON", "/nonexistent/python3", 1);
  auto r =
      write_report({.dir = dir / "rep", .title = "t", .returns_csv = returns, .run_json = "{}"},
                   *run.horde, run.collector.groups());
  unsetenv("HORDE_PYTHON");
  ASSERT_TRUE(r.ok()) << r.status().message();
  // Bins of powers of 2 ([1, 2), [2, 4), [4, 8)) and a closing row at 8.
  EXPECT_EQ(Slurp(dir / "rep/return_lengths.csv"),
            "demon,source,length,share,returns\n"
            "gtd_c,counted,1,0.8,10\ngtd_c,counted,2,0,10\ngtd_c,counted,4,0.2,10\n"
            "gtd_c,counted,8,0.2,10\n");
  EXPECT_NE(r.value().find("; gtd_c: 8 of its 10 counted returns of length 1 (off-policy: biased "
                           "to short returns)"),
            std::string::npos)
      << r.value();
  const std::string md = Slurp(dir / "rep/report.md");
  EXPECT_NE(md.find("## Counted returns and their bias"), std::string::npos) << md;
  EXPECT_NE(md.find("No on-policy reference exists for this source"), std::string::npos) << md;
  EXPECT_NE(md.find("![Lengths of counted returns](return_lengths.png)"), std::string::npos) << md;
}

TEST(ReportBias, DrawsTheRolloutLengthsBesideTheCountedOnes) {
  Ran run;
  RunIt(run, 300);
  TempFolder dir;
  const std::string returns = dir / "returns.csv";
  WriteReturns(returns);
  const std::string eval = dir / "evaluation.csv";
  {
    std::ofstream f(eval);
    f << "demon,step,prediction,return,length,converged\n"
         "gtd_c,100,0.1,0.5,4,1\ngtd_c,200,0.1,0.5,6,1\ngtd_c,300,0.1,0.5,7,1\n"
         "gtd_c,300,0.1,0.5,50,0\n";  // cut at the horizon: not counted
  }
  const EvaluationCurves curves = HandMadeCurves();
  RolloutResults ro = HandMadeResults(curves);
  ro.csv = eval;
  setenv("HORDE_PYTHON", "/nonexistent/python3", 1);
  auto r = write_report(
      {.dir = dir / "rep", .title = "t", .returns_csv = returns, .run_json = "{}", .rollouts = &ro},
      *run.horde, run.collector.groups());
  unsetenv("HORDE_PYTHON");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::string lengths = Slurp(dir / "rep/return_lengths.csv");
  EXPECT_NE(lengths.find("gtd_c,rollout,1,0,3\ngtd_c,rollout,2,0,3\ngtd_c,rollout,4,1,3\n"
                         "gtd_c,rollout,8,1,3\n"),
            std::string::npos)
      << lengths;
  // The rollouts are not of length 1: the counted returns are flagged.
  EXPECT_NE(r.value().find("gtd_c: 8 of its 10 counted returns of length 1"), std::string::npos)
      << r.value();
  const std::string md = Slurp(dir / "rep/report.md");
  EXPECT_NE(md.find("![Lengths of counted returns against rollout returns](return_lengths.png)"),
            std::string::npos)
      << md;
}

// Without rollouts the report is the counted returns' alone: no rollout
// column, file or section.
TEST(ReportRollout, WithoutAnEvaluatorTheReportIsTheCountedReturnsOne) {
  Ran run;
  RunIt(run, 300);
  TempFolder dir;
  setenv("HORDE_PYTHON", "/nonexistent/python3", 1);
  auto r = write_report({.dir = dir / "rep", .title = "t", .run_json = "{}"}, *run.horde,
                        run.collector.groups());
  unsetenv("HORDE_PYTHON");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().find("rollout"), std::string::npos) << r.value();
  EXPECT_EQ(r.value().rfind("4 demons: ", 0), 0u) << r.value();
  const std::string demons = Slurp(dir / "rep/demons.csv");
  EXPECT_EQ(demons.substr(0, demons.find('\n')),
            "demon,group,kind,learner,returns,rmse,nrmse,mean_return,std_return,"
            "mean_prediction,bias,frozen_at,final_nrmse,evaluation");
  EXPECT_FALSE(std::filesystem::exists(dir / "rep/evaluation_groups.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "rep/greedy_scores.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "rep/return_lengths.csv"));  // no returns file
  EXPECT_EQ(Slurp(dir / "rep/report.md").find("Rollout"), std::string::npos);
}

}  // namespace
}  // namespace horde
