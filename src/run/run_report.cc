#include "horde/run/run_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "horde/report/report.h"
#include "horde/run/evaluation.h"
#include "horde/run/observers.h"
#include "horde/run/runner.h"

namespace horde {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::uint64_t kWindow = 600;  // predictions.png: the last steps of the run

std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// A number as demons.csv holds it (6 significant digits), and read back: the
// report's tables are computed from the file's numbers, so that they can be
// recomputed from it.
std::string g6(double v) { return fmt::format("{:.6g}", v); }
double as_written(double v) { return std::strtod(g6(v).c_str(), nullptr); }

// A table cell of report.md: 3 significant digits, "-" for no number.
std::string cell(double v) { return std::isnan(v) ? "-" : fmt::format("{:.3g}", v); }

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2.0;
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  long double sum = 0.0L;
  for (double x : v) sum += x;
  return static_cast<double>(sum / static_cast<long double>(v.size()));
}

// One demon's row of demons.csv, and the numbers the report reads from it.
struct DemonRow {
  std::string csv;
  double rmse = 0.0, nrmse = kNaN, final_nrmse = kNaN, mean_prediction = 0.0, mean_return = 0.0;
  std::uint64_t returns = 0;
  bool frozen = false;
  std::string evaluation;       // how it was judged, or why it was not
  double rollout_final = kNaN;  // with rollouts: the final NRMSE against them
  double rollout_floor = kNaN;  // with rollouts: a perfect predictor's NRMSE
};

// How a demon was judged, or why not (the report's table and the verdict).
std::string evaluation_of(const Horde& horde, std::size_t d) {
  const HordeSpec& spec = horde.spec();
  const DemonSpec& ds = spec.demons[d];
  const ReturnStats& r = horde.return_stats(d);
  if (horde.frozen(d)) return fmt::format("not evaluated: frozen at step {}", horde.frozen_at(d));
  if (!spec.engine.online_returns) return "not evaluated: online returns off";
  if (r.count == 0)
    return ds.kind == DemonSpec::Kind::kControl || ds.policy != spec.behaviour
               ? "not evaluated: no counted return (the behaviour never followed its target to "
                 "the end of a return)"
               : "not evaluated: no return completed";
  if (!std::isfinite(nrmse(r)))
    return r.count < 2 ? "not evaluated: one counted return"
                       : "not evaluated: constant returns (NRMSE undefined)";
  if (ds.kind == DemonSpec::Kind::kPrediction && ds.policy == spec.behaviour)
    return "counted returns (on-policy)";
  return ds.returns == OffPolicyReturn::kImportanceSampled
             ? "importance-sampled returns (off-policy)"
             : "counted returns (off-policy: only where the behaviour followed the target; "
               "biased to short returns)";
}

// The rollout evaluation as the report judges it: each demon's fixed
// normaliser, samples and final NRMSE, and the curves of the groups and of
// the control demons' greedy scores as CSV.
struct RolloutJudgement {
  std::vector<double> scale, samples, final_nrmse;  // (n_demons)
  std::string groups_csv;                           // evaluation_groups.csv
  std::vector<bool> group_has_line;                 // (n_groups)
  std::string scores_csv;                           // greedy_scores.csv
  std::vector<std::size_t> scored;                  // control demons with a score in some window
};

// The fewest rollout returns that judge a demon: its normaliser is the
// deviation of its returns, which a handful of states does not give (a run
// whose budget allowed two evaluation states would report NRMSEs of two
// samples).
constexpr double kMinRolloutReturns = 5.0;

// Why demon d is not judged by its rollouts ("" when it is).
std::string rollout_reason(const RolloutResults& ro, const RolloutJudgement& j, std::size_t d) {
  if (d < ro.reasons.size() && !ro.reasons[d].empty()) return ro.reasons[d];
  if (j.samples[d] < 1.0) return "no rollout return";
  if (j.samples[d] < kMinRolloutReturns)
    return fmt::format("fewer than {:.0f} rollout returns ({:.0f})", kMinRolloutReturns,
                       j.samples[d]);
  if (!std::isfinite(j.scale[d])) return "constant returns (NRMSE undefined)";
  return "";
}

// How a demon was judged when the run had rollouts: by them, else by its
// counted returns (saying why not by rollout), else why not at all.
std::string rollout_evaluation_of(const Horde& horde, const RolloutResults& ro,
                                  const RolloutJudgement& j, std::size_t d) {
  if (horde.frozen(d)) return fmt::format("not evaluated: frozen at step {}", horde.frozen_at(d));
  const std::string why = rollout_reason(ro, j, d);
  if (why.empty()) return "rollout";
  const std::string counted = evaluation_of(horde, d);
  if (counted.rfind("not evaluated: ", 0) != 0) return counted + "; not by rollout: " + why;
  return "not evaluated: " + why;
}

DemonRow demon_row(const Horde& horde, const GroupErrors& groups, std::size_t d,
                   const RolloutResults* ro, const RolloutJudgement* j) {
  const DemonSpec& ds = horde.spec().demons[d];
  const ReturnStats& r = horde.return_stats(d);
  const double var = r.mean_return_sq - r.mean_return * r.mean_return;
  const double nr = nrmse(r);
  DemonRow row;
  const double fin = groups.final_nrmse(d);
  row.evaluation = ro ? rollout_evaluation_of(horde, *ro, *j, d) : evaluation_of(horde, d);
  std::string rollout_cells;
  if (ro) {
    const double rf = row.evaluation == "rollout" ? j->final_nrmse[d] : kNaN;
    const double score = d < ro->greedy_scores.size() ? ro->greedy_scores[d] : kNaN;
    const double floor =
        row.evaluation == "rollout" && ro->curves != nullptr && d < ro->curves->n_demons
            ? ro->curves->floor(d)
            : kNaN;
    rollout_cells =
        fmt::format("{:.0f},{},{},{},", j->samples[d], std::isfinite(rf) ? g6(rf) : std::string(),
                    std::isfinite(floor) ? g6(floor) : std::string(),
                    std::isfinite(score) ? g6(score) : std::string());
    row.rollout_final = std::isfinite(rf) ? as_written(rf) : kNaN;
    row.rollout_floor = std::isfinite(floor) ? as_written(floor) : kNaN;
  }
  row.csv = fmt::format(
      "{},{},{},{},{},{},{},{},{},{},{},{},{},{}{}\n", ds.name, groups.group_of(d),
      ds.kind == DemonSpec::Kind::kControl ? "control" : "prediction", ds.learner.algorithm,
      r.count, g6(std::sqrt(r.mse)), std::isfinite(nr) ? g6(nr) : std::string(), g6(r.mean_return),
      g6(std::sqrt(std::max(0.0, var))), g6(r.mean_prediction), g6(r.mean_error),
      horde.frozen(d) ? std::to_string(horde.frozen_at(d)) : std::string(),
      std::isfinite(fin) ? g6(fin) : std::string(), rollout_cells, csv_quote(row.evaluation));
  row.final_nrmse = std::isfinite(fin) ? as_written(fin) : kNaN;
  row.rmse = as_written(std::sqrt(r.mse));
  row.nrmse = std::isfinite(nr) ? as_written(nr) : kNaN;
  row.mean_prediction = as_written(r.mean_prediction);
  row.mean_return = as_written(r.mean_return);
  row.returns = r.count;
  row.frozen = horde.frozen(d);
  return row;
}

// One line on how the demons were judged: "1099 demons: 1061 evaluated by
// counted returns, median final NRMSE 0.31; 3 frozen; 35 not evaluated (...)".
std::string verdict_line(const std::vector<DemonRow>& rows) {
  std::vector<double> fin;
  std::size_t evaluated = 0, frozen = 0;
  std::map<std::string, std::size_t> why;
  for (const DemonRow& r : rows) {
    if (r.frozen) {
      ++frozen;
    } else if (r.evaluation.rfind("not evaluated: ", 0) == 0) {
      std::string reason = r.evaluation.substr(15);
      reason = reason.substr(0, reason.find(" ("));
      ++why[reason];
    } else {
      ++evaluated;
      if (std::isfinite(r.final_nrmse)) fin.push_back(r.final_nrmse);
    }
  }
  std::string line =
      fmt::format("{} demons: {} evaluated by their returns", rows.size(), evaluated);
  if (!fin.empty()) line += fmt::format(", median final NRMSE {:.3g}", median(fin));
  if (frozen > 0) line += fmt::format("; {} frozen", frozen);
  for (const auto& [reason, n] : why) line += fmt::format("; {} {}", n, reason);
  return line;
}

// The verdict when the run had rollouts: "1099 demons: 1061 evaluated by
// rollout (300 evaluation states), median final NRMSE 0.31; 3 frozen; 20 by counted returns only,
// median final NRMSE 0.52; 15 constant returns".
std::string rollout_verdict_line(const std::vector<DemonRow>& rows, std::uint64_t states) {
  std::vector<double> fin, fin_counted;
  std::size_t by_rollout = 0, by_counted = 0, frozen = 0;
  std::map<std::string, std::size_t> why;
  for (const DemonRow& r : rows) {
    if (r.frozen) {
      ++frozen;
    } else if (r.evaluation == "rollout") {
      ++by_rollout;
      if (std::isfinite(r.rollout_final)) fin.push_back(r.rollout_final);
    } else if (r.evaluation.rfind("not evaluated: ", 0) == 0) {
      // "every rollout (3) cut at the horizon of 50 steps": the reason
      // without its particulars, so that demons share it.
      std::string reason;
      for (std::size_t i = 0, depth = 0; i < r.evaluation.size() - 15; ++i) {
        const char ch = r.evaluation[15 + i];
        if (ch == '(') ++depth;
        if (depth == 0) reason += ch;
        if (ch == ')' && depth > 0) --depth;
      }
      for (std::size_t at; (at = reason.find("  ")) != std::string::npos;) reason.erase(at, 1);
      while (!reason.empty() && reason.back() == ' ') reason.pop_back();
      if (reason.rfind("its ", 0) == 0) reason = reason.substr(4);  // "its rollout returns ..."
      ++why[reason];
    } else {
      ++by_counted;
      if (std::isfinite(r.final_nrmse)) fin_counted.push_back(r.final_nrmse);
    }
  }
  std::string line = fmt::format("{} demons: {} evaluated by rollout ({} evaluation state{})",
                                 rows.size(), by_rollout, states, states == 1 ? "" : "s");
  if (!fin.empty()) line += fmt::format(", median final NRMSE {:.3g}", median(fin));
  if (frozen > 0) line += fmt::format("; {} frozen", frozen);
  if (by_counted > 0) {
    line += fmt::format("; {} by counted returns only", by_counted);
    if (!fin_counted.empty())
      line += fmt::format(", median final NRMSE {:.3g}", median(fin_counted));
  }
  for (const auto& [reason, n] : why) line += fmt::format("; {} {}", n, reason);
  return line;
}

// run.json's facts as the first table of report.md, in this order.
std::string facts_markdown(const std::string& run_json) {
  const nlohmann::json j = nlohmann::json::parse(run_json, nullptr, /*allow_exceptions=*/false);
  std::string md = "| | |\n| --- | --- |\n";
  if (!j.is_object()) return md;
  for (const char* k : {"source", "horde_file", "seed", "time_step", "steps", "demons", "threads",
                        "seconds", "steps_per_second", "frozen", "skipped", "memory_bytes"}) {
    if (!j.contains(k)) continue;
    const nlohmann::json& v = j[k];
    std::string key = k;
    std::replace(key.begin(), key.end(), '_', ' ');
    std::string text = v.is_string()         ? v.get<std::string>()
                       : v.is_number_float() ? fmt::format("{:.4g}", v.get<double>())
                                             : v.dump();
    md += fmt::format("| {} | {} |\n", key, text);
  }
  return md;
}

constexpr const char* kExplanation =
    "Each demon's prediction y(S_t) is held against its actual return G_t, computed online once "
    "it is known (docs/online-returns.md). RMSE is the root mean squared error; NRMSE divides it "
    "by the standard deviation of the demon's returns, so 1 is as good as predicting the mean "
    "return and 0 is perfect. Off-policy demons count only returns along which the behaviour "
    "followed their target policy, so a '-' marks a group whose returns never counted: "
    "off-policy demons with long horizons when the behaviour rarely keeps to their policy that "
    "long, and control demons, whose greedy target it almost never follows. On a simulated "
    "robot every demon is also judged by rollouts of its own target policy (below, and "
    "docs/evaluation.md); on a log or a live robot, `--excursions POLICY` gives such returns "
    "for one policy's demons.";

// The returns file as plot.py reads it from the report's folder.
std::string relative_to(const std::string& path, const std::string& dir) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::weakly_canonical(path, ec);
  const std::filesystem::path d = std::filesystem::weakly_canonical(dir, ec);
  if (!ec && p.parent_path() == d) return p.filename().string();
  return std::filesystem::absolute(path, ec).string();
}

// Checks the curves against the horde (they come from outside: a
// mismatch is an error, never a read past their end) and judges each demon.
Result<RolloutJudgement> judge_rollouts(const Horde& horde, const GroupErrors& groups,
                                        const RolloutResults& ro) {
  if (ro.curves == nullptr) return Status::InvalidArgument("rollout evaluation: no curves");
  const EvaluationCurves& c = *ro.curves;
  const std::size_t n = horde.n_demons(), nw = c.window_end.size(), ng = groups.n_groups();
  if (c.n_demons != n || c.n.size() != nw * n || c.sse.size() != nw * n ||
      c.sum_ret.size() != nw * n || c.sum_ret2.size() != nw * n || c.total_n.size() != n ||
      c.total_ret.size() != n || c.total_ret2.size() != n)
    return Status::InvalidArgument(fmt::format(
        "rollout evaluation: curves of {} demons over {} windows (arrays of {}, {}, {}, {} and "
        "totals of {}) for a horde of {} demons; expected arrays of windows x demons",
        c.n_demons, nw, c.n.size(), c.sse.size(), c.sum_ret.size(), c.sum_ret2.size(),
        c.total_n.size(), n));
  RolloutJudgement j;
  j.scale.assign(n, kNaN);
  j.samples.assign(n, 0.0);
  j.final_nrmse.assign(n, kNaN);
  for (std::size_t d = 0; d < n; ++d) {
    j.scale[d] = c.normaliser(d);
    j.samples[d] = c.total_n[d];
  }
  // The group curves, as GroupErrors::finish() makes them from counted returns.
  j.groups_csv = "step,group,label,samples,rmse,nrmse,median_nrmse\n";
  j.group_has_line.assign(ng, false);
  std::vector<double> samples(ng), rmse(ng), nr(ng);
  std::vector<std::size_t> n_rmse(ng), n_nr(ng);
  std::vector<std::vector<double>> each(ng);  // the demons' NRMSE, for the median
  for (std::size_t w = 0; w < nw; ++w) {
    for (std::vector<double>& e : each) e.clear();
    std::fill(samples.begin(), samples.end(), 0.0);
    std::fill(rmse.begin(), rmse.end(), 0.0);
    std::fill(nr.begin(), nr.end(), 0.0);
    std::fill(n_rmse.begin(), n_rmse.end(), 0);
    std::fill(n_nr.begin(), n_nr.end(), 0);
    for (std::size_t d = 0; d < n; ++d) {
      const double k = c.n[w * n + d];
      const std::size_t g = groups.group_of(d);
      samples[g] += k;
      if (k < 1.0 || horde.frozen(d)) continue;
      const double e = std::sqrt(std::max(0.0, c.sse[w * n + d]) / k);
      rmse[g] += e;
      ++n_rmse[g];
      if (std::isfinite(j.scale[d])) {
        nr[g] += e / j.scale[d];
        ++n_nr[g];
        each[g].push_back(e / j.scale[d]);
      }
    }
    for (std::size_t g = 0; g < ng; ++g) {
      if (samples[g] == 0.0) continue;
      if (n_nr[g] > 0) j.group_has_line[g] = true;
      j.groups_csv += fmt::format(
          "{},{},{},{:.0f},{:.6g},{},{}\n", c.window_end[w], g, csv_quote(groups.label(g)),
          samples[g], n_rmse[g] ? rmse[g] / static_cast<double>(n_rmse[g]) : 0.0,
          n_nr[g] ? fmt::format("{:.6g}", nr[g] / static_cast<double>(n_nr[g])) : std::string(),
          n_nr[g] ? fmt::format("{:.6g}", median(each[g])) : std::string());
    }
  }
  // Final NRMSE: the windows that end in the last 10 % of the run, and the last.
  for (std::size_t d = 0; d < n; ++d)
    if (!horde.frozen(d)) j.final_nrmse[d] = c.final_nrmse(d);
  // Control demons: the mean return of their greedy rollouts per window.
  j.scores_csv = "step,demon,samples,score\n";
  for (std::size_t d = 0; d < n; ++d) {
    const DemonSpec& ds = horde.spec().demons[d];
    if (ds.kind != DemonSpec::Kind::kControl) continue;
    bool any = false;
    for (std::size_t w = 0; w < nw; ++w) {
      const double k = c.n[w * n + d];
      if (k < 1.0) continue;
      any = true;
      j.scores_csv += fmt::format("{},{},{:.0f},{:.6g}\n", c.window_end[w], csv_quote(ds.name), k,
                                  c.sum_ret[w * n + d] / k);
    }
    if (any) j.scored.push_back(d);
  }
  return j;
}

// The panels of a figure of group curves: one per kind of group (on-policy
// groups, off-policy groups by target policy, demons alone in their group,
// control demons), in the order of the file, each of at most kLinesPerPanel
// groups that have a line, so that each line can be told from its legend.
struct GroupPanel {
  std::string title;
  std::vector<std::size_t> groups;
};
constexpr std::size_t kLinesPerPanel = 10;

std::vector<GroupPanel> group_panels(const Horde& horde, const GroupErrors& groups,
                                     const std::vector<bool>& has_line) {
  const HordeSpec& spec = horde.spec();
  const std::size_t ng = groups.n_groups();
  std::vector<std::size_t> first(ng, kNone), size(ng, 0);
  for (std::size_t d = 0; d < spec.demons.size(); ++d) {
    const std::size_t g = groups.group_of(d);
    if (first[g] == kNone) first[g] = d;
    ++size[g];
  }
  std::vector<std::string> keys;
  std::map<std::string, std::vector<std::size_t>> by;
  for (std::size_t g = 0; g < ng; ++g) {
    if (!has_line[g] || first[g] == kNone) continue;
    const DemonSpec& ds = spec.demons[first[g]];
    std::string key;
    if (ds.kind == DemonSpec::Kind::kControl)
      key = "control demons";
    else if (size[g] == 1)
      key = "demons alone in their group";
    else if (ds.policy == spec.behaviour)
      key = "on-policy groups";
    else
      key = ds.policy < spec.policies.size()
                ? fmt::format("off-policy groups, target policy {}", spec.policies[ds.policy].name)
                : std::string("off-policy groups");
    auto [it, fresh] = by.try_emplace(key);
    if (fresh) keys.push_back(key);
    it->second.push_back(g);
  }
  std::vector<GroupPanel> panels;
  for (const std::string& key : keys) {
    const std::vector<std::size_t>& gs = by[key];
    const std::size_t parts = (gs.size() + kLinesPerPanel - 1) / kLinesPerPanel;
    for (std::size_t p = 0; p < parts; ++p) {
      GroupPanel panel{.title = parts > 1 ? fmt::format("{} ({} of {})", key, p + 1, parts) : key,
                       .groups = {}};
      for (std::size_t i = p * kLinesPerPanel; i < std::min(gs.size(), (p + 1) * kLinesPerPanel);
           ++i)
        panel.groups.push_back(gs[i]);
      panels.push_back(std::move(panel));
    }
  }
  return panels;
}

// A figure of group curves from `csv` (step,group,label,...,nrmse), one
// panel per GroupPanel, each group's line smoothed over `smooth` windows.
PlotSpec group_figure(std::string file, std::string title, const std::string& csv,
                      const std::string& y, const std::string& ylabel,
                      const std::vector<GroupPanel>& panels, const GroupErrors& groups,
                      int smooth) {
  PlotSpec fig{.file = std::move(file),
               .title = std::move(title),
               .width = 14.0,
               .height = 2.9 * static_cast<double>(std::max<std::size_t>(1, panels.size()))};
  for (const GroupPanel& p : panels) {
    PlotSpec panel{.file = {},
                   .title = p.title,
                   .xlabel = "step",
                   .ylabel = ylabel,
                   .logy_if_wide = true,
                   .legend = "outside"};
    for (std::size_t g : p.groups)
      panel.series.push_back({.csv = csv,
                              .x = "step",
                              .y = y,
                              .label = groups.label(g),
                              .where = {fmt::format("group={}", g)},
                              .smooth = smooth});
    fig.panels.push_back(std::move(panel));
  }
  return fig;
}

// The smoothing of a curve of `windows` windows: a centred moving average
// over a few windows, none for a short curve.
int smoothing_for(std::size_t windows) { return windows >= 50 ? 5 : windows >= 15 ? 3 : 0; }

// Return lengths: the counted returns of off-policy demons in the returns
// file, against the lengths of their rollout returns when the run had them.
struct LengthHistograms {
  std::string csv;                     // return_lengths.csv
  std::vector<std::size_t> shown;      // demons drawn (at most kShown, one per group)
  std::vector<std::string> flagged;    // demons whose counted returns are mostly of length 1
  std::vector<std::string> flag_text;  // "time_to_obstacle (289 of 292)"
  bool reference = false;              // rollout lengths drawn
};
constexpr std::size_t kShownLengths = 6;

// The fields of one line of a CSV the run wrote (names never hold quotes
// but may be quoted when they hold commas).
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> f(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (ch == '"') {
      if (quoted && i + 1 < line.size() && line[i + 1] == '"') {
        f.back() += '"';
        ++i;
      } else {
        quoted = !quoted;
      }
    } else if (ch == ',' && !quoted) {
      f.emplace_back();
    } else if (ch != '\r') {
      f.back() += ch;
    }
  }
  return f;
}

// Lengths binned by powers of two: bin b holds [2^b, 2^(b+1)).
std::size_t length_bin(double length) {
  std::size_t b = 0;
  for (double edge = 2.0; length >= edge && b < 40; edge *= 2.0) ++b;
  return b;
}

std::string histogram_rows(const std::string& demon, const char* source,
                           const std::vector<double>& bins) {
  double total = 0.0;
  for (double v : bins) total += v;
  std::string rows;
  if (total <= 0.0) return rows;
  // A closing row at the last bin's upper edge, so that a step line draws it.
  for (std::size_t b = 0; b <= bins.size(); ++b) {
    const double share = bins[std::min(b, bins.size() - 1)] / total;
    rows += fmt::format("{},{},{:.0f},{:.6g},{:.0f}\n", csv_quote(demon), source,
                        std::ldexp(1.0, static_cast<int>(b)), share, total);
  }
  return rows;
}

LengthHistograms return_lengths(const ReportInputs& in, const Horde& horde,
                                const GroupErrors& groups) {
  LengthHistograms out;
  const HordeSpec& spec = horde.spec();
  const std::size_t n = spec.demons.size();
  auto counted_off_policy = [&](std::size_t d) {
    const DemonSpec& ds = spec.demons[d];
    return ds.kind == DemonSpec::Kind::kPrediction && ds.policy != spec.behaviour &&
           ds.returns == OffPolicyReturn::kMatchedOnly;
  };
  std::vector<std::vector<double>> counted(n), rollout(n);
  auto add = [](std::vector<double>& bins, double length) {
    const std::size_t b = length_bin(std::max(1.0, length));
    if (bins.size() <= b) bins.resize(b + 1, 0.0);
    bins[b] += 1.0;
  };
  std::vector<double> n_counted(n, 0.0), n_one(n, 0.0), n_rollout_one(n, 0.0), n_rollout(n, 0.0);
  if (!in.returns_csv.empty()) {
    std::ifstream f(in.returns_csv);
    std::string line;
    std::getline(f, line);  // demon,step,closed_at,prediction,return,weight
    std::string last_name;
    std::size_t d = kNone;
    while (std::getline(f, line)) {
      const std::vector<std::string> c = csv_fields(line);
      if (c.size() != 6) continue;
      if (c[0] != last_name) {
        last_name = c[0];
        d = spec.find_demon(c[0]);
      }
      if (d == kNone || !counted_off_policy(d)) continue;
      const double w = std::strtod(c[5].c_str(), nullptr);
      if (!(w > 0.0)) continue;  // not counted: the behaviour left the target
      const double len = std::strtod(c[2].c_str(), nullptr) - std::strtod(c[1].c_str(), nullptr);
      add(counted[d], len);
      n_counted[d] += 1.0;
      n_one[d] += len <= 1.0 ? 1.0 : 0.0;
    }
  }
  const std::string eval_csv = in.rollouts != nullptr ? in.rollouts->csv : std::string();
  if (!eval_csv.empty()) {
    std::ifstream f(eval_csv);
    std::string line;
    std::getline(f, line);  // demon,step,prediction,return,length,converged
    std::string last_name;
    std::size_t d = kNone;
    while (std::getline(f, line)) {
      const std::vector<std::string> c = csv_fields(line);
      if (c.size() != 6) continue;
      if (c[0] != last_name) {
        last_name = c[0];
        d = spec.find_demon(c[0]);
        if (d == kNone && !c[0].empty() &&
            c[0].find_first_not_of("0123456789") == std::string::npos) {
          d = std::strtoull(c[0].c_str(), nullptr, 10);
          if (d >= n) d = kNone;
        }
      }
      if (d == kNone || (c[5] != "1" && c[5] != "true")) continue;
      const double len = std::strtod(c[4].c_str(), nullptr);
      add(rollout[d], len);
      n_rollout[d] += 1.0;
      n_rollout_one[d] += len <= 1.0 ? 1.0 : 0.0;
    }
  }
  // A demon whose counted returns are mostly of length 1 though it looks
  // further ahead (gamma is not 0, and its rollouts, when there are some,
  // are not mostly of length 1): its counted returns are the short ones.
  constexpr double kMinReturns = 10.0;
  for (std::size_t d = 0; d < n; ++d) {
    const DemonSpec& ds = spec.demons[d];
    const bool myopic = ds.gamma.kind == Expression::Kind::kConstant && ds.gamma.value == 0.0;
    if (myopic || n_counted[d] < kMinReturns || !(n_one[d] > 0.5 * n_counted[d])) continue;
    if (n_rollout[d] >= kMinReturns && n_rollout_one[d] > 0.5 * n_rollout[d]) continue;
    out.flagged.push_back(ds.name);
    out.flag_text.push_back(fmt::format("{}: {:.0f} of its {:.0f} counted returns of length 1",
                                        ds.name, n_one[d], n_counted[d]));
  }
  // The demons drawn: the flagged first, then others with counted returns,
  // at most one per group.
  std::vector<bool> group_taken(groups.n_groups(), false);
  auto take = [&](std::size_t d) {
    if (out.shown.size() >= kShownLengths || group_taken[groups.group_of(d)]) return;
    if (std::find(out.shown.begin(), out.shown.end(), d) != out.shown.end()) return;
    group_taken[groups.group_of(d)] = true;
    out.shown.push_back(d);
  };
  for (const std::string& name : out.flagged) take(spec.find_demon(name));
  for (std::size_t d = 0; d < n; ++d)
    if (n_counted[d] >= 1.0) take(d);
  out.csv = "demon,source,length,share,returns\n";
  for (std::size_t d : out.shown) {
    out.csv += histogram_rows(spec.demons[d].name, "counted", counted[d]);
    if (n_rollout[d] > 0.0) {
      out.csv += histogram_rows(spec.demons[d].name, "rollout", rollout[d]);
      out.reference = true;
    }
  }
  return out;
}

}  // namespace

double nrmse(const ReturnStats& r) {
  if (r.count < 2) return kNaN;
  const double var = r.mean_return_sq - r.mean_return * r.mean_return;
  if (!(var > 1e-12 * std::max(1.0, r.mean_return_sq))) return kNaN;
  return std::sqrt(r.mse / var);
}

GroupErrors::GroupErrors(const Horde& horde) {
  // The demons of one engine unit (same features, policy, gamma, lambda and
  // learner: "ir0_in_8 .. bump_in_8") are a group; demons alone in their
  // unit are grouped by the file entry that made them.
  const HordeSpec& spec = horde.spec();
  std::vector<std::size_t> unit_of(spec.demons.size(), kNone);
  std::vector<std::size_t> unit_size;
  for (const UnitInfo& u : horde.units()) {
    for (std::size_t d : u.demons) unit_of[d] = unit_size.size();
    unit_size.push_back(u.demons.size());
  }
  std::map<std::pair<long, long>, std::size_t> index;
  std::vector<std::size_t> first, last, size;  // per group
  group_of_.assign(spec.demons.size(), 0);
  for (std::size_t d = 0; d < spec.demons.size(); ++d) {
    const SourceLocation& w = spec.demons[d].where;
    std::pair<long, long> key;
    if (unit_of[d] != kNone && unit_size[unit_of[d]] > 1)
      key = {-1, static_cast<long>(unit_of[d])};
    else if (w.line > 0)
      key = {w.line, w.column};
    else
      key = {-2, static_cast<long>(d)};
    auto [it, fresh] = index.try_emplace(key, first.size());
    if (fresh) {
      first.push_back(d);
      last.push_back(d);
      size.push_back(0);
    }
    const std::size_t g = it->second;
    last[g] = d;
    ++size[g];
    group_of_[d] = g;
  }
  for (std::size_t g = 0; g < first.size(); ++g) {
    const std::string& name = spec.demons[first[g]].name;
    labels_.push_back(size[g] == 1 ? name
                                   : fmt::format("{} .. {} ({} demons)", name,
                                                 spec.demons[last[g]].name, size[g]));
  }
  const std::size_t n = spec.demons.size();
  count_.assign(n, 0.0);
  sse_.assign(n, 0.0);
  final_nrmse_.assign(n, kNaN);
  has_nrmse_.assign(labels_.size(), false);
  csv_ = "step,group,label,returns,rmse,nrmse\n";
}

void GroupErrors::sample(const Horde& horde, std::uint64_t step, bool record) {
  const std::size_t n = group_of_.size();
  if (record) {
    steps_.push_back(step);
    win_n_.resize(win_n_.size() + n, 0.0);
    win_sse_.resize(win_sse_.size() + n, 0.0);
  }
  double* wn = record ? win_n_.data() + win_n_.size() - n : nullptr;
  double* ws = record ? win_sse_.data() + win_sse_.size() - n : nullptr;
  for (std::size_t d = 0; d < n; ++d) {
    const ReturnStats& r = horde.return_stats(d);
    const double c = static_cast<double>(r.count), sse = r.mse * c;
    if (record) {
      wn[d] = c - count_[d];
      ws[d] = std::max(0.0, sse - sse_[d]);
    }
    count_[d] = c;
    sse_[d] = sse;
  }
  if (steps_.size() <= kMaxSamples) return;
  // Merge adjacent windows: each then spans twice the steps.
  const std::size_t m = steps_.size() / 2, odd = steps_.size() % 2;
  for (std::size_t w = 0; w < m; ++w) {
    steps_[w] = steps_[2 * w + 1];
    for (std::size_t d = 0; d < n; ++d) {
      win_n_[w * n + d] = win_n_[2 * w * n + d] + win_n_[(2 * w + 1) * n + d];
      win_sse_[w * n + d] = win_sse_[2 * w * n + d] + win_sse_[(2 * w + 1) * n + d];
    }
  }
  if (odd) {  // the last window stays as it is
    steps_[m] = steps_.back();
    std::copy_n(win_n_.end() - static_cast<std::ptrdiff_t>(n), n, win_n_.begin() + m * n);
    std::copy_n(win_sse_.end() - static_cast<std::ptrdiff_t>(n), n, win_sse_.begin() + m * n);
  }
  steps_.resize(m + odd);
  win_n_.resize((m + odd) * n);
  win_sse_.resize((m + odd) * n);
}

void GroupErrors::finish(const Horde& horde) {
  const std::size_t n = group_of_.size(), ng = labels_.size(), nw = steps_.size();
  // Each demon's fixed normaliser: the deviation of all its returns.
  std::vector<double> scale(n, kNaN);
  for (std::size_t d = 0; d < n; ++d) {
    const ReturnStats& r = horde.return_stats(d);
    const double var = r.mean_return_sq - r.mean_return * r.mean_return;
    if (r.count >= 2 && var > 1e-12 * std::max(1.0, r.mean_return_sq)) scale[d] = std::sqrt(var);
  }
  csv_ = "step,group,label,returns,rmse,nrmse\n";
  groups_with_nrmse_ = 0;
  has_nrmse_.assign(ng, false);
  std::vector<bool>& has_nrmse = has_nrmse_;
  std::vector<double> returns(ng), rmse(ng), nr(ng);
  std::vector<std::size_t> n_rmse(ng), n_nr(ng);
  for (std::size_t w = 0; w < nw; ++w) {
    std::fill(returns.begin(), returns.end(), 0.0);
    std::fill(rmse.begin(), rmse.end(), 0.0);
    std::fill(nr.begin(), nr.end(), 0.0);
    std::fill(n_rmse.begin(), n_rmse.end(), 0);
    std::fill(n_nr.begin(), n_nr.end(), 0);
    for (std::size_t d = 0; d < n; ++d) {
      const double c = win_n_[w * n + d];
      const std::size_t g = group_of_[d];
      returns[g] += c;
      if (c < 1.0 || horde.frozen(d)) continue;
      const double e = std::sqrt(win_sse_[w * n + d] / c);
      rmse[g] += e;
      ++n_rmse[g];
      if (std::isfinite(scale[d])) {
        nr[g] += e / scale[d];
        ++n_nr[g];
      }
    }
    for (std::size_t g = 0; g < ng; ++g) {
      if (returns[g] == 0.0) continue;
      if (n_nr[g] > 0 && !has_nrmse[g]) {
        has_nrmse[g] = true;
        ++groups_with_nrmse_;
      }
      csv_ += fmt::format(
          "{},{},{},{:.0f},{:.6g},{}\n", steps_[w], g, csv_quote(labels_[g]), returns[g],
          n_rmse[g] ? rmse[g] / static_cast<double>(n_rmse[g]) : 0.0,
          n_nr[g] ? fmt::format("{:.6g}", nr[g] / static_cast<double>(n_nr[g])) : std::string());
    }
  }
  // The last 10 % of the run: the windows that end after 90 % of its steps.
  const std::uint64_t last = nw > 0 ? steps_.back() : 0;
  const std::uint64_t from = last - last / 10;
  for (std::size_t d = 0; d < n; ++d) {
    double c = 0.0, sse = 0.0;
    for (std::size_t w = 0; w < nw; ++w)
      if (steps_[w] > from || (w + 1 == nw)) {
        c += win_n_[w * n + d];
        sse += win_sse_[w * n + d];
      }
    final_nrmse_[d] = c >= 1.0 && !horde.frozen(d) && std::isfinite(scale[d])
                          ? std::sqrt(sse / c) / scale[d]
                          : kNaN;
  }
}

Result<std::vector<std::string>> plotted_demons(const HordeSpec& spec,
                                                const std::vector<std::string>& names,
                                                bool lenient) {
  std::vector<std::string> plotted;
  for (const std::string& name : names) {
    if (spec.find_demon(name) != kNone)
      plotted.push_back(name);
    else if (!lenient)
      return Status::InvalidArgument(fmt::format("--plot: no demon \"{}\" in {}", name, spec.file));
  }
  if (plotted.empty())  // the first demon of the first few file entries
    for (std::size_t d = 0; d < spec.demons.size() && plotted.size() < 4; ++d)
      if (d == 0 || spec.demons[d].where.line != spec.demons[d - 1].where.line)
        plotted.push_back(spec.demons[d].name);
  return plotted;
}

namespace {

// The run-time checks (docs/horde.md, "Values at run time"): the demons and
// policies with a step whose values were not usable, in checks.csv (every
// one) and a table of report.md (the first 50); nothing when there are none.
Status checks_section(const Horde& horde, Report& report) {
  const HordeSpec& spec = horde.spec();
  std::string csv =
      "kind,name,states,valid_steps,nonfinite_cumulant,nonfinite_terminal,nonfinite_gamma,"
      "nonfinite_lambda,clamped_gamma,clamped_lambda,nonfinite_weights,negative_weights,"
      "zero_weights\n";
  Table t({"demon or policy", "states", "valid", "C not finite", "Z not finite", "gamma not finite",
           "lambda not finite", "gamma clamped", "lambda clamped", "policy weights unusable"});
  std::size_t rows = 0;
  for (std::size_t d = 0; d < horde.n_demons(); ++d) {
    const DemonChecks k = horde.checks(d);
    if (k.nonfinite_cumulant + k.nonfinite_terminal + k.nonfinite_gamma + k.nonfinite_lambda +
            k.clamped_gamma + k.clamped_lambda ==
        0)
      continue;
    ++rows;
    csv += fmt::format("demon,{},{},{},{},{},{},{},{},{},,,\n", csv_quote(spec.demons[d].name),
                       k.states, k.valid_steps, k.nonfinite_cumulant, k.nonfinite_terminal,
                       k.nonfinite_gamma, k.nonfinite_lambda, k.clamped_gamma, k.clamped_lambda);
    t.add({spec.demons[d].name, std::to_string(k.states), std::to_string(k.valid_steps),
           std::to_string(k.nonfinite_cumulant), std::to_string(k.nonfinite_terminal),
           std::to_string(k.nonfinite_gamma), std::to_string(k.nonfinite_lambda),
           std::to_string(k.clamped_gamma), std::to_string(k.clamped_lambda), "-"});
  }
  for (std::size_t p = 0; p < spec.policies.size(); ++p) {
    const PolicyChecks& k = horde.policy_checks(p);
    if (k.invalid() == 0) continue;
    ++rows;
    csv += fmt::format("policy,{},{},{},,,,,,,{},{},{}\n", csv_quote(spec.policies[p].name),
                       k.states, k.states - k.invalid(), k.nonfinite, k.negative, k.all_zero);
    t.add({"policy " + spec.policies[p].name, std::to_string(k.states),
           std::to_string(k.states - k.invalid()), "-", "-", "-", "-", "-", "-",
           std::to_string(k.invalid())});
  }
  if (rows == 0) return Status::Ok();
  if (Status s = report.write_text("checks.csv", csv); !s.ok()) return s;
  report.heading("Run-time checks");
  report.text(
      "Demons and policies with a state whose values were not usable: a cumulant, terminal, "
      "gamma or lambda not finite (the unit learned nothing across that state), gamma or lambda "
      "outside [0, 1] (clamped), policy weights not finite, negative or all zero (the policy was "
      "uniform there). Every one is in `checks.csv`.");
  report.table(t, 50);
  return Status::Ok();
}

}  // namespace

std::vector<std::size_t> report_demons(const HordeSpec& spec, std::vector<std::size_t> chosen,
                                       const std::vector<std::string>& plotted, bool plotted_only) {
  if (plotted_only) chosen.clear();
  for (const std::string& name : plotted) chosen.push_back(spec.find_demon(name));
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  return chosen;
}

std::string run_json(const Horde& horde, const StreamInfo& stream, const RunSummary& summary,
                     std::uint64_t seed, std::size_t threads) {
  const HordeSpec& spec = horde.spec();
  const HordeCounters& c = summary.counters;
  nlohmann::json j;
  j["horde_file"] = spec.file;
  j["source"] = stream.source;
  j["robot"] = stream.robot;
  j["seed"] = seed;
  for (const auto& [name, n] : summary.events) j["robot_counters"][name] = n;
  j["time_step"] = spec.time_step;
  j["steps"] = c.observations;
  j["steps_this_run"] = summary.learned_rows;
  j["seconds"] = summary.seconds;
  j["steps_per_second"] = summary.steps_per_second();
  j["threads"] = threads;
  j["demons"] = spec.demons.size();
  j["frozen"] = c.frozen;
  j["skipped"] = c.skipped;
  j["nonfinite"] = c.nonfinite;
  j["clamped"] = c.clamped;
  j["memory_bytes"] = horde.memory_bytes();
  j["actions"] = spec.actions;
  return j.dump(2) + "\n";
}

namespace {

// The run's wall time from run.json (0 when it has none).
double run_seconds(const std::string& run_json) {
  const nlohmann::json j = nlohmann::json::parse(run_json, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("seconds") || !j["seconds"].is_number()) return 0.0;
  return j["seconds"].get<double>();
}

// The rollout evaluation: what it is, its cost, the group curves, and the
// control demons' greedy scores.
void rollout_sections(const ReportInputs& in, const Horde& horde, const GroupErrors& groups,
                      const RolloutResults& ro, const RolloutJudgement& j,
                      const std::vector<DemonRow>& rows, Report& report) {
  const HordeSpec& spec = horde.spec();
  const EvaluationCurves& c = *ro.curves;
  report.heading("Rollout evaluation");
  std::string policies;
  for (std::size_t p = 0; p < ro.policies.size() && p < 8; ++p)
    policies += (p == 0 ? "" : ", ") + ro.policies[p];
  if (ro.policies.size() > 8) policies += fmt::format(" and {} more", ro.policies.size() - 8);
  report.text(fmt::format(
      "At each evaluation state S_t ({}{}) the simulated robot's whole state was saved and "
      "each distinct target policy of the horde rolled out from it ({} polic{}{}): every "
      "fixed or formula policy a prediction demon asks about, and the greedy policy of each "
      "control demon in its action values at step t. A rollout runs until every demon that "
      "follows it has converged (its product of continuations below the return epsilon) or "
      "the horizon, and gives each demon its return G_t; the robot is then put back, so the "
      "stream the learners see is that of a run without evaluation. Each demon is judged by "
      "(v(S_t), G_t), v its value at S_t: the error against returns sampled from states of "
      "the behaviour's distribution (Rafiee's thesis, section 5.1). Unlike counted returns, "
      "every evaluation state gives every demon a return that follows its target policy to "
      "the end, so off-policy and control demons are judged on the states the robot visits, "
      "long returns as often as short ones.",
      ro.states == 0 ? std::string("none") : fmt::format("{} states", ro.states),
      ro.every > 0 ? fmt::format(", every {} steps", ro.every) : std::string(), ro.policies.size(),
      ro.policies.size() == 1 ? "y" : "ies", policies.empty() ? std::string() : ": " + policies));
  const double run_s = run_seconds(in.run_json);
  std::uint64_t cut = 0;
  for (std::uint64_t k : c.cut) cut += k;
  report.text(fmt::format(
      "Rollout cost: {} rollout steps, {:.3g} s{}; {} evaluation state{} skipped to keep "
      "within the budget; {} rollout return{} cut at the horizon (not counted).",
      ro.rollout_steps, ro.seconds,
      run_s > 0.0 ? fmt::format(", {:.3g} % of the run's time", 100.0 * ro.seconds / run_s)
                  : std::string(),
      ro.skipped, ro.skipped == 1 ? "" : "s", cut, cut == 1 ? "" : "s"));
  std::vector<GroupPanel> panels = group_panels(horde, groups, j.group_has_line);
  if (!panels.empty()) {
    const int smooth = smoothing_for(c.window_end.size());
    PlotSpec fig = group_figure(
        "evaluation_groups.png", "Error of every demon group over time, by rollout",
        "evaluation_groups.csv", "median_nrmse",
        "median NRMSE of its demons\n(rollouts in each window)", panels, groups, smooth);
    report.heading(fig.title);
    report.text(fmt::format(
        "Each line is a group's median over its demons of the RMSE of their predictions "
        "against the rollout returns of the evaluation states in a window, divided by the "
        "standard deviation of all the demon's rollout returns (fixed over the run): a falling "
        "line is a group learning; 1 is as good as predicting the mean return. The median, as "
        "the mean (`nrmse` in the CSV, as in `group_errors.csv`) is that of a group's few "
        "demons whose returns hardly vary from state to state (a sensor near a constant, over "
        "a long timescale), whose NRMSE can be in the hundreds. {} One panel per kind of "
        "group, at most {} lines each, on a log scale where a panel's values span more than a "
        "decade. Every window is in `evaluation_groups.csv`; each demon's final NRMSE (the "
        "windows of the last 10 % of the run) is `rollout_final_nrmse` in `demons.csv`.",
        smooth > 1 ? fmt::format("The lines are smoothed by a centred moving average over {} "
                                 "windows.",
                                 smooth)
                   : std::string("The lines are not smoothed (too few windows)."),
        kLinesPerPanel));
    report.plot(std::move(fig));
  }
  // Control demons: their greedy policy's score, and how well they predict it.
  std::vector<std::size_t> control;
  for (std::size_t d = 0; d < spec.demons.size(); ++d)
    if (spec.demons[d].kind == DemonSpec::Kind::kControl) control.push_back(d);
  if (control.empty()) return;
  report.heading("Control demons");
  report.text(
      "A control demon's greedy score is the mean return of the rollouts of its greedy policy "
      "(in its action values as they were at the evaluation state): the return it would get by "
      "acting on what it has learned. The score is over the last 10 % of the run; the final "
      "NRMSE is that of its value max_a q(S_t, a) against the same returns.");
  Table t({"control demon", "rollouts", "greedy score", "final NRMSE (rollout)", "evaluation"});
  for (std::size_t d : control) {
    const double score = d < ro.greedy_scores.size() ? ro.greedy_scores[d] : kNaN;
    t.add({spec.demons[d].name, fmt::format("{:.0f}", j.samples[d]), cell(score),
           cell(rows[d].rollout_final), rows[d].evaluation});
  }
  report.table(t, std::numeric_limits<std::size_t>::max());
  if (j.scored.empty()) return;
  const int smooth = smoothing_for(c.window_end.size());
  const std::size_t parts = (j.scored.size() + kLinesPerPanel - 1) / kLinesPerPanel;
  PlotSpec fig{.file = "greedy_scores.png",
               .title = "Greedy score of every control demon over time",
               .width = 12.0,
               .height = 3.2 * static_cast<double>(parts)};
  for (std::size_t p = 0; p < parts; ++p) {
    PlotSpec panel{
        .file = {},
        .title = parts > 1 ? fmt::format("control demons ({} of {})", p + 1, parts) : std::string(),
        .xlabel = "step",
        .ylabel = "mean return of its\ngreedy rollouts",
        .legend = "outside"};
    for (std::size_t i = p * kLinesPerPanel;
         i < std::min(j.scored.size(), (p + 1) * kLinesPerPanel); ++i)
      panel.series.push_back({.csv = "greedy_scores.csv",
                              .x = "step",
                              .y = "score",
                              .label = spec.demons[j.scored[i]].name,
                              .where = {"demon=" + spec.demons[j.scored[i]].name},
                              .smooth = smooth});
    fig.panels.push_back(std::move(panel));
  }
  report.heading(fig.title);
  report.text(fmt::format(
      "Each line is a control demon's greedy score per window of evaluation states{}: a rising "
      "line is a demon whose policy gets better at what it maximises. Every window is in "
      "`greedy_scores.csv`.",
      smooth > 1 ? fmt::format(", smoothed by a centred moving average over {} windows", smooth)
                 : std::string()));
  report.plot(std::move(fig));
}

// Counted returns and their bias: what they are, and the lengths of those
// of a few off-policy demons against their rollouts'.
void counted_bias_section(const ReportInputs& in, const Horde& horde,
                          const LengthHistograms& lengths, Report& report) {
  const HordeSpec& spec = horde.spec();
  report.heading("Counted returns and their bias");
  report.text(
      "A counted return is one the online check completed (docs/online-returns.md): for an "
      "off-policy demon, only the stretches along which the behaviour happened to follow the "
      "demon's target policy until the return closed. A long return needs the behaviour to keep "
      "to the target for long, which it rarely does, so the counted returns of an off-policy "
      "demon are biased towards short ones: towards states near a termination, and away from "
      "the states whose returns are long. Its error against them says how well it predicts "
      "those states, not all the states it is asked about. Counted returns are all there is for "
      "a log or a live robot, where no rollout can be made.");
  const bool reference = lengths.reference;
  PlotSpec fig{.file = "return_lengths.png",
               .title = reference ? "Lengths of counted returns against rollout returns"
                                  : "Lengths of counted returns",
               .width = 10.0,
               .height = 2.6 * static_cast<double>(lengths.shown.size())};
  for (std::size_t d : lengths.shown) {
    const DemonSpec& ds = spec.demons[d];
    const std::string target =
        ds.policy < spec.policies.size() ? spec.policies[ds.policy].name : std::string("?");
    PlotSpec panel{.file = {},
                   .title = fmt::format("{} (target policy {})", ds.name, target),
                   .xlabel = "return length (steps; bins of powers of 2)",
                   .ylabel = "share of returns",
                   .series = {{.csv = "return_lengths.csv",
                               .x = "length",
                               .y = "share",
                               .label = "counted returns",
                               .where = {"demon=" + ds.name, "source=counted"},
                               .style = "step"}},
                   .logx = true};
    if (reference)
      panel.series.push_back({.csv = "return_lengths.csv",
                              .x = "length",
                              .y = "share",
                              .label = "rollout returns (on-policy)",
                              .where = {"demon=" + ds.name, "source=rollout"},
                              .style = "step"});
    fig.panels.push_back(std::move(panel));
  }
  report.text(
      reference
          ? "The figure holds, for a few off-policy demons (at most one per group), the share of "
            "their counted returns in each range of lengths (closed_at - step in the returns "
            "file) against that of their rollout returns, which follow the target policy from "
            "every evaluation state (`evaluation.csv`): where the counted returns pile up at "
            "the short end, their error is that of the short returns only."
          : fmt::format(
                "The figure holds, for a few off-policy demons (at most one per group), the share "
                "of their counted returns in each range of lengths (closed_at - step in `{}`). No "
                "on-policy reference exists for this source: only a rollout evaluation of a "
                "simulated robot, or a behaviour that follows each target policy for a while "
                "(an excursion), gives the lengths of returns that follow the target from every "
                "state.",
                std::filesystem::path(in.returns_csv).filename().string()));
  if (!lengths.flag_text.empty()) {
    std::string names;
    for (std::size_t i = 0; i < lengths.flag_text.size() && i < 10; ++i)
      names += (i == 0 ? "" : "; ") + lengths.flag_text[i];
    if (lengths.flag_text.size() > 10)
      names += fmt::format("; and {} more", lengths.flag_text.size() - 10);
    report.text(fmt::format(
        "{}. These demons look further ahead than one step (gamma is not 0), so most of their "
        "counted returns are those of the states next to a termination.",
        names));
  }
  report.plot(std::move(fig));
}

}  // namespace

// The demons of the excursions' policy against the excursions' returns.
void excursion_section(const Excursions& x, const Horde& horde, Report& report) {
  const HordeSpec& spec = horde.spec();
  const EvaluationCurves& c = x.curves();
  const ExcursionOptions& o = x.options();
  report.heading("Excursions");
  report.text(fmt::format(
      "With probability {:g} per learned step the behaviour handed over to \"{}\" for an "
      "excursion of at most {} steps, whose return is a sample for the state it started from, "
      "then recovered for {} to {} steps of behaviour; neither was learned from (Rafiee's "
      "thesis, chapter 8; docs/run.md). {} excursions, {} excursion steps, {} recovery steps. "
      "Each demon's NRMSE is its RMSE against these returns over the deviation of all of them; "
      "every sample is in `{}`.",
      o.probability, o.policy, o.steps, o.recovery_min, o.recovery_max, x.excursions(),
      x.excursion_steps(), x.recovery_steps(),
      o.csv.empty() ? std::string("(not written)")
                    : std::filesystem::path(o.csv).filename().string()));
  Table t({"demon", "excursion returns", "RMSE", "NRMSE", "NRMSE against counted returns"});
  for (std::size_t k : x.demons()) {
    t.add({spec.demons[k].name, fmt::format("{:.0f}", c.total_n[k]), cell(c.rmse(k)),
           cell(c.nrmse(k)), cell(nrmse(horde.return_stats(k)))});
  }
  report.table(t, 20);
}

Result<std::string> write_report(const ReportInputs& in, const Horde& horde,
                                 const GroupErrors& groups) {
  const RolloutResults* ro = in.rollouts;
  std::optional<RolloutJudgement> judged;
  if (ro != nullptr) {
    auto j = judge_rollouts(horde, groups, *ro);
    if (!j.ok()) return j.status();
    judged = std::move(j).value();
  }
  const RolloutJudgement* jr = judged ? &*judged : nullptr;
  auto created = Report::create(in.dir, in.title);
  if (!created.ok()) return created.status();
  Report& report = created.value();
  const HordeSpec& spec = horde.spec();
  const std::size_t ng = groups.n_groups();

  // The tables: every demon, the groups, each group's error over the run.
  std::string demons =
      std::string(
          "demon,group,kind,learner,returns,rmse,nrmse,mean_return,std_return,"
          "mean_prediction,bias,frozen_at,final_nrmse,") +
      (ro ? "rollout_samples,rollout_final_nrmse,rollout_floor,greedy_score," : "") +
      "evaluation\n";
  std::vector<DemonRow> rows;
  for (std::size_t d = 0; d < spec.demons.size(); ++d) {
    rows.push_back(demon_row(horde, groups, d, ro, jr));
    demons += rows.back().csv;
  }
  std::vector<std::vector<double>> g_nrmse(ng), g_rmse(ng), g_rollout(ng), g_floor(ng);
  std::vector<std::uint64_t> g_size(ng, 0), g_returns(ng, 0), g_frozen(ng, 0);
  for (std::size_t d = 0; d < rows.size(); ++d) {
    const std::size_t g = groups.group_of(d);
    ++g_size[g];
    g_returns[g] += rows[d].returns;
    g_frozen[g] += rows[d].frozen ? 1 : 0;
    if (!std::isnan(rows[d].final_nrmse)) g_nrmse[g].push_back(rows[d].final_nrmse);
    if (rows[d].returns > 0) g_rmse[g].push_back(rows[d].rmse);
    if (!std::isnan(rows[d].rollout_final)) g_rollout[g].push_back(rows[d].rollout_final);
    if (!std::isnan(rows[d].rollout_floor)) g_floor[g].push_back(rows[d].rollout_floor);
  }
  std::string group_labels = "group,label,demons\n";
  std::vector<std::string> fe_columns = {"group",     "label",        "demons", "returns",
                                         "mean_rmse", "median_nrmse", "frozen"};
  std::vector<std::string> md_columns = {
      "group", "demons", "returns", "mean RMSE", "median final NRMSE", "frozen"};
  if (ro) {
    fe_columns.push_back("median_rollout_nrmse");
    fe_columns.push_back("median_rollout_floor");
    md_columns.push_back("median final NRMSE (rollout)");
    md_columns.push_back("floor (rollout)");
  }
  Table final_errors(fe_columns);
  Table group_md(md_columns);
  std::size_t n_final = 0, n_final_rollout = 0;
  for (std::size_t g = 0; g < ng; ++g) {
    group_labels += fmt::format("{},{},{}\n", g, csv_quote(groups.label(g)), g_size[g]);
    const double nr = median(g_nrmse[g]), rm = mean(g_rmse[g]), rr = median(g_rollout[g]),
                 fl = median(g_floor[g]);
    n_final += std::isnan(nr) ? 0 : 1;
    n_final_rollout += std::isnan(rr) ? 0 : 1;
    // Whole rows at once (a Cell pushed onto a row trips g++ 12's
    // maybe-uninitialized warning on std::variant).
    const auto gi = static_cast<std::int64_t>(g), size = static_cast<std::int64_t>(g_size[g]),
               ret = static_cast<std::int64_t>(g_returns[g]),
               frz = static_cast<std::int64_t>(g_frozen[g]);
    if (ro) {
      final_errors.add({gi, groups.label(g), size, ret, rm, nr, frz, rr, fl});
      group_md.add({groups.label(g), std::to_string(g_size[g]), std::to_string(g_returns[g]),
                    cell(rm), cell(nr), std::to_string(g_frozen[g]), cell(rr), cell(fl)});
    } else {
      final_errors.add({gi, groups.label(g), size, ret, rm, nr, frz});
      group_md.add({groups.label(g), std::to_string(g_size[g]), std::to_string(g_returns[g]),
                    cell(rm), cell(nr), std::to_string(g_frozen[g])});
    }
  }
  std::string plotted = "demon\n";
  for (const std::string& p : in.plotted) plotted += p + "\n";
  for (auto [name, text] : {std::pair<const char*, const std::string*>{"demons.csv", &demons},
                            {"groups.csv", &group_labels},
                            {"group_errors.csv", &groups.csv()},
                            {"plotted.csv", &plotted},
                            {"run.json", &in.run_json}})
    if (Status s = report.write_text(name, *text); !s.ok()) return s;
  if (Status s = report.write_csv("final_errors.csv", final_errors); !s.ok()) return s;
  if (jr) {
    if (Status s = report.write_text("evaluation_groups.csv", jr->groups_csv); !s.ok()) return s;
    if (Status s = report.write_text("greedy_scores.csv", jr->scores_csv); !s.ok()) return s;
  }
  const LengthHistograms lengths = return_lengths(in, horde, groups);
  if (!lengths.shown.empty())
    if (Status s = report.write_text("return_lengths.csv", lengths.csv); !s.ok()) return s;

  std::string verdict = ro ? rollout_verdict_line(rows, ro->states) : verdict_line(rows);
  if (lengths.flagged.size() == 1) {
    verdict += fmt::format("; {} (off-policy: biased to short returns)", lengths.flag_text[0]);
  } else if (lengths.flagged.size() > 1) {
    std::string names;
    for (std::size_t i = 0; i < lengths.flagged.size() && i < 3; ++i)
      names += (i == 0 ? "" : ", ") + lengths.flagged[i];
    verdict += fmt::format(
        "; {} off-policy demons with most counted returns of length 1 (biased to short "
        "returns: {}{})",
        lengths.flagged.size(), names, lengths.flagged.size() > 3 ? ", ..." : "");
  }
  report.text("**" + verdict + ".**");
  report.text(facts_markdown(in.run_json));
  report.text(kExplanation);

  // The figures: declared here, drawn from the CSVs by the report layer's script.
  const bool any_plot =
      (!in.plotted.empty() && in.last_step) || groups.any_nrmse() || n_final > 0 ||
      !lengths.shown.empty() ||
      (jr && (!jr->scored.empty() ||
              std::count(jr->group_has_line.begin(), jr->group_has_line.end(), true) > 0));
  if (!in.plotted.empty() && in.last_step) {
    const std::uint64_t last = *in.last_step, lo = last > kWindow ? last - kWindow : 0;
    const std::string returns = relative_to(in.returns_csv, in.dir);
    PlotSpec fig{.file = "predictions.png", .title = "Prediction against the actual return"};
    for (const std::string& name : in.plotted) {
      const std::vector<std::string> where = {"demon=" + name, fmt::format("step>={}", lo),
                                              "weight>0"};
      fig.panels.push_back(
          {.file = {},
           .title = fmt::format("{} ({{n}} returns in the last {} steps)", name, kWindow),
           .xlabel = "step",
           .series = {{.csv = returns,
                       .x = "step",
                       .y = "prediction",
                       .label = "prediction",
                       .where = where,
                       .style = "auto"},
                      {.csv = returns,
                       .x = "step",
                       .y = "return",
                       .label = "actual return",
                       .where = where,
                       .style = "auto",
                       .times = "weight"}},
           .xlim = {static_cast<double>(lo), static_cast<double>(last)}});
    }
    report.heading(fig.title);
    report.plot(std::move(fig));
  }
  if (ro && !ro->csv.empty() && !in.plotted.empty()) {
    // Figure 2 of the Horde paper, with true returns: the prediction at each
    // evaluation state against the return of the target policy from there,
    // over the whole run (not only where the behaviour happened to follow).
    const std::string samples = relative_to(ro->csv, in.dir);
    PlotSpec fig{.file = "rollout_predictions.png",
                 .title = "Prediction against the rollout return at each evaluation state"};
    for (const std::string& name : in.plotted) {
      const std::vector<std::string> where = {"demon=" + name, "converged=1"};
      fig.panels.push_back({.file = {},
                            .title = fmt::format("{} ({{n}} evaluation states)", name),
                            .xlabel = "step",
                            .series = {{.csv = samples,
                                        .x = "step",
                                        .y = "prediction",
                                        .label = "prediction v(S_t)",
                                        .where = where,
                                        .style = "points"},
                                       {.csv = samples,
                                        .x = "step",
                                        .y = "return",
                                        .label = "rollout return G_t",
                                        .where = where,
                                        .style = "points"}}});
    }
    report.heading(fig.title);
    report.text(
        "Each point is one evaluation state: the demon's prediction when the behaviour reached "
        "it, and the return its target policy got from there in a rollout (`evaluation.csv`). "
        "Where the two clouds meet, the demon has learned its question on the states the "
        "robot visits.");
    report.plot(std::move(fig));
  }
  if (ro) rollout_sections(in, horde, groups, *ro, *jr, rows, report);
  if (groups.any_nrmse()) {
    std::vector<bool> has_line(ng);
    for (std::size_t g = 0; g < ng; ++g) has_line[g] = groups.has_nrmse(g);
    const std::vector<GroupPanel> panels = group_panels(horde, groups, has_line);
    constexpr int kSmooth = 5;  // of about 100 windows
    PlotSpec fig =
        group_figure("group_errors.png",
                     ro ? "Error of every demon group over time, against counted returns"
                        : "Error of every demon group over time",
                     "group_errors.csv", "nrmse", "NRMSE (returns completed\nin each window)",
                     panels, groups, kSmooth);
    report.heading(fig.title);
    report.text(fmt::format(
        "Each line is a group's mean over its demons of the error of the returns completed in a "
        "window (about 1 % of the run), divided by the standard deviation of each demon's "
        "returns over the whole run: a falling line is a group learning; 1 is as good as "
        "predicting the mean return. The lines are smoothed by a centred moving average over "
        "{} windows (`group_errors.csv` holds every window); one panel per kind of group, at "
        "most {} lines each, on a log scale where a panel's values span more than a decade.",
        kSmooth, kLinesPerPanel));
    report.plot(std::move(fig));
  }
  const bool final_from_rollouts = ro && n_final_rollout > 0;
  if (n_final > 0 || final_from_rollouts) {
    report.heading("Final error of every demon group");
    report.plot(
        {.file = "final_errors.png",
         .title = "Final error of every demon group",
         .xlabel = final_from_rollouts
                       ? "median NRMSE over the group's demons, rollouts of the last 10 % of the "
                         "run\n(RMSE / standard deviation of the demon's rollout returns)"
                       : "median NRMSE over the group's demons, returns of the last 10 % of the "
                         "run\n(RMSE / standard deviation of the demon's returns over the run)",
         .series = {{.csv = "final_errors.csv",
                     .x = final_from_rollouts ? "median_rollout_nrmse" : "median_nrmse",
                     .y = "label",
                     .style = "barh"}},
         .vlines = {1.0},
         .width = 10.0,
         .height = std::max(
             3.0,
             0.28 * static_cast<double>(final_from_rollouts ? n_final_rollout : n_final) + 1.0)});
  }

  report.heading("Demon groups");
  if (ro)
    report.text(
        "The floor is the NRMSE a predictor that knew each state's expected return exactly "
        "would still have against these returns: under a stochastic target policy two "
        "rollouts from one state differ, and half their mean squared difference estimates "
        "Var(G_t | S_t) (docs/evaluation.md). A group near its floor has learned what its "
        "returns let it; one well above it has not (too few steps, a step size, or features "
        "that cannot tell its states apart). A deterministic target policy has floor 0.");
  report.table(group_md, std::numeric_limits<std::size_t>::max());
  {
    std::map<std::string, std::size_t> by;
    for (const DemonRow& r : rows) ++by[r.evaluation.substr(0, r.evaluation.find(" at step "))];
    Table t({"how each demon was judged", "demons"});
    for (const auto& [how, n] : by) t.add({how, std::to_string(n)});
    report.heading("How each demon was judged");
    report.text(
        ro ? "With rollouts, each demon is judged by its rollout returns (`rollout`) unless they "
             "cannot judge it, for the reason given: then by its counted returns, if any. "
             "Counted returns are those completed online (docs/online-returns.md). Every "
             "demon's line is in `demons.csv` (column `evaluation`)."
           : "Counted returns are those completed online (docs/online-returns.md). For an "
             "off-policy demon they are only the stretches along which the behaviour followed "
             "its target, which favours short returns; a demon with none is not judged here. "
             "Every demon's line is in `demons.csv` (column `evaluation`).");
    report.table(t, std::numeric_limits<std::size_t>::max());
  }
  if (!lengths.shown.empty()) counted_bias_section(in, horde, lengths, report);
  if (in.excursions != nullptr) excursion_section(*in.excursions, horde, report);
  if (!in.plotted.empty()) {
    Table t({"demon", "learner", "returns", "RMSE", "NRMSE", "mean prediction", "mean return"});
    for (std::size_t d = 0; d < rows.size(); ++d)
      if (std::find(in.plotted.begin(), in.plotted.end(), spec.demons[d].name) != in.plotted.end())
        t.add({spec.demons[d].name, spec.demons[d].learner.algorithm,
               std::to_string(rows[d].returns), cell(rows[d].rmse), cell(rows[d].nrmse),
               cell(rows[d].mean_prediction), cell(rows[d].mean_return)});
    report.heading("Plotted demons");
    report.table(t, std::numeric_limits<std::size_t>::max());
  }
  if (Status s = checks_section(horde, report); !s.ok()) return s;
  report.text(ro ? "Every demon's numbers: `demons.csv`; each group's error over time: "
                   "`evaluation_groups.csv` (rollouts) and `group_errors.csv` (counted "
                   "returns); control demons' greedy scores: `greedy_scores.csv`."
                 : "Every demon's numbers: `demons.csv`; each group's error over time: "
                   "`group_errors.csv`.");

  const Status finished = report.finish(/*plots=*/true);
  if (!any_plot || report.plots_drawn()) {
    if (!finished.ok()) return finished;
    return verdict;
  }
  return fmt::format("{}; the report has no plots: its plot script failed (see {}){}", verdict,
                     report.path(".plot.log"),
                     finished.ok() ? std::string() : ": " + finished.message().substr(0, 300));
}

Result<std::string> write_run_report(const RunReportRequest& request, const Horde& horde,
                                     const StreamInfo& stream, const RunSummary& summary,
                                     const GroupErrors& groups) {
  return write_report(
      {.dir = request.dir,
       .title = fmt::format("horde run: {} demons on {}, {} steps", horde.n_demons(), stream.source,
                            summary.counters.observations),
       .returns_csv = request.returns_csv,
       .last_step = request.last_step,
       .plotted = request.plotted,
       .run_json = run_json(horde, stream, summary, request.seed, request.threads),
       .rollouts = request.rollouts,
       .excursions = request.excursions},
      horde, groups);
}

Result<RunDemons> select_run_demons(const HordeSpec& spec, const std::vector<std::string>& demons,
                                    const std::vector<std::string>& plot, bool report, bool lenient,
                                    bool plotted_only) {
  auto chosen = select_demons(spec, demons, "--demons");
  if (!chosen.ok()) return chosen.status();
  RunDemons out{.written = chosen.value(), .plotted = {}};
  if (!report) return out;
  auto plotted = plotted_demons(spec, plot, lenient);
  if (!plotted.ok()) return plotted.status();
  out.plotted = plotted.value();
  out.written = report_demons(spec, std::move(out.written), out.plotted, plotted_only);
  return out;
}

}  // namespace horde
