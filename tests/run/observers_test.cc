// The observers of `horde run` (horde/run/observers.h) and the text a run
// ends with (horde/run/summary.h), on scripted streams.
#include "horde/run/observers.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "horde/run/run_report.h"
#include "horde/run/sources.h"
#include "horde/run/summary.h"
#include "run/run_test_util.h"

namespace horde {
namespace {

using testing::MakeHorde;
using testing::RandomScript;
using testing::ScriptRow;
using testing::ScriptStream;
using testing::Slurp;
using testing::TempFolder;

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(PredictionCsv, WritesStepTimeAndEachDemonWithEmptyCellsForASkippedObservation) {
  TempFolder dir;
  auto h = MakeHorde();
  const std::vector<ScriptRow> rows = RandomScript(30, 1, false);  // row 20 has no `a`
  ScriptStream stream(rows);
  auto runner = Runner::create(*h, {}).value();
  PredictionCsv pred(dir / "p.csv", {2, 0});
  // The same step's predictions, as the engine holds them.
  struct Copy final : RunObserver {
    Status on_step(const RunStep& s) override {
      rows.push_back({s.horde->predictions()[2], s.horde->predictions()[0]});
      return Status::Ok();
    }
    std::vector<std::vector<double>> rows;
  } copy;
  runner->add_observer(&pred);
  runner->add_observer(&copy);
  ASSERT_TRUE(runner->run(stream).ok());
  const std::vector<std::string> lines = SplitLines(Slurp(dir / "p.csv"));
  ASSERT_EQ(lines.size(), 31u);
  EXPECT_EQ(lines[0], "step,time,q_left,td_a");     // the order given
  EXPECT_EQ(lines[21], "20,2.1000000000000001,,");  // no S_t: no prediction
  for (std::size_t t : {0u, 7u, 29u})
    EXPECT_EQ(lines[t + 1], fmt::format("{},{:.17g},{:.9g},{:.9g}", t, 0.1 * (t + 1.0),
                                        copy.rows[t][0], copy.rows[t][1]));
}

TEST(PredictionCsv, AResumedRunAppendsToAFileWithRowsAndAFreshOneStartsOver) {
  TempFolder dir;
  std::ofstream(dir / "p.csv") << "step,time,td_a\n0,0.1,1\n";
  {
    auto h = MakeHorde();
    ScriptStream stream(RandomScript(3, 1, false));
    PredictionCsv pred(dir / "p.csv", {0});
    ASSERT_TRUE(pred.on_start({.horde = h.get(), .stream = &stream, .appending = true}).ok());
    ASSERT_TRUE(pred.on_end({}, Status::Ok()).ok());
    EXPECT_EQ(Slurp(dir / "p.csv"), "step,time,td_a\n0,0.1,1\n");
  }
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(3, 1, false));
  PredictionCsv pred(dir / "p.csv", {0});
  ASSERT_TRUE(pred.on_start({.horde = h.get(), .stream = &stream}).ok());
  ASSERT_TRUE(pred.on_end({}, Status::Ok()).ok());
  EXPECT_EQ(Slurp(dir / "p.csv"), "step,time,td_a\n");
}

TEST(PredictionCsv, AFileThatCannotBeWrittenIsNamed) {
  TempFolder dir;
  std::ofstream(dir / "plain") << "x";
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(3, 1, false));
  PredictionCsv pred(dir / "plain/p.csv", {0});
  auto runner = Runner::create(*h, {}).value();
  runner->add_observer(&pred);
  auto s = runner->run(stream);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(),
            dir / "plain/p.csv" + ": cannot open for writing: Not a directory");
}

TEST(ReturnsCsv, WritesTheChosenDemonsReturnsAndItsLastStep) {
  TempFolder dir;
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(200, 2, false, /*with_gaps=*/false));
  auto runner = Runner::create(*h, {}).value();
  ReturnsCsv returns(dir / "r.csv", {2});
  std::vector<std::string> log;
  testing::Recorder all("R", &log, /*wants=*/true);
  runner->add_observer(&returns);
  runner->add_observer(&all);
  ASSERT_TRUE(runner->run(stream).ok());
  const std::vector<std::string> lines = SplitLines(Slurp(dir / "r.csv"));
  ASSERT_GT(lines.size(), 100u);
  EXPECT_EQ(lines[0], "demon,step,closed_at,prediction,return,weight");
  std::vector<std::string> expected;
  std::uint64_t last = 0;
  for (const CompletedReturn& r : all.returns)
    if (r.demon == 2) {
      expected.push_back(fmt::format("q_left,{},{},{:.17g},{:.17g},{:.17g}", r.t, r.closed_at,
                                     r.prediction, r.ret, r.weight));
      last = std::max(last, r.t);
    }
  EXPECT_EQ(std::vector<std::string>(lines.begin() + 1, lines.end()), expected);
  ASSERT_TRUE(returns.last_step().has_value());
  EXPECT_EQ(*returns.last_step(), last);
}

TEST(ReportCollector, SamplesEveryHundredthOfTheRunAndAtTheEnd) {
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(450, 3, false, /*with_gaps=*/false));
  auto runner = Runner::create(*h, {.steps = 400}).value();  // every max(100, 400/100) = 100
  ReportCollector collector;
  runner->add_observer(&collector);
  ASSERT_TRUE(runner->run(stream).ok());
  std::vector<std::string> steps;
  for (const std::string& line : SplitLines(collector.groups().csv()))
    if (line.rfind("step", 0) != 0) steps.push_back(line.substr(0, line.find(',')));
  steps.erase(std::unique(steps.begin(), steps.end()), steps.end());
  EXPECT_EQ(steps, (std::vector<std::string>{"100", "200", "300", "400"}));
  EXPECT_TRUE(collector.groups().any_nrmse());
  EXPECT_EQ(collector.groups().n_groups(), 3u);  // one per [[demon]] entry
  EXPECT_EQ(collector.groups().label(1), "gtd_c");
}

TEST(ProgressLine, SaysTheStepsTheShareDoneTheRateAndTheFrozenDemons) {
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(200, 4, false));
  std::ostringstream out;
  ProgressLine progress({.interval_s = 0.0, .end_known = true, .prefix = "p", .out = &out});
  auto runner = Runner::create(*h, {.steps = 150}).value();
  runner->add_observer(&progress);
  ASSERT_TRUE(runner->run(stream).ok());
  const std::vector<std::string> lines = SplitLines(out.str());
  ASSERT_EQ(lines.size(), 2u);  // checked every 64 steps
  EXPECT_EQ(lines[0].rfind("p: 64 steps of 150 (43%, ", 0), 0u) << lines[0];
  EXPECT_NE(lines[1].find("p: 128 steps of 150 (85%, "), std::string::npos) << lines[1];
  EXPECT_NE(lines[1].find(" steps/s, 0 frozen"), std::string::npos) << lines[1];
}

TEST(Summary, ListsTheCountersAndEachDemonsOnlineCheck) {
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(100, 5, false));
  auto runner = Runner::create(*h, {}).value();
  auto s = runner->run(stream);
  ASSERT_TRUE(s.ok());
  const std::string text = summary_text(*h, stream.info(), s.value(), {.demons = {0, 1}});
  const std::vector<std::string> lines = SplitLines(text);
  ASSERT_EQ(lines.size(), 5u) << text;
  EXPECT_EQ(lines[0].rfind("100 rows (100 learned from this run), ", 0), 0u) << lines[0];
  // Rows 20, 45, 70 and 95 have no `a`: skipped. Rows 5, 15, ..., 95 have no
  // `c`: held, but for rows 45 and 95, skipped at `a` before `c` is read.
  EXPECT_EQ(lines[1],
            "observations skipped for a missing signal: 4; readings held: 8; demons frozen: 0; "
            "steps not learned (non-finite): 0; gamma/lambda clamped: 0");
  EXPECT_EQ(lines[2],
            "demon,returns,mse,rmse,mean_error,mean_prediction,mean_return,frozen_at,note");
  EXPECT_EQ(lines[3].rfind("td_a,", 0), 0u);
  // Every return of td_a (gamma 0.9) is cut by the gaps.
  EXPECT_NE(lines[3].find("\"on-policy; "), std::string::npos) << lines[3];
  EXPECT_NE(lines[3].find(" still open at the horizon or a gap\""), std::string::npos) << lines[3];
  EXPECT_NE(lines[4].find("behaviour followed the target"), std::string::npos) << lines[4];
  // More than 50 demons: no table.
  std::vector<std::size_t> many(51, 0);
  EXPECT_EQ(SplitLines(summary_text(*h, stream.info(), s.value(), {.demons = many})).size(), 2u);
}

TEST(Sources, SettingsAndOutputsThatWouldOverwriteTheLogAreRefused) {
  auto settings = parse_settings({"floor=wood", "light=0.5"});
  ASSERT_TRUE(settings.ok());
  EXPECT_EQ(settings.value()[1], (std::pair<std::string, std::string>{"light", "0.5"}));
  EXPECT_EQ(parse_settings({"floor"}).status().message(),
            "floor: expected NAME=VALUE (e.g. floor=wood)");
  TempFolder dir;
  EXPECT_TRUE(check_outputs_spare_log(dir / "run.csv", {dir / "p.csv", ""}, "").ok());
  EXPECT_FALSE(check_outputs_spare_log(dir / "run.csv", {dir / "run.csv"}, "").ok());
  // Recording to run.tsv would overwrite the log's sidecar run.json.
  EXPECT_FALSE(check_outputs_spare_log(dir / "run.csv", {}, dir / "run.tsv").ok());
}

TEST(Sources, ARobotIsFittedToTheHordeFilesActionsAndTimeStep) {
  std::string text = testing::kRunHorde;
  for (std::size_t at; (at = text.find("right")) != std::string::npos;) text.replace(at, 5, "fly");
  auto h = MakeHorde(text);  // actions left and fly: no action set of the Critterbot has both
  auto s = open_source({.robot = "critterbot", .steps = 10}, h->spec());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("are not all in one action set of the critterbot"),
            std::string::npos)
      << s.status().message();
  EXPECT_FALSE(open_source({.robot = "wall-e"}, h->spec()).ok());
  EXPECT_FALSE(open_source({}, h->spec()).ok());
}

TEST(RunReport, PlotsTheFirstDemonOfTheFirstEntriesUnlessNamed) {
  auto h = MakeHorde();
  EXPECT_EQ(plotted_demons(h->spec(), {}, false).value(),
            (std::vector<std::string>{"td_a", "gtd_c", "q_left"}));
  EXPECT_EQ(plotted_demons(h->spec(), {"gtd_c"}, false).value(),
            (std::vector<std::string>{"gtd_c"}));
  EXPECT_EQ(plotted_demons(h->spec(), {"nope"}, false).status().message(),
            "--plot: no demon \"nope\" in run.toml");
  EXPECT_EQ(plotted_demons(h->spec(), {"nope", "q_left"}, true).value(),
            (std::vector<std::string>{"q_left"}));
  EXPECT_EQ(report_demons(h->spec(), {0, 1}, {"q_left"}, false),
            (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_EQ(report_demons(h->spec(), {0, 1}, {"q_left"}, true), (std::vector<std::size_t>{2}));
}

}  // namespace
}  // namespace horde
