// What the run report's learning curves ask of the plot script: a centred
// moving average (PlotSeries::smooth) and a log y axis only where the values
// span more than a decade (PlotSpec::logy_if_wide), checked through plot.py.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "horde/report/report.h"
#include "run/run_test_util.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::Slurp;
using testing::TempFolder;

bool HaveMatplotlib() {
  std::string out, err;
  return testing::RunCommand("/usr/bin/python3 -c 'import matplotlib'", &out, &err) == 0;
}

// Draws plot k of the folder's plots.json and prints its first line's y
// values and its y scale.
std::string Drawn(const std::string& dir, int k) {
  std::string out, err;
  const std::string cmd = "cd " + dir +
                          " && /usr/bin/python3 -c \"import json, plot, matplotlib.pyplot as plt; "
                          "spec = json.load(open('plots.json'))[" +
                          std::to_string(k) +
                          "]; fig, ax = plt.subplots(); plot.draw_axes(ax, spec); "
                          "print([round(float(y), 6) for y in ax.get_lines()[0].get_ydata()], "
                          "ax.get_yscale())\"";
  EXPECT_EQ(testing::RunCommand(cmd, &out, &err), 0) << err;
  return out;
}

TEST(ReportPlot, SmoothsByACentredMovingAverageAndLogsOnlyWideValues) {
  TempFolder dir;
  Report report = Report::create(dir / "rep", "Curves").value();
  Table t({"step", "wide", "narrow"});
  const double wide[] = {100.0, 10.0, 1.0, 0.1, 0.1};
  const double narrow[] = {0.0, 3.0, 6.0, 9.0, 12.0};
  for (int s = 0; s < 5; ++s) t.add({static_cast<double>(s), wide[s], narrow[s] + 1.0});
  ASSERT_TRUE(report.write_csv("t.csv", t).ok());
  Table sparse({"step", "y"});  // steps 0, 1, 2, then 10 and 20: far apart
  const double at[] = {0.0, 1.0, 2.0, 10.0, 20.0};
  for (int s = 0; s < 5; ++s) sparse.add({at[s], narrow[s] + 1.0});
  ASSERT_TRUE(report.write_csv("s.csv", sparse).ok());
  report.plot({.file = "a.png",
               .series = {{.csv = "t.csv", .x = "step", .y = "narrow", .smooth = 3}},
               .logy_if_wide = true});
  report.plot({.file = "b.png",
               .series = {{.csv = "t.csv", .x = "step", .y = "wide"}},
               .logy_if_wide = true});
  report.plot({.file = "c.png", .series = {{.csv = "t.csv", .x = "step", .y = "narrow"}}});
  report.plot({.file = "d.png", .series = {{.csv = "s.csv", .x = "step", .y = "y", .smooth = 3}}});
  ASSERT_TRUE(report.finish(/*plots=*/true).ok());
  const std::string json = Slurp(dir / "rep/plots.json");
  EXPECT_NE(json.find("\"smooth\": 3"), std::string::npos) << json;
  EXPECT_NE(json.find("\"logy_if_wide\": true"), std::string::npos) << json;
  if (!HaveMatplotlib()) GTEST_SKIP() << "matplotlib is not installed for /usr/bin/python3";
  // 1, 4, 7, 10, 13 over 3 points: the ends average the 2 points they have.
  // The values span 13 / 1 > 10, the smoothed ones 11.5 / 2.5 < 10: linear.
  EXPECT_EQ(Drawn(dir / "rep", 0), "[2.5, 4.0, 7.0, 10.0, 11.5] linear\n");
  EXPECT_EQ(Drawn(dir / "rep", 1), "[100.0, 10.0, 1.0, 0.1, 0.1] log\n");
  // Neither option: as drawn before (plots.json without the new keys).
  EXPECT_EQ(Drawn(dir / "rep", 2), "[1.0, 4.0, 7.0, 10.0, 13.0] linear\n");
  // Neighbours only within one x-step (1): the points at 10 and 20 stay alone.
  EXPECT_EQ(Drawn(dir / "rep", 3), "[2.5, 4.0, 5.5, 10.0, 13.0] linear\n");
}

}  // namespace
}  // namespace horde
