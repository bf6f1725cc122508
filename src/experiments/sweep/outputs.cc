// The sweep's summary (each setting over its runs, each learner's best
// setting) and its output files: results.csv, the per-setting tables, the
// plots' CSVs, sweep.toml and report.md (sweep_internal.h, docs/sweeps.md).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "experiments/common.h"
#include "experiments/sweep/sweep_internal.h"
#include "horde/report/report.h"
#include "horde/util/atomic_file.h"

namespace horde::sweep_internal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- summaries -------------------------------------------------------------------------

bool all_finite(const CellRows& rows) {
  for (double v : rows.values)
    if (!std::isfinite(v)) return false;
  return true;
}

// The thesis' asymptotic value: the mean of the first metric over the last
// round(tail_fraction * rows) rows, at least one.
double asymptotic(const CellRows& rows, double tail_fraction) {
  const std::size_t n = rows.size();
  const auto tail = static_cast<std::size_t>(std::clamp<long long>(
      std::llround(tail_fraction * static_cast<double>(n)), 1, static_cast<long long>(n)));
  double s = 0.0;
  for (std::size_t i = n - tail; i < n; ++i) s += rows.metric(i, 0);
  return s / static_cast<double>(tail);
}

}  // namespace

Grouped summarise(const std::vector<SweepCell>& cells, const std::vector<CellRows>& rows,
                  const SweepTask& task) {
  Grouped g;
  std::unordered_map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    auto [it, added] = index.emplace(cells[i].setting(), g.settings.size());
    if (added) {
      g.settings.push_back(SweepSetting{.learner = cells[i].learner, .params = cells[i].params});
      g.cells.push_back({});
    }
    g.cells[it->second].push_back(i);
  }
  for (std::size_t s = 0; s < g.settings.size(); ++s) {
    SweepSetting& st = g.settings[s];
    std::vector<double> asym;
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i : g.cells[s]) {
      asym.push_back(asymptotic(rows[i], task.tail_fraction));
      for (std::size_t k = 0; k < rows[i].size(); ++k) sum += rows[i].metric(k, 0);
      n += rows[i].size();
      if (!all_finite(rows[i])) st.diverged = true;
    }
    st.runs = g.cells[s].size();
    st.asymptotic = experiments::mean(asym);
    st.asymptotic_stderr = experiments::standard_error(asym);
    st.mean = sum / static_cast<double>(n);
  }
  return g;
}

namespace {

double param_of(const SweepSetting& s, std::string_view name) {
  for (const auto& [n, v] : s.params)
    if (n == name) return v;
  return kNaN;
}

bool better(const SweepTask& task, double a, double b) {
  return task.lower_is_better ? a < b : a > b;
}

// NaN-aware equality of facet values (a learner without the facet has NaN).
bool same_value(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

}  // namespace

std::vector<SweepResult::Best> choose_best(const SweepSpec& spec, const SweepTask& task,
                                           const std::vector<SweepSetting>& settings) {
  std::vector<SweepResult::Best> best;
  for (std::size_t s = 0; s < settings.size(); ++s) {
    const SweepSetting& st = settings[s];
    if (st.diverged) continue;  // never the best, however low its numbers
    const double facet = spec.facet.empty() ? kNaN : param_of(st, spec.facet);
    auto it = std::find_if(best.begin(), best.end(), [&](const SweepResult::Best& b) {
      return b.learner == st.learner && same_value(b.facet_value, facet);
    });
    if (it == best.end())
      best.push_back({st.learner, facet, s});
    else if (better(task, st.asymptotic, settings[it->setting].asymptotic))
      it->setting = s;
  }
  // Learner order of the spec, then ascending facet values.
  auto learner_rank = [&](const std::string& name) {
    for (std::size_t k = 0; k < spec.learners.size(); ++k)
      if (spec.learners[k].algorithm == name) return k;
    return spec.learners.size();
  };
  std::stable_sort(best.begin(), best.end(), [&](const auto& a, const auto& b) {
    const std::size_t ra = learner_rank(a.learner), rb = learner_rank(b.learner);
    if (ra != rb) return ra < rb;
    // NaN (a learner without the facet) after every value.
    if (std::isnan(a.facet_value) || std::isnan(b.facet_value))
      return !std::isnan(a.facet_value) && std::isnan(b.facet_value);
    return a.facet_value < b.facet_value;
  });
  return best;
}

namespace {

// ---- output files ----------------------------------------------------------------------

// Every parameter name of the sweep, in order of first appearance.
std::vector<std::string> param_names(const SweepSpec& spec) {
  std::vector<std::string> names;
  for (const SweepLearner& l : spec.learners)
    for (const auto& [n, unused] : l.grid)
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  return names;
}

std::string setting_params(const SweepSetting& s) {
  std::string out;
  for (const auto& [n, v] : s.params) out += fmt::format("{}{}={}", out.empty() ? "" : " ", n, v);
  return out;
}

// results.csv streams: a sweep of many cells would not fit a Table. A
// parameter a learner does not have is an empty field.
Status write_results(const fs::path& path, const SweepTask& task,
                     const std::vector<std::string>& params, const std::vector<SweepCell>& cells,
                     const std::vector<CellRows>& rows) {
  Result<AtomicFile> file = AtomicFile::create(path.string());
  if (!file.ok()) return file.status();
  AtomicFile& out = file.value();
  std::string buf = "learner";
  for (const std::string& p : params) buf += "," + p;
  buf += ",run," + task.x_name;
  for (const std::string& m : task.metrics) buf += "," + m;
  buf += '\n';
  for (std::size_t i = 0; i < cells.size(); ++i) {
    std::string prefix = cells[i].learner;
    for (const std::string& p : params) {
      const double v = cells[i].param(p);
      prefix += ',';
      if (!std::isnan(v)) prefix += num(v);
    }
    prefix += fmt::format(",{}", cells[i].run);
    for (std::size_t k = 0; k < rows[i].size(); ++k) {
      buf += prefix;
      for (double v : rows[i].row(k)) {
        buf += ',';
        buf += num(v);
      }
      buf += '\n';
    }
    if (buf.size() > (1u << 20)) {
      if (Status s = out.write(buf); !s.ok()) return s;
      buf.clear();
    }
  }
  if (Status s = out.write(buf); !s.ok()) return s;
  return out.commit();
}

Table::Cell param_cell(double v) {
  if (std::isnan(v)) return std::string();
  return v;
}

Table settings_table(const std::vector<std::string>& params,
                     const std::vector<SweepSetting>& settings) {
  std::vector<std::string> cols = {"learner", "params"};
  cols.insert(cols.end(), params.begin(), params.end());
  for (const char* c : {"runs", "asymptotic", "asymptotic_stderr", "mean", "diverged"})
    cols.emplace_back(c);
  Table t(cols);
  for (const SweepSetting& s : settings) {
    std::vector<Table::Cell> row = {s.learner, setting_params(s)};
    for (const std::string& p : params) row.push_back(param_cell(param_of(s, p)));
    row.push_back(static_cast<std::int64_t>(s.runs));
    row.push_back(s.asymptotic);
    row.push_back(s.asymptotic_stderr);
    row.push_back(s.mean);
    row.push_back(static_cast<std::int64_t>(s.diverged ? 1 : 0));
    t.add(std::move(row));
  }
  return t;
}

Table best_table(const SweepSpec& spec, const std::vector<std::string>& params,
                 const std::vector<SweepSetting>& settings,
                 const std::vector<SweepResult::Best>& best) {
  std::vector<std::string> cols = {"learner", "facet", "params"};
  cols.insert(cols.end(), params.begin(), params.end());
  for (const char* c : {"runs", "asymptotic", "asymptotic_stderr", "mean"}) cols.emplace_back(c);
  Table t(cols);
  for (const SweepResult::Best& b : best) {
    const SweepSetting& s = settings[b.setting];
    std::vector<Table::Cell> row = {
        s.learner, spec.facet.empty() ? Table::Cell(std::string()) : param_cell(b.facet_value),
        setting_params(s)};
    for (const std::string& p : params) row.push_back(param_cell(param_of(s, p)));
    row.push_back(static_cast<std::int64_t>(s.runs));
    row.push_back(s.asymptotic);
    row.push_back(s.asymptotic_stderr);
    row.push_back(s.mean);
    t.add(std::move(row));
  }
  return t;
}

// The facet values the plots are drawn for, ascending; one NaN without a facet.
std::vector<double> facet_values(const SweepSpec& spec, const std::vector<SweepSetting>& settings) {
  std::vector<double> v;
  if (spec.facet.empty()) return {kNaN};
  for (const SweepSetting& s : settings) {
    const double f = param_of(s, spec.facet);
    if (!std::isnan(f) && std::find(v.begin(), v.end(), f) == v.end()) v.push_back(f);
  }
  std::sort(v.begin(), v.end());
  return v;
}

// The facet values a best entry's lines belong to: its own, or every one
// for a learner that does not have the facet (it is the same at each).
std::vector<double> drawn_at(double facet, const std::vector<double>& facets) {
  if (std::isnan(facet)) return facets;
  return {facet};
}

Table::Cell facet_cell(double f) { return param_cell(f); }

// curves.csv: learner, facet, x, mean, stderr of the best setting's first
// metric over runs, per evaluation point (the runs' shortest length).
Table curves_table(const std::vector<SweepResult::Best>& best, const Grouped& g,
                   const std::vector<CellRows>& rows, const std::vector<double>& facets) {
  Table t({"learner", "facet", "x", "mean", "stderr"});
  for (const SweepResult::Best& b : best) {
    const std::vector<std::size_t>& cs = g.cells[b.setting];
    std::size_t n = rows[cs[0]].size();
    for (std::size_t c : cs) n = std::min(n, rows[c].size());
    for (double f : drawn_at(b.facet_value, facets)) {
      for (std::size_t i = 0; i < n; ++i) {
        std::vector<double> v;
        for (std::size_t c : cs) v.push_back(rows[c].metric(i, 0));
        t.add({b.learner, facet_cell(f), rows[cs[0]].x(i), experiments::mean(v),
               experiments::standard_error(v)});
      }
    }
  }
  return t;
}

// sensitivity.csv: per learner, facet value and alpha, the best asymptotic
// value over the other parameters (NaN where every such setting diverged).
Table sensitivity_table(const SweepSpec& spec, const SweepTask& task,
                        const std::vector<SweepSetting>& settings,
                        const std::vector<double>& facets) {
  Table t({"learner", "facet", "alpha", "asymptotic", "stderr", "diverged", "setting"});
  struct Point {
    std::string learner;
    double facet, alpha;
    std::optional<std::size_t> best;
  };
  std::vector<Point> points;
  for (std::size_t s = 0; s < settings.size(); ++s) {
    const SweepSetting& st = settings[s];
    const double alpha = param_of(st, "alpha");
    if (std::isnan(alpha)) continue;
    const double facet = spec.facet.empty() ? kNaN : param_of(st, spec.facet);
    auto it = std::find_if(points.begin(), points.end(), [&](const Point& p) {
      return p.learner == st.learner && same_value(p.facet, facet) && p.alpha == alpha;
    });
    if (it == points.end()) {
      points.push_back({st.learner, facet, alpha, std::nullopt});
      it = points.end() - 1;
    }
    if (!st.diverged && (!it->best || better(task, st.asymptotic, settings[*it->best].asymptotic)))
      it->best = s;
  }
  for (const Point& p : points) {
    for (double f : drawn_at(p.facet, facets)) {
      if (p.best) {
        const SweepSetting& st = settings[*p.best];
        t.add({p.learner, facet_cell(f), p.alpha, st.asymptotic, st.asymptotic_stderr,
               std::int64_t{0}, st.learner + " " + setting_params(st)});
      } else {
        t.add({p.learner, facet_cell(f), p.alpha, kNaN, kNaN, std::int64_t{1}, std::string()});
      }
    }
  }
  return t;
}

// The sweep as TOML, every value list written out: what sweep.toml holds
// when the original text is not at hand or differs from what was run.
std::string spec_toml(const SweepSpec& spec) {
  std::string out =
      fmt::format("task = \"{}\"\nruns = {}\nseed = {}\n", spec.task, spec.runs, spec.seed);
  if (!spec.facet.empty()) out += fmt::format("facet = \"{}\"\n", spec.facet);
  for (const SweepLearner& l : spec.learners) {
    out += fmt::format("\n[[learner]]\nalgorithm = \"{}\"\n", l.algorithm);
    for (const auto& [name, values] : l.grid) {
      std::string list;
      for (double v : values) list += fmt::format("{}{}", list.empty() ? "" : ", ", v);
      out += fmt::format("{} = [{}]\n", name, list);
    }
  }
  return out;
}

// The text of the sweep file, when it can be found (on disk, or shipped in
// the binary) and says exactly what was run; else the regenerated spec.
std::string spec_text(const SweepSpec& spec) {
  if (spec.user != nullptr) {
    // A user sweep is its file: the horde and source it names are not
    // written out again.
    std::error_code ec;
    std::ifstream in(spec.file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    if (in && fs::is_regular_file(spec.file, ec)) return s.str();
    // A shipped sweep named on the command line, with or without ".toml".
    const std::string base = fs::path(spec.file).filename().string();
    for (const std::string& name : {base, base + ".toml"}) {
      Result<std::string> shipped = experiments::shipped_text(name);
      if (shipped.ok()) return std::move(shipped).value();
    }
    return fmt::format("# The user sweep {} (its text could not be read back)\n", spec.file);
  }
  const std::string regenerated = spec_toml(spec);
  std::optional<std::string> original;
  std::error_code ec;
  if (!spec.file.empty() && fs::is_regular_file(spec.file, ec)) {
    std::ifstream in(spec.file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    if (in) original = s.str();
  }
  if (!original && !spec.file.empty()) {
    Result<std::string> shipped =
        experiments::shipped_text(fs::path(spec.file).filename().string());
    if (shipped.ok()) original = std::move(shipped).value();
  }
  if (original) {
    Result<SweepSpec> again = parse_sweep_file(*original, spec.file);
    if (again.ok() && spec_toml(again.value()) == regenerated) return *original;
  }
  return fmt::format("# The sweep as run{}: every value list written out.\n{}",
                     spec.file.empty() ? "" : " (from " + spec.file + ")", regenerated);
}

std::string facet_suffix(const SweepSpec& spec, double f) {
  if (std::isnan(f)) return "";
  return fmt::format("-{}-{}", spec.facet, f);
}

std::string facet_title(const SweepSpec& spec, double f) {
  if (std::isnan(f)) return "";
  return fmt::format(", {} = {}", spec.facet, f);
}

// A user sweep's sensitivity.csv: the metric of each setting against its
// value of the x axis, one line per value of the other axes (the horde's
// name when there are none), with the standard error over runs.
Table user_sensitivity_table(const SweepSpec& spec, const std::vector<SweepSetting>& settings) {
  const UserSweep& u = *spec.user;
  Table t({"line", "x", "value", "stderr", "diverged", "setting"});
  for (const SweepSetting& st : settings) {
    std::string line;
    for (const auto& [n, v] : st.params)
      if (n != u.x) line += fmt::format("{}{}={}", line.empty() ? "" : " ", n, v);
    if (line.empty()) line = st.learner;
    t.add({line, param_of(st, u.x), st.diverged ? kNaN : st.asymptotic,
           st.diverged ? kNaN : st.asymptotic_stderr, std::int64_t{st.diverged ? 1 : 0},
           setting_params(st)});
  }
  return t;
}

void declare_user_plots(Report& report, const SweepSpec& spec, const SweepTask& task,
                        const std::vector<SweepSetting>& settings) {
  const UserSweep& u = *spec.user;
  bool positive = true, several = false;
  double first = kNaN;
  for (const SweepSetting& st : settings) {
    const double x = param_of(st, u.x);
    positive = positive && x > 0.0;
    if (std::isnan(first)) first = x;
    several = several || x != first;
  }
  const std::string what =
      fmt::format("{} of {}", task.metrics[0] == "nrmse" ? "NRMSE" : "greedy score", u.demons);
  report.plot(
      {.file = "sensitivity.png",
       .title = fmt::format("Sensitivity of the {} to {}", what, u.x),
       .xlabel = u.x,
       .ylabel = fmt::format("{}{}", u.judged.size() > 1 ? "median " : "", what),
       .series = {{.csv = "sensitivity.csv",
                   .x = "x",
                   .y = "value",
                   .label = "",
                   .yerr = "stderr",
                   .where = {},
                   .split_by = "line",
                   .style = "errorbar"}},
       .logx = positive && several,
       .caption = fmt::format(
           "The {} (the median over the {} judged demon{}, {}) at each {}, mean over {} run{} "
           "with standard-error bars; one line per value of the other axes. Settings where a "
           "judged demon diverged are left out (sensitivity.csv marks them).",
           what, u.judged.size(), u.judged.size() == 1 ? "" : "s",
           task.metrics[0] == "greedy_score" ? "by greedy rollouts"
           : u.rollout                       ? "by rollouts"
                                             : "by counted online returns",
           u.x, spec.runs, spec.runs == 1 ? "" : "s")});
}

void declare_plots(Report& report, const SweepSpec& spec, const SweepTask& task,
                   const std::vector<double>& facets, bool has_alpha) {
  for (double f : facets) {
    std::vector<std::string> where;
    if (!std::isnan(f)) where.push_back(fmt::format("facet={}", f));
    report.plot(
        {.file = fmt::format("curves{}.png", facet_suffix(spec, f)),
         .title = fmt::format("Learning curves{} (best setting per learner)", facet_title(spec, f)),
         .xlabel = task.x_name,
         .ylabel = task.metrics[0],
         .series = {{.csv = "curves.csv",
                     .x = "x",
                     .y = "mean",
                     .label = "",
                     .yerr = "stderr",
                     .where = where,
                     .split_by = "learner"}},
         .caption = fmt::format("The {} of each learner's best setting{}, mean over {} "
                                "run{} with a standard-error band (curves.csv).",
                                task.metrics[0], facet_title(spec, f), spec.runs,
                                spec.runs == 1 ? "" : "s")});
    if (!has_alpha) continue;
    report.plot({.file = fmt::format("sensitivity{}.png", facet_suffix(spec, f)),
                 .title = fmt::format("Step-size sensitivity{}", facet_title(spec, f)),
                 .xlabel = "alpha",
                 .ylabel = fmt::format("asymptotic {}", task.metrics[0]),
                 .series = {{.csv = "sensitivity.csv",
                             .x = "alpha",
                             .y = "asymptotic",
                             .label = "",
                             .yerr = "stderr",
                             .where = where,
                             .split_by = "learner"}},
                 .logx = true,
                 .caption = fmt::format("The asymptotic {} at each alpha, best over the other "
                                        "parameters{}; step sizes where every setting diverged "
                                        "are left out (sensitivity.csv marks them).",
                                        task.metrics[0], facet_title(spec, f))});
  }
}

// report.md of a user sweep: one value per cell, so no learning curves.
Status write_user_report(Report& report, const SweepSpec& spec, const SweepTask& task,
                         const SweepOptions& options, const Grouped& g, const SweepResult& result,
                         const Table& best, std::size_t diverged) {
  report.text(fmt::format(
      "{}.\n\nSweep file `{}`: {} settings, {} run{} (seeds {} .. {}), {} cells ({} computed by "
      "this call, {} reused from `cells/`), {:.1f} s wall. Each cell is one run of a fresh "
      "horde with the setting's parameters; its value is the {} ({} is better). {} of {} "
      "settings diverged (a judged demon froze) and are never chosen.",
      task.description, spec.file, g.settings.size(), spec.runs, spec.runs == 1 ? "" : "s",
      spec.seed, spec.seed + spec.runs - 1, result.cells, result.computed, result.reused,
      result.wall_seconds, task.metrics[0], task.lower_is_better ? "lower" : "higher", diverged,
      g.settings.size()));
  report.heading("Best setting");
  report.table(best);
  report.heading("Figures");
  declare_user_plots(report, spec, task, g.settings);
  report.heading("Files");
  report.text(
      "- `results.csv`: one row per cell: the horde, each axis, run, step (the run's steps), " +
      task.metrics[0] +
      ".\n"
      "- `settings.csv`: one row per setting: its mean over runs (`asymptotic`) and standard "
      "error, whether it diverged.\n"
      "- `best.csv`: the best setting; `sensitivity.csv`: what the figure draws.\n"
      "- `sweep.toml`: the sweep file; `cells/`: one file per cell, reused on restart.");
  return report.finish(options.plots);
}

}  // namespace

Status write_outputs(const SweepSpec& spec, const SweepTask& task, const SweepOptions& options,
                     const std::vector<SweepCell>& cells, const std::vector<CellRows>& rows,
                     const Grouped& g, const SweepResult& result) {
  const std::vector<std::string> params = param_names(spec);
  const fs::path dir = options.out_dir;
  if (Status s = write_results(dir / "results.csv", task, params, cells, rows); !s.ok()) return s;
  // Absolute: Report::finish runs the plot script from inside the directory.
  std::error_code ec;
  const fs::path absolute = fs::absolute(dir, ec);
  Result<Report> made =
      Report::create(ec ? dir.string() : absolute.string(), fmt::format("Sweep: {}", task.name));
  if (!made.ok()) return made.status();
  Report& report = made.value();
  const std::vector<double> facets = facet_values(spec, g.settings);
  const Table settings = settings_table(params, g.settings);
  const Table best = best_table(spec, params, g.settings, result.best);
  const Table curves = curves_table(result.best, g, rows, facets);
  const Table sensitivity = spec.user != nullptr
                                ? user_sensitivity_table(spec, g.settings)
                                : sensitivity_table(spec, task, g.settings, facets);
  const std::pair<const char*, const Table*> csvs[] = {{"settings.csv", &settings},
                                                       {"best.csv", &best},
                                                       {"curves.csv", &curves},
                                                       {"sensitivity.csv", &sensitivity}};
  for (const auto& [name, table] : csvs)
    if (Status s = report.write_csv(name, *table); !s.ok()) return s;
  if (Status s = write_file_atomically((dir / "sweep.toml").string(), spec_text(spec)); !s.ok())
    return s;

  std::size_t diverged = 0;
  for (const SweepSetting& s : g.settings) diverged += s.diverged ? 1 : 0;
  if (spec.user != nullptr)
    return write_user_report(report, spec, task, options, g, result, best, diverged);
  report.text(fmt::format(
      "{}\n\nTask `{}`{}: {} learners, {} settings, {} run{}, {} cells ({} computed by this call, "
      "{} reused from `cells/`), {:.1f} s wall. Settings are ranked by their asymptotic {} (the "
      "mean of the last {:g} % of its evaluation points, averaged over runs; {} is better). "
      "{} of {} settings diverged (a non-finite metric in some run) and are never chosen.",
      task.description, task.name, options.quick ? ", quick mode" : "", spec.learners.size(),
      g.settings.size(), spec.runs, spec.runs == 1 ? "" : "s", result.cells, result.computed,
      result.reused, result.wall_seconds, task.metrics[0], 100.0 * task.tail_fraction,
      task.lower_is_better ? "lower" : "higher", diverged, g.settings.size()));
  report.heading("Best settings");
  report.table(best);
  report.heading("Figures");
  declare_plots(report, spec, task, facets,
                std::find(params.begin(), params.end(), "alpha") != params.end());
  report.heading("Files");
  report.text(
      "- `results.csv`: one row per cell and evaluation point: learner, each parameter (empty "
      "where the learner has none), run, " +
      task.x_name +
      ", the metrics.\n"
      "- `settings.csv`: one row per setting: its asymptotic value and standard error over runs, "
      "its mean over runs and points, whether it diverged.\n"
      "- `best.csv`: the best setting of each learner" +
      std::string(spec.facet.empty() ? "" : " at each " + spec.facet) +
      ".\n"
      "- `curves.csv`, `sensitivity.csv`: what the figures draw.\n"
      "- `sweep.toml`: the sweep that was run; `cells/`: one file per cell, reused on restart.");
  return report.finish(options.plots);
}

}  // namespace horde::sweep_internal
