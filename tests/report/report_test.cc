#include "horde/report/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "support/test_util.h"

namespace horde {
namespace {

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::filesystem::path FreshDir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / name;
  std::filesystem::remove_all(dir);
  return dir;
}

bool HaveMatplotlib() {
  std::string out, err;
  return testing::RunCommand("/usr/bin/python3 -c 'import matplotlib'", &out, &err) == 0;
}

TEST(Table, WritesCsvWithShortestExactNumbersAndQuotedStrings) {
  Table t({"learner", "alpha", "run"});
  t.add({std::string("gtd"), 0.1, std::int64_t{3}});
  t.add({std::string("a,b"), std::numeric_limits<double>::quiet_NaN(), std::int64_t{-1}});
  EXPECT_EQ(t.csv(), "learner,alpha,run\ngtd,0.1,3\n\"a,b\",nan,-1\n");
  EXPECT_EQ(t.size(), 2u);
}

TEST(Table, MarkdownShowsFourSignificantDigitsAndCountsTheRowsLeftOut) {
  Table t({"x", "y"});
  for (int i = 0; i < 5; ++i) t.add({static_cast<double>(i), 1.0 / 3.0});
  const std::string md = t.markdown(2);
  EXPECT_NE(md.find("| x | y |"), std::string::npos);
  EXPECT_NE(md.find("| 0 | 0.3333 |"), std::string::npos);
  EXPECT_EQ(md.find("| 2 |"), std::string::npos);
  EXPECT_NE(md.find("(3 more rows in the CSV.)"), std::string::npos);
}

TEST(Report, WritesMarkdownCsvAndLinksEveryPlot) {
  const std::filesystem::path dir = FreshDir("report_md");
  Result<Report> r = Report::create((dir / "a" / "b").string(), "My experiment");
  ASSERT_TRUE(r.ok()) << r.status().message();
  Report& report = r.value();
  Table t({"step", "msre"});
  t.add({1.0, 2.0});
  ASSERT_TRUE(report.write_csv("curve.csv", t).ok());
  report.heading("Learning curve");
  report.text("It falls.");
  report.plot({.file = "curve.png",
               .title = "MSRE",
               .series = {{.csv = "curve.csv", .x = "step", .y = "msre"}},
               .caption = "The error over time."});
  report.table(t);
  ASSERT_TRUE(report.finish(/*plots=*/false).ok());
  const std::string md = Slurp(dir / "a" / "b" / "report.md");
  EXPECT_EQ(md.rfind("# My experiment\n", 0), 0u);
  EXPECT_NE(md.find("## Learning curve"), std::string::npos);
  EXPECT_NE(md.find("![MSRE](curve.png)"), std::string::npos);
  EXPECT_NE(md.find("The error over time."), std::string::npos);
  EXPECT_NE(md.find("| step | msre |"), std::string::npos);
  EXPECT_EQ(Slurp(dir / "a" / "b" / "curve.csv"), "step,msre\n1,2\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "a" / "b" / "curve.png"));
}

TEST(Report, CreateNamesADirectoryThatCannotBeMade) {
  const std::filesystem::path dir = FreshDir("report_file");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "plain") << "x";
  Result<Report> r = Report::create((dir / "plain" / "sub").string(), "t");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("plain/sub"), std::string::npos) << r.status().message();
}

TEST(Report, DrawsPlotsFromTheCsvsWithSplitsFiltersAndBands) {
  if (!HaveMatplotlib()) GTEST_SKIP() << "matplotlib is not installed for /usr/bin/python3";
  const std::filesystem::path dir = FreshDir("report_png");
  Report report = Report::create(dir.string(), "Plots").value();
  Table t({"learner", "lambda", "step", "mean", "stderr"});
  for (const char* learner : {"td", "gtd"})
    for (double lambda : {0.0, 0.9})
      for (int s = 0; s < 10; ++s)
        t.add({std::string(learner), lambda, static_cast<double>(s), 1.0 / (1 + s), 0.01});
  ASSERT_TRUE(report.write_csv("curves.csv", t).ok());
  report.plot({.file = "curves.png",
               .title = "learning curves at lambda 0",
               .series = {{.csv = "curves.csv",
                           .x = "step",
                           .y = "mean",
                           .yerr = "stderr",
                           .where = {"lambda=0"},
                           .split_by = "learner"}},
               .logx = true,
               .vlines = {5.0}});
  const Status s = report.finish(/*plots=*/true);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_GT(std::filesystem::file_size(dir / "curves.png"), 1000u);
  EXPECT_TRUE(std::filesystem::exists(dir / "plots.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "plot.py"));  // to redraw by hand
}

TEST(Report, DrawsPlotsInARelativeDirectory) {
  if (!HaveMatplotlib()) GTEST_SKIP() << "matplotlib is not installed for /usr/bin/python3";
  const std::filesystem::path root = FreshDir("report_relative");
  std::filesystem::create_directories(root);
  const std::filesystem::path cwd = std::filesystem::current_path();
  std::filesystem::current_path(root);
  Status s = Status::Ok();
  {
    Report report = Report::create("rel/out", "Relative").value();
    Table t({"step", "msre"});
    t.add({1.0, 2.0});
    t.add({2.0, 1.0});
    s = report.write_csv("c.csv", t);
    report.plot({.file = "c.png", .series = {{.csv = "c.csv", .x = "step", .y = "msre"}}});
    if (s.ok()) s = report.finish(/*plots=*/true);
  }
  std::filesystem::current_path(cwd);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_TRUE(std::filesystem::exists(root / "rel" / "out" / "c.png"));
}

// The figures of a run report: panels, comparisons in `where`, a weight
// column, dense or sparse points, horizontal bars, a legend outside.
TEST(Report, DrawsPanelsBarsAndComparisonsAndSaysWhatWasDrawn) {
  if (!HaveMatplotlib()) GTEST_SKIP() << "matplotlib is not installed for /usr/bin/python3";
  const std::filesystem::path dir = FreshDir("report_panels");
  Report report = Report::create(dir.string(), "Panels").value();
  Table r({"demon", "step", "prediction", "return", "weight"});
  for (int s = 0; s < 300; ++s) {
    r.add({std::string("a"), static_cast<double>(s), 1.0, 2.0, 1.0});
    if (s % 10 == 0)
      r.add({std::string("b"), static_cast<double>(s), 1.0, 2.0, s % 20 == 0 ? 1.0 : 0.0});
  }
  Table bars({"label", "value"});
  bars.add({std::string("small"), 0.5});
  bars.add({std::string("none"), std::numeric_limits<double>::quiet_NaN()});
  bars.add({std::string("large"), 3.0});
  ASSERT_TRUE(report.write_csv("r.csv", r).ok());
  ASSERT_TRUE(report.write_csv("bars.csv", bars).ok());
  PlotSpec panels{.file = "panels.png", .title = "Two demons"};
  for (const char* d : {"a", "b"})
    panels.panels.push_back(
        {.title = std::string(d) + " ({n} points)",
         .series = {{.csv = "r.csv",
                     .x = "step",
                     .y = "return",
                     .where = {std::string("demon=") + d, "step>=100", "weight>0"},
                     .style = "auto",
                     .times = "weight"}},
         .xlim = {100, 299}});
  report.plot(std::move(panels));
  report.plot({.file = "bars.png",
               .series = {{.csv = "bars.csv", .x = "value", .y = "label", .style = "barh"}},
               .vlines = {1.0}});
  report.plot({.file = "outside.png",
               .series = {{.csv = "r.csv", .x = "step", .y = "prediction", .split_by = "demon"}},
               .legend = "outside"});
  const Status s = report.finish(/*plots=*/true);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_TRUE(report.plots_drawn());
  for (const char* png : {"panels.png", "bars.png", "outside.png"})
    EXPECT_GT(std::filesystem::file_size(dir / png), 1000u) << png;
  // plots.json carries the new fields for a redraw by hand.
  const std::string json = Slurp(dir / "plots.json");
  for (const char* key : {"\"panels\"", "\"xlim\"", "\"times\"", "\"legend\"", "step>=100"})
    EXPECT_NE(json.find(key), std::string::npos) << key;
}

// The conditions and the point count, checked through plot.py itself.
TEST(Report, PlotScriptFiltersByComparisonsAndCountsThePointsItDrew) {
  if (!HaveMatplotlib()) GTEST_SKIP() << "matplotlib is not installed for /usr/bin/python3";
  const std::filesystem::path dir = FreshDir("report_where");
  Report report = Report::create(dir.string(), "Where").value();
  Table t({"step", "y", "w"});
  for (int s = 0; s < 10; ++s) t.add({static_cast<double>(s), 1.0, s % 2 == 0 ? 2.0 : 0.0});
  ASSERT_TRUE(report.write_csv("t.csv", t).ok());
  report.plot({.file = "t.png",
               .title = "{n} points",
               .series = {{.csv = "t.csv", .x = "step", .y = "y", .where = {"step>=4", "w!=0"}}}});
  ASSERT_TRUE(report.finish(/*plots=*/true).ok());
  // Redrawn by hand with a script that prints the title: steps 4, 6, 8.
  std::string out, err;
  const std::string cmd = "cd " + dir.string() +
                          " && /usr/bin/python3 -c \"import json, plot, matplotlib.pyplot as plt; "
                          "spec = json.load(open('plots.json'))[0]; fig, ax = plt.subplots(); "
                          "plot.draw_axes(ax, spec); print(ax.get_title())\"";
  ASSERT_EQ(testing::RunCommand(cmd, &out, &err), 0) << err;
  EXPECT_EQ(out, "3 points\n");
}

TEST(Report, APlotOfAMissingColumnFailsNamingTheColumn) {
  if (!HaveMatplotlib()) GTEST_SKIP() << "matplotlib is not installed for /usr/bin/python3";
  const std::filesystem::path dir = FreshDir("report_bad_column");
  Report report = Report::create(dir.string(), "Plots").value();
  Table t({"step", "msre"});
  t.add({1.0, 2.0});
  ASSERT_TRUE(report.write_csv("c.csv", t).ok());
  report.plot({.file = "c.png", .series = {{.csv = "c.csv", .x = "step", .y = "mrse"}}});
  const Status s = report.finish(/*plots=*/true);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("no column \"mrse\""), std::string::npos) << s.message();
  // report.md is still written, and says the plots were not drawn.
  EXPECT_NE(Slurp(dir / "report.md").find("The plots were not drawn"), std::string::npos);
  EXPECT_FALSE(report.plots_drawn());
}

}  // namespace
}  // namespace horde
