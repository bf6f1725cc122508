// What an experiment or a sweep writes: CSV tables, a Markdown report and
// matplotlib plots drawn from the CSVs.
//
// Plots are declared, not drawn, in C++: each PlotSpec names a CSV written
// by the same report and the columns to draw. finish() writes them all to
// DIR/plots.json and runs one embedded script (src/report/plot.py) with
// Debian's /usr/bin/python3, so every figure can be redrawn or restyled from
// the CSVs alone:
//
//   auto report = horde::Report::create("out/tts", "Time to stop").value();
//   horde::Table t({"visit", "prediction", "return"});
//   t.add({1.0, 3.2, 4.0});
//   if (Status s = report.write_csv("visits.csv", t); !s.ok()) return s;
//   report.plot({.file = "visits.png", .title = "Time to stop per visit",
//                .xlabel = "visit", .ylabel = "steps",
//                .series = {{.csv = "visits.csv", .x = "visit", .y = "prediction"},
//                           {.csv = "visits.csv", .x = "visit", .y = "return"}}});
//   report.text("The prediction follows the return ...");
//   return report.finish(/*plots=*/true);
#ifndef HORDE_REPORT_REPORT_H_
#define HORDE_REPORT_REPORT_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "horde/util/status.h"

namespace horde {

// A rectangular table of numbers and strings, written as CSV with a header.
// Doubles are written in their shortest exact form; NaN as "nan".
class Table {
 public:
  using Cell = std::variant<double, std::int64_t, std::string>;
  explicit Table(std::vector<std::string> columns) : columns_(std::move(columns)) {}

  // Appends a row. REQUIRES: row.size() == columns().size().
  void add(std::vector<Cell> row);

  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<std::vector<Cell>>& rows() const { return rows_; }
  std::size_t size() const { return rows_.size(); }
  // The CSV text, header first, "\n" line ends.
  std::string csv() const;
  // A Markdown table of the first max_rows rows (numbers to 4 significant digits).
  std::string markdown(std::size_t max_rows = 40) const;

 private:
  std::vector<std::string> columns_;
  std::vector<std::vector<Cell>> rows_;
};

// One line (or set of points) of a plot, read from a CSV of the report.
struct PlotSeries {
  std::string csv;         // a file name written with write_csv()
  std::string x;           // column of x
  std::string y;           // column of y
  std::string label = {};  // legend; default: y (or the split value)
  std::string yerr = {};   // column of a +- band (standard error), optional
  // Keeps only rows where every condition holds: "column=value" (numbers
  // compared as numbers, else as text), "column!=value", and for numbers
  // "column>value", ">=", "<", "<=": {"lambda=0", "learner=gtd", "step>=2400"}.
  std::vector<std::string> where = {};
  // One line per distinct value of this column, labelled "label value".
  std::string split_by = {};
  // "line", "points", "step", "dashed", "thin"; "auto": a line where the
  // points are dense (more than one per two x units of the plot's range),
  // else points; "barh": horizontal bars, one per row, labelled by column y,
  // of length x, the longest at the top.
  std::string style = "line";
  std::string times = {};  // a column that multiplies y (an importance-sampling weight)
  // A centred moving average over this many points: each point the mean of
  // itself and up to smooth / 2 neighbours on each side that lie within
  // smooth / 2 x-steps (the smallest spacing of the series' x), so that the
  // far-apart points of a sparse series stay as they are; 0 or 1: none.
  int smooth = 0;
};

struct PlotSpec {
  std::string file;  // "figure2.png", written in the report's directory
  std::string title = {};
  std::string xlabel = {};
  std::string ylabel = {};
  std::vector<PlotSeries> series = {};
  bool logx = false;  // base 2
  bool logy = false;
  // A log y axis only where the positive values drawn span more than a
  // decade (a learning curve that falls from 10 to 0.3; not one near 1).
  bool logy_if_wide = false;
  std::vector<double> vlines = {};  // x positions of dotted vertical lines
  std::string caption = {};         // the line under the figure in report.md
  double width = 0.0;               // inches; 0: 6.4 (one panel) or 10
  double height = 0.0;              // inches; 0: 4.0, or 2.4 per panel
  std::vector<double> xlim = {};    // {lo, hi}: the x range shown (default: the data's)
  // "best" (inside the axes, where matplotlib finds room), "outside" (to the
  // right: for many series), "none".
  std::string legend = "best";
  // When given, the figure is these plots stacked top to bottom, sharing
  // nothing but the file (their own `file` is unused), and `title` is the
  // figure's. In the title of a plot or a panel, "{n}" is the number of
  // points its first series drew.
  std::vector<PlotSpec> panels = {};
};

class Report {
 public:
  // Creates `dir` (and its parents) and starts report.md with "# title".
  // IOError names the directory when it cannot be created.
  static Result<Report> create(std::string dir, std::string title);

  const std::string& dir() const { return dir_; }
  // dir/name.
  std::string path(std::string_view name) const;

  // Appends Markdown: a "## heading", a paragraph, a table.
  void heading(std::string_view text);
  void text(std::string_view markdown);
  void table(const Table& t, std::size_t max_rows = 40);

  // Writes dir/name; IOError names the file.
  [[nodiscard]] Status write_csv(std::string_view name, const Table& t) const;
  // Writes dir/name with this text (a CSV formatted by the caller, JSON).
  [[nodiscard]] Status write_text(std::string_view name, std::string_view text) const;
  // Declares a plot and puts "![title](file)" and its caption in report.md.
  void plot(PlotSpec spec);

  // Writes report.md and plots.json, and with plots = true draws every plot
  // with /usr/bin/python3. A missing Python or matplotlib is not an error: the
  // report says the plots were not drawn and how to draw them.
  // IOError when report.md cannot be written; Internal-looking failures of the
  // script are IOError with its stderr.
  [[nodiscard]] Status finish(bool plots);
  // After finish(true): whether the script drew every plot (false: Python or
  // matplotlib is missing, or the script failed; see dir/.plot.log).
  bool plots_drawn() const { return drawn_; }

 private:
  Report(std::string dir, std::string title);
  std::string dir_;
  std::string markdown_;
  std::vector<PlotSpec> plots_;
  bool drawn_ = false;
};

}  // namespace horde

#endif  // HORDE_REPORT_REPORT_H_
