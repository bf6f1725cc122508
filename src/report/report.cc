#include "horde/report/report.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <utility>

#include "report/process.h"
#include "report/scripts.h"

namespace horde {
namespace {

std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// Shortest text that reads back as the same double; "nan", "inf", "-inf".
std::string number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{}", v);
}

std::string cell_csv(const Table::Cell& c) {
  if (const double* d = std::get_if<double>(&c)) return number(*d);
  if (const std::int64_t* i = std::get_if<std::int64_t>(&c)) return std::to_string(*i);
  return csv_quote(std::get<std::string>(c));
}

std::string cell_markdown(const Table::Cell& c) {
  if (const double* d = std::get_if<double>(&c)) {
    if (!std::isfinite(*d)) return number(*d);
    return fmt::format("{:.4g}", *d);
  }
  if (const std::int64_t* i = std::get_if<std::int64_t>(&c)) return std::to_string(*i);
  std::string s = std::get<std::string>(c);
  std::string out;
  for (char ch : s) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
  return out;
}

Status write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc | std::ios::binary);
  out << text;
  out.flush();
  if (!out) return Status::IOError(path + ": cannot write");
  return Status::Ok();
}

nlohmann::json to_json(const PlotSpec& p) {
  nlohmann::json series = nlohmann::json::array();
  for (const PlotSeries& s : p.series) {
    series.push_back({{"csv", s.csv},
                      {"x", s.x},
                      {"y", s.y},
                      {"label", s.label},
                      {"yerr", s.yerr},
                      {"where", s.where},
                      {"split_by", s.split_by},
                      {"style", s.style},
                      {"times", s.times}});
    // Written only when set, so that the plots.json of a report that uses
    // neither is as it was.
    if (s.smooth > 1) series.back()["smooth"] = s.smooth;
  }
  nlohmann::json j = {{"file", p.file},     {"title", p.title},   {"xlabel", p.xlabel},
                      {"ylabel", p.ylabel}, {"series", series},   {"logx", p.logx},
                      {"logy", p.logy},     {"vlines", p.vlines}, {"width", p.width},
                      {"height", p.height}, {"xlim", p.xlim},     {"legend", p.legend}};
  if (p.logy_if_wide) j["logy_if_wide"] = true;
  if (!p.panels.empty()) {
    nlohmann::json panels = nlohmann::json::array();
    for (const PlotSpec& panel : p.panels) panels.push_back(to_json(panel));
    j["panels"] = panels;
  }
  return j;
}

}  // namespace

void Table::add(std::vector<Cell> row) { rows_.push_back(std::move(row)); }

std::string Table::csv() const {
  std::string out;
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c > 0) out += ',';
    out += csv_quote(columns_[c]);
  }
  out += "\n";
  for (const std::vector<Cell>& row : rows_) {
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (c > 0) out += ',';
      out += cell_csv(row[c]);
    }
    out += "\n";
  }
  return out;
}

std::string Table::markdown(std::size_t max_rows) const {
  std::string out = "|";
  for (const std::string& c : columns_) {
    out += ' ';
    out += c;
    out += " |";
  }
  out += "\n|";
  for (std::size_t c = 0; c < columns_.size(); ++c) out += " --- |";
  out += "\n";
  for (std::size_t r = 0; r < rows_.size() && r < max_rows; ++r) {
    out += "|";
    for (const Cell& c : rows_[r]) {
      out += ' ';
      out += cell_markdown(c);
      out += " |";
    }
    out += "\n";
  }
  if (rows_.size() > max_rows)
    out += fmt::format("\n({} more rows in the CSV.)\n", rows_.size() - max_rows);
  return out;
}

Report::Report(std::string dir, std::string title)
    : dir_(std::move(dir)), markdown_("# " + title + "\n\n") {}

Result<Report> Report::create(std::string dir, std::string title) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir, ec))
    return Status::IOError(fmt::format("{}: cannot create the report's directory: {}", dir,
                                       ec ? ec.message() : "not a directory"));
  return Report(std::move(dir), std::move(title));
}

std::string Report::path(std::string_view name) const {
  return (std::filesystem::path(dir_) / std::string(name)).string();
}

void Report::heading(std::string_view text) { markdown_ += fmt::format("## {}\n\n", text); }

void Report::text(std::string_view markdown) {
  markdown_ += markdown;
  if (!markdown_.ends_with("\n")) markdown_ += "\n";
  markdown_ += "\n";
}

void Report::table(const Table& t, std::size_t max_rows) { text(t.markdown(max_rows)); }

Status Report::write_csv(std::string_view name, const Table& t) const {
  return write_file(path(name), t.csv());
}

Status Report::write_text(std::string_view name, std::string_view text) const {
  return write_file(path(name), std::string(text));
}

void Report::plot(PlotSpec spec) {
  markdown_ += fmt::format("![{}]({})\n\n", spec.title.empty() ? spec.file : spec.title, spec.file);
  if (!spec.caption.empty()) text(spec.caption);
  plots_.push_back(std::move(spec));
}

Status Report::finish(bool plots) {
  std::string md = markdown_;
  if (plots && !plots_.empty()) {
    nlohmann::json all = nlohmann::json::array();
    for (const PlotSpec& p : plots_) all.push_back(to_json(p));
    if (Status s = write_file(path("plots.json"), all.dump(1) + "\n"); !s.ok()) return s;
    // The script is written next to the report so that a user can redraw
    // the figures later with `python3 plot.py plots.json`.
    const std::string script(report_script("plot.py").value_or(""));
    if (Status s = write_file(path("plot.py"), script); !s.ok()) return s;
    // Absolute: the command changes directory before it writes the log.
    std::error_code abs_ec;
    const std::string log = std::filesystem::absolute(path(".plot.log"), abs_ec).string();
    const std::string cmd = fmt::format("cd {} && {} plot.py plots.json > {} 2>&1", sh_quote(dir_),
                                        sh_quote(python_interpreter()), sh_quote(log));
    const int rc = std::system(cmd.c_str());
    std::error_code ec;
    drawn_ = rc == 0;
    if (rc == 0) {
      std::filesystem::remove(log, ec);
    } else {
      std::string why;
      {
        std::ifstream in(log);
        std::getline(in, why, '\0');
      }
      md += fmt::format(
          "**The plots were not drawn**: `{} plot.py plots.json` failed (the log is in "
          ".plot.log). Every number is in the CSVs; rerun that command in this directory once "
          "matplotlib is installed.\n\n",
          python_interpreter());
      if (why.find("No module named") == std::string::npos &&
          why.find("not found") == std::string::npos) {
        if (Status s = write_file(path("report.md"), md); !s.ok()) return s;
        return Status::IOError(
            fmt::format("{}: drawing the plots failed: {}", dir_, why.substr(0, 600)));
      }
    }
  } else if (!plots && !plots_.empty()) {
    md += "(The plots were not drawn for this run: the figures' data are in the CSVs.)\n";
  }
  return write_file(path("report.md"), md);
}

}  // namespace horde
