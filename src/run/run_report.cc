#include "horde/run/run_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "horde/report/report.h"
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
  std::string evaluation;  // how it was judged, or why it was not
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

DemonRow demon_row(const Horde& horde, const GroupErrors& groups, std::size_t d) {
  const DemonSpec& ds = horde.spec().demons[d];
  const ReturnStats& r = horde.return_stats(d);
  const double var = r.mean_return_sq - r.mean_return * r.mean_return;
  const double nr = nrmse(r);
  DemonRow row;
  const double fin = groups.final_nrmse(d);
  row.evaluation = evaluation_of(horde, d);
  row.csv = fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", ds.name, groups.group_of(d),
                        ds.kind == DemonSpec::Kind::kControl ? "control" : "prediction",
                        ds.learner.algorithm, r.count, g6(std::sqrt(r.mse)),
                        std::isfinite(nr) ? g6(nr) : std::string(), g6(r.mean_return),
                        g6(std::sqrt(std::max(0.0, var))), g6(r.mean_prediction), g6(r.mean_error),
                        horde.frozen(d) ? std::to_string(horde.frozen_at(d)) : std::string(),
                        std::isfinite(fin) ? g6(fin) : std::string(), csv_quote(row.evaluation));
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
    "long, and control demons, whose greedy target it almost never follows; those are evaluated "
    "by running their policies (`horde experiment`).";

// The returns file as plot.py reads it from the report's folder.
std::string relative_to(const std::string& path, const std::string& dir) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::weakly_canonical(path, ec);
  const std::filesystem::path d = std::filesystem::weakly_canonical(dir, ec);
  if (!ec && p.parent_path() == d) return p.filename().string();
  return std::filesystem::absolute(path, ec).string();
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

Result<std::string> write_report(const ReportInputs& in, const Horde& horde,
                                 const GroupErrors& groups) {
  auto created = Report::create(in.dir, in.title);
  if (!created.ok()) return created.status();
  Report& report = created.value();
  const HordeSpec& spec = horde.spec();
  const std::size_t ng = groups.n_groups();

  // The tables: every demon, the groups, each group's error over the run.
  std::string demons =
      "demon,group,kind,learner,returns,rmse,nrmse,mean_return,std_return,"
      "mean_prediction,bias,frozen_at,final_nrmse,evaluation\n";
  std::vector<DemonRow> rows;
  for (std::size_t d = 0; d < spec.demons.size(); ++d) {
    rows.push_back(demon_row(horde, groups, d));
    demons += rows.back().csv;
  }
  std::vector<std::vector<double>> g_nrmse(ng), g_rmse(ng);
  std::vector<std::uint64_t> g_size(ng, 0), g_returns(ng, 0), g_frozen(ng, 0);
  for (std::size_t d = 0; d < rows.size(); ++d) {
    const std::size_t g = groups.group_of(d);
    ++g_size[g];
    g_returns[g] += rows[d].returns;
    g_frozen[g] += rows[d].frozen ? 1 : 0;
    if (!std::isnan(rows[d].final_nrmse)) g_nrmse[g].push_back(rows[d].final_nrmse);
    if (rows[d].returns > 0) g_rmse[g].push_back(rows[d].rmse);
  }
  std::string group_labels = "group,label,demons\n";
  Table final_errors(
      {"group", "label", "demons", "returns", "mean_rmse", "median_nrmse", "frozen"});
  Table group_md({"group", "demons", "returns", "mean RMSE", "median final NRMSE", "frozen"});
  std::size_t n_final = 0;
  for (std::size_t g = 0; g < ng; ++g) {
    group_labels += fmt::format("{},{},{}\n", g, csv_quote(groups.label(g)), g_size[g]);
    const double nr = median(g_nrmse[g]), rm = mean(g_rmse[g]);
    n_final += std::isnan(nr) ? 0 : 1;
    final_errors.add({static_cast<std::int64_t>(g), groups.label(g),
                      static_cast<std::int64_t>(g_size[g]), static_cast<std::int64_t>(g_returns[g]),
                      rm, nr, static_cast<std::int64_t>(g_frozen[g])});
    group_md.add({groups.label(g), std::to_string(g_size[g]), std::to_string(g_returns[g]),
                  cell(rm), cell(nr), std::to_string(g_frozen[g])});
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

  const std::string verdict = verdict_line(rows);
  report.text("**" + verdict + ".**");
  report.text(facts_markdown(in.run_json));
  report.text(kExplanation);

  // The figures: declared here, drawn from the CSVs by the report layer's script.
  const bool any_plot = (!in.plotted.empty() && in.last_step) || groups.any_nrmse() || n_final > 0;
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
  if (groups.any_nrmse()) {
    // At most kLinesPerPanel groups a panel, so that each line can be told
    // from its legend; the groups in the order of the file.
    constexpr std::size_t kLinesPerPanel = 10;
    // Panels over ranges of group indices, each holding at most
    // kLinesPerPanel groups that have a line.
    std::vector<std::pair<std::size_t, std::size_t>> ranges;
    for (std::size_t g = 0, in_panel = 0; g < ng; ++g) {
      if (!groups.has_nrmse(g)) continue;
      if (in_panel == 0) ranges.push_back({g, g + 1});
      ranges.back().second = g + 1;
      in_panel = (in_panel + 1) % kLinesPerPanel;
    }
    PlotSpec fig{.file = "group_errors.png",
                 .title = "Error of every demon group over time",
                 .height = 3.2 * static_cast<double>(ranges.size())};
    for (const auto& [lo, hi] : ranges) {
      fig.panels.push_back(
          {.file = {},
           .title = ranges.size() > 1 ? fmt::format("groups {} to {}", lo, hi - 1) : std::string(),
           .xlabel = "step",
           .ylabel = "NRMSE (returns completed\nin each window)",
           .series = {{.csv = "group_errors.csv",
                       .x = "step",
                       .y = "nrmse",
                       .where = {fmt::format("group>={}", lo), fmt::format("group<{}", hi)},
                       .split_by = "label"}},
           .logy = true,
           .legend = "outside"});
    }
    fig.width = 14.0;
    report.heading(fig.title);
    report.text(
        "Each line is a group's mean over its demons of the error of the returns completed in a "
        "window (about 1 % of the run), divided by the standard deviation of each demon's "
        "returns over the whole run: a falling line is a group learning; 1 is as good as "
        "predicting the mean return.");
    report.plot(std::move(fig));
  }
  if (n_final > 0) {
    report.heading("Final error of every demon group");
    report.plot(
        {.file = "final_errors.png",
         .title = "Final error of every demon group",
         .xlabel = "median NRMSE over the group's demons, returns of the last 10 % of the run\n"
                   "(RMSE / standard deviation of the demon's returns over the run)",
         .series =
             {{.csv = "final_errors.csv", .x = "median_nrmse", .y = "label", .style = "barh"}},
         .vlines = {1.0},
         .width = 10.0,
         .height = std::max(3.0, 0.28 * static_cast<double>(n_final) + 1.0)});
  }

  report.heading("Demon groups");
  report.table(group_md, std::numeric_limits<std::size_t>::max());
  {
    std::map<std::string, std::size_t> by;
    for (const DemonRow& r : rows) ++by[r.evaluation.substr(0, r.evaluation.find(" at step "))];
    Table t({"how each demon was judged", "demons"});
    for (const auto& [how, n] : by) t.add({how, std::to_string(n)});
    report.heading("How each demon was judged");
    report.text(
        "Counted returns are those completed online (docs/online-returns.md). For an "
        "off-policy demon they are only the stretches along which the behaviour followed its "
        "target, which favours short returns; a demon with none is not judged here. Every "
        "demon's line is in `demons.csv` (column `evaluation`).");
    report.table(t, std::numeric_limits<std::size_t>::max());
  }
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
  report.text(
      "Every demon's numbers: `demons.csv`; each group's error over time: "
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
       .run_json = run_json(horde, stream, summary, request.seed, request.threads)},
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
