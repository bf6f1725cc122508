// thesis-dynamixel: the report (its prose is
// src/experiments/templates/thesis-dynamixel.md), its tables and figures, and
// the experiment that runs the sweep.
#include "horde/report/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "experiments/common.h"
#include "experiments/dynamixel/experiment.h"
#include "experiments/experiments.h"
#include "experiments/report_template.h"

namespace horde::experiments {
namespace dynamixel {
namespace {

Table best_table(const Analysis& a) {
  Table t({"learner", "title", "lambda", "alpha", "eta", "beta", "asymptotic_msre", "stderr",
           "asymptotic_rmsre", "runs"});
  for (const Best& b : a.best) {
    const SweepSetting& s = a.settings[b.setting];
    t.add({b.learner, std::string(title_of(b.learner)), b.lambda, param_of(s, "alpha"),
           param_of(s, "eta"), param_of(s, "beta"), s.asymptotic, s.asymptotic_stderr,
           std::sqrt(s.asymptotic), static_cast<std::int64_t>(s.runs)});
  }
  return t;
}

Table curves_table(const Analysis& a) {
  Table t({"learner", "title", "lambda", "step", "msre", "stderr"});
  for (const Best& b : a.best)
    for (std::size_t i = 0; i < b.mean.size(); ++i)
      t.add({b.learner, std::string(title_of(b.learner)), b.lambda, b.steps[i], b.mean[i],
             b.stderr_[i]});
  return t;
}

// A value the plots leave out: a setting that diverged, or ended worse than
// predicting 0 everywhere (w = 0).
double plotted(const SweepSetting& s, double initial) {
  return s.diverged || !(s.asymptotic < initial) ? kNaN : s.asymptotic;
}

// Per learner, trace value and alpha, the best asymptotic MSRE over the
// other parameters (eta, beta): figures 6.3, 6.5 and 6.6.
Table step_size_table(const Analysis& a) {
  Table t({"learner", "title", "lambda", "alpha", "asymptotic", "stderr"});
  struct Key {
    std::string learner;
    double lambda, alpha;
    std::size_t best;
  };
  std::vector<Key> keys;
  for (std::size_t s = 0; s < a.settings.size(); ++s) {
    const SweepSetting& st = a.settings[s];
    const double lambda = trace_of(st), alpha = param_of(st, "alpha");
    auto it = std::find_if(keys.begin(), keys.end(), [&](const Key& k) {
      return k.learner == st.learner && k.lambda == lambda && k.alpha == alpha;
    });
    if (it == keys.end()) {
      keys.push_back({st.learner, lambda, alpha, s});
    } else if (std::isnan(plotted(a.settings[it->best], a.initial)) ||
               (!std::isnan(plotted(st, a.initial)) &&
                st.asymptotic < a.settings[it->best].asymptotic)) {
      it->best = s;
    }
  }
  for (const Key& k : keys) {
    const SweepSetting& st = a.settings[k.best];
    const double v = plotted(st, a.initial);
    t.add({k.learner, std::string(title_of(k.learner)), k.lambda, k.alpha, v,
           std::isnan(v) ? kNaN : st.asymptotic_stderr});
  }
  return t;
}

// Every setting of one learner with the parameter `by`: figures 6.7 (eta)
// and 6.8 (beta).
Table by_param_table(const Analysis& a, std::string_view learner, std::string_view by) {
  Table t({"learner", "lambda", std::string(by), "alpha", "asymptotic", "stderr"});
  for (const SweepSetting& s : a.settings) {
    if (s.learner != learner) continue;
    const double v = plotted(s, a.initial);
    t.add({s.learner, trace_of(s), param_of(s, by), param_of(s, "alpha"), v,
           std::isnan(v) ? kNaN : s.asymptotic_stderr});
  }
  return t;
}

// Figure "lambda": each learner's best asymptotic MSRE at each trace value.
Table lambda_table(const Analysis& a) {
  Table t({"learner", "title", "lambda", "asymptotic", "stderr"});
  for (const Best& b : a.best) {
    const SweepSetting& s = a.settings[b.setting];
    t.add(
        {b.learner, std::string(title_of(b.learner)), b.lambda, s.asymptotic, s.asymptotic_stderr});
  }
  return t;
}

Table numbers_table(const ExperimentResult& r) {
  Table t({"name", "value"});
  for (const auto& [name, value] : r.numbers) t.add({name, value});
  return t;
}

// ---- the report's text -----------------------------------------------------------

std::string fmt_msre(double v) { return std::isfinite(v) ? fmt::format("{:.3g}", v) : "-"; }

// The learners sorted by their asymptotic MSRE at `lambda`, as text.
std::string ranking(const Analysis& a, double lambda) {
  std::vector<std::pair<double, std::string>> v;
  for (const LearnerName& l : kLearners)
    if (std::isfinite(a.asymptotic(l.name, lambda)))
      v.push_back({a.asymptotic(l.name, lambda), l.title});
  std::sort(v.begin(), v.end());
  std::string out;
  for (const auto& [m, title] : v)
    out += fmt::format("{}{} {}", out.empty() ? "" : ", ", title, fmt_msre(m));
  return out;
}

// The findings table's values: each learner's numbers at lambda 0 and 0.95.
TemplateValues findings_values(const Analysis& a, const ExperimentResult& r) {
  const std::string l0 = lambda_key(0.0), l95 = lambda_key(0.95);
  auto n = [&](const std::string& name) { return r.number(name); };
  auto others_median = [&](double lambda) {
    std::vector<double> v;
    for (const LearnerName& l : kLearners)
      if (std::string_view(l.name) != "etd" && std::string_view(l.name) != "etdb")
        v.push_back(a.asymptotic(l.name, lambda));
    std::sort(v.begin(), v.end());
    return v.empty() ? kNaN : v[v.size() / 2];
  };
  TemplateValues v = {{"rank_etd", n("rank_etd_" + l0)},
                      {"rank_etdb", n("rank_etdb_" + l0)},
                      {"ranking_lambda0", ranking(a, 0.0)},
                      {"etd_below_td_percent", 100.0 * n("runs_etd_below_td_" + l0)},
                      {"etdb_below_td_percent", 100.0 * n("runs_etdb_below_td_" + l0)},
                      {"spread_lambda095", n("spread_" + l95)},
                      {"spread_lambda0", n("spread_" + l0)},
                      {"ranking_lambda095", ranking(a, 0.95)},
                      {"final_etd", fmt_msre(n("msre_final_etd_" + l0))},
                      {"final_etdb", fmt_msre(n("msre_final_etdb_" + l0))},
                      {"others_median_lambda095", fmt_msre(others_median(0.95))}};
  for (const char* l : {"etdb", "etd", "td", "gtd", "pgtd"})
    v.emplace_back(fmt::format("median_{}", l),
                   fmt_msre(n(fmt::format("msre_median_{}_{}", l, l0))));
  for (const char* l : {"etdb", "etd", "td", "gtd"})
    v.emplace_back(fmt::format("early_{}", l), fmt_msre(n(fmt::format("msre_early_{}_{}", l, l0))));
  for (const char* l : {"etd", "td", "gtd", "abtd"})
    v.emplace_back(fmt::format("lambda_ratio_{}", l), n(fmt::format("lambda_ratio_{}", l)));
  for (const LearnerName& l : kLearners)
    v.emplace_back(fmt::format("traces_gain_{}", l.name), n(fmt::format("traces_gain_{}", l.name)));
  for (const char* l : {"td", "ptd", "abtd"})
    for (const std::string& key : {l0, l95})
      v.emplace_back(fmt::format("final_{}_{}", l, key == l0 ? "lambda0" : "lambda095"),
                     fmt_msre(n(fmt::format("msre_final_{}_{}", l, key))));
  return v;
}

void declare_plots(Report& report, const Analysis& a) {
  for (double lambda : kTraces) {
    const std::string where = fmt::format("lambda={}", lambda);
    report.plot({.file = fmt::format("curves-lambda{}.png", lambda),
                 .title = fmt::format("Learning curves, λ = {} (figure {})", lambda,
                                      lambda == 0.0 ? "6.2" : "6.4"),
                 .xlabel = "time step",
                 .ylabel = "MSRE",
                 .series = {{.csv = "curves.csv",
                             .x = "step",
                             .y = "msre",
                             .yerr = "stderr",
                             .where = {where},
                             .split_by = "title"}},
                 .logy = true,
                 .caption = fmt::format(
                     "The MSRE over the evaluation samples of each learner's best setting at "
                     "λ = {} (ζ for ABTD), mean over {} runs with a standard-error band "
                     "(curves.csv).",
                     lambda, a.runs)});
    report.plot({.file = fmt::format("step-size-lambda{}.png", lambda),
                 .title = fmt::format("Step-size sensitivity, λ = {} (figure {})", lambda,
                                      lambda == 0.0 ? "6.3" : "6.5"),
                 .xlabel = "step size (0.1 x 2^x / 8)",
                 .ylabel = "asymptotic MSRE",
                 .series = {{.csv = "step_size.csv",
                             .x = "alpha",
                             .y = "asymptotic",
                             .yerr = "stderr",
                             .where = {where},
                             .split_by = "title"}},
                 .logx = true,
                 .logy = true,
                 .caption = "The asymptotic MSRE at each step size, best over η and β; gaps "
                            "are step sizes at which every setting diverged or ended above the "
                            "MSRE of w = 0 (step_size.csv)."});
  }
  report.plot(
      {.file = "lambda.png",
       .title = "Trace-parameter sensitivity",
       .xlabel = "λ (ζ for ABTD)",
       .ylabel = "best asymptotic MSRE",
       .series = {{.csv = "lambda.csv", .x = "lambda", .y = "asymptotic", .split_by = "title"}},
       .logy = true,
       .caption = "Each learner's lowest asymptotic MSRE at each λ, over α and the other "
                  "parameters (lambda.csv; the standard errors, there, are about 0.0013 "
                  "for every learner: they come mostly from the evaluation sets, which "
                  "all learners share run by run)."});
  report.plot({.file = "td-etd-by-lambda.png",
               .title = "TD(λ) and ETD(λ) over the step size (figure 6.6, AAMAS figure 3)",
               .xlabel = "step size (0.1 x 2^x / 8)",
               .ylabel = "asymptotic MSRE",
               .series = {{.csv = "step_size.csv",
                           .x = "alpha",
                           .y = "asymptotic",
                           .label = "TD, λ =",
                           .where = {"learner=td"},
                           .split_by = "lambda"},
                          {.csv = "step_size.csv",
                           .x = "alpha",
                           .y = "asymptotic",
                           .label = "ETD, λ =",
                           .where = {"learner=etd"},
                           .split_by = "lambda",
                           .style = "dashed"}},
               .logx = true,
               .logy = true,
               .caption = "One line per λ: TD(λ) solid, ETD(λ) dashed (step_size.csv)."});
  report.plot({.file = "gtd-by-eta.png",
               .title = "GTD(λ) over the step size, per η (figure 6.7)",
               .xlabel = "step size (0.1 x 2^x / 8)",
               .ylabel = "asymptotic MSRE",
               .series = {{.csv = "gtd_eta.csv",
                           .x = "alpha",
                           .y = "asymptotic",
                           .label = "λ = 0, η =",
                           .where = {"lambda=0"},
                           .split_by = "eta"},
                          {.csv = "gtd_eta.csv",
                           .x = "alpha",
                           .y = "asymptotic",
                           .label = "λ = 0.95, η =",
                           .where = {"lambda=0.95"},
                           .split_by = "eta",
                           .style = "dashed"}},
               .logx = true,
               .logy = true,
               .caption = "GTD(λ) at every η, λ = 0 solid and λ = 0.95 dashed (gtd_eta.csv)."});
  report.plot({.file = "etdb-by-beta.png",
               .title = "ETD(λ, β) over the step size, per β (figure 6.8)",
               .xlabel = "step size (0.1 x 2^x / 8)",
               .ylabel = "asymptotic MSRE",
               .series = {{.csv = "etdb_beta.csv",
                           .x = "alpha",
                           .y = "asymptotic",
                           .label = "λ = 0, β =",
                           .where = {"lambda=0"},
                           .split_by = "beta"},
                          {.csv = "etdb_beta.csv",
                           .x = "alpha",
                           .y = "asymptotic",
                           .label = "λ = 0.95, β =",
                           .where = {"lambda=0.95"},
                           .split_by = "beta",
                           .style = "dashed"}},
               .logx = true,
               .logy = true,
               .caption = "ETD(λ, β) at every β, λ = 0 solid and λ = 0.95 dashed "
                          "(etdb_beta.csv)."});
}

}  // namespace

Status write_report(const ExperimentOptions& options, const SweepSpec& spec,
                    const std::string& sweep_file, const Analysis& a, ExperimentResult& r,
                    double wall) {
  Result<ProseReport> made = start_report(
      kName, options, "thesis-dynamixel: ten off-policy learners on the Dynamixel prediction task");
  if (!made.ok()) return made.status();
  Report& report = made.value().report;
  const ReportTemplate& prose = made.value().prose;
  const RunShape shape = run_shape(options.quick);
  Result<std::string> note = prose.render(options.quick ? "quick-note" : "reduced-grid", {});
  if (!note.ok()) return note.status();
  if (Status s = prose.append(report, "setup",
                              {{"steps", shape.steps},
                               {"samples", shape.samples},
                               {"gap_min", shape.gap_min},
                               {"gap_max", shape.gap_max},
                               {"horizon", shape.horizon},
                               {"sweep_file", sweep_file},
                               {"runs", spec.runs},
                               {"settings", a.settings.size()},
                               {"cells", a.cells},
                               {"eval_every", shape.eval_every},
                               {"initial", fmt_msre(a.initial)},
                               {"mode_note", note.value()}});
      !s.ok())
    return s;
  report.heading("Findings: the thesis and ours");
  if (Status s = prose.append(report, "findings", findings_values(a, r)); !s.ok()) return s;
  if (Status s = prose.append(
          report, "why-so-close",
          {{"target_percent", 100.0 * r.number("runs_with_sample_at_target")},
           {"samples", shape.samples},
           {"td_with_target", fmt_msre(r.number("msre_final_td_lambda0_runs_with_target_sample"))},
           {"td_without", fmt_msre(r.number("msre_final_td_lambda0_runs_without"))}});
      !s.ok())
    return s;
  report.heading("Best settings at λ = 0 and λ = 0.95");
  Table best = best_table(a);
  Table shown(best.columns());
  for (const auto& row : best.rows())
    if (std::get<double>(row[2]) == 0.0 || std::get<double>(row[2]) == 0.95) shown.add(row);
  report.table(shown, 40);
  if (Status s = prose.append(report, "best-note"); !s.ok()) return s;
  report.heading("Figures");
  declare_plots(report, a);
  report.heading("Simplifications");
  if (Status s = prose.append(report, "simplifications"); !s.ok()) return s;
  report.heading("Files and time");
  r.set("wall_seconds", wall);
  for (const auto& [name, table] : {std::pair<const char*, Table>{"best.csv", best},
                                    {"curves.csv", curves_table(a)},
                                    {"step_size.csv", step_size_table(a)},
                                    {"lambda.csv", lambda_table(a)},
                                    {"gtd_eta.csv", by_param_table(a, "gtd", "eta")},
                                    {"etdb_beta.csv", by_param_table(a, "etdb", "beta")},
                                    {"numbers.csv", numbers_table(r)}})
    if (Status s = report.write_csv(name, table); !s.ok()) return s;
  if (Status s = prose.append(report, "files-and-time",
                              {{"wall", wall},
                               {"record_seconds", a.record_seconds},
                               {"sweep_seconds", a.sweep_seconds},
                               {"threads", worker_threads(options)},
                               {"quick_flag", std::string(options.quick ? " --quick" : "")}});
      !s.ok())
    return s;
  return report.finish(options.plots);
}

Result<ExperimentResult> run_experiment(const ExperimentOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (options.out_dir.empty())
    return Status::InvalidArgument("thesis-dynamixel: the experiment needs an output directory");
  const std::string sweep_file =
      options.quick ? "thesis-dynamixel-quick.toml" : "thesis-dynamixel.toml";
  Result<SweepSpec> loaded = shipped_sweep(sweep_file);
  if (!loaded.ok()) return loaded.status();
  SweepSpec spec = std::move(loaded).value();
  spec.seed = options.seed;  // run r uses seed + r

  const auto since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  progress(options, kName,
           fmt::format("simulating {} runs of {} steps and their evaluation samples", spec.runs,
                       run_shape(options.quick).steps));
  Recordings recordings;
  if (Status s = recordings.record(spec, options); !s.ok()) return s;
  const double record_seconds = since(t0);
  progress(
      options, kName,
      fmt::format("recorded in {:.0f} s; sweeping {} cells", record_seconds, spec.cells().size()));
  const SweepTask task = recordings.task();
  Result<SweepResult> swept = run_sweep(spec, task,
                                        {.out_dir = options.out_dir + "/sweep",
                                         .threads = worker_threads(options),
                                         .quick = options.quick,
                                         .progress = options.progress,
                                         .plots = options.plots});
  if (!swept.ok()) return swept.status();

  Analysis a{.settings = swept.value().settings,
             .runs = spec.runs,
             .cells = swept.value().cells,
             .record_seconds = record_seconds,
             .sweep_seconds = swept.value().wall_seconds};
  a.best = choose_best(a.settings);
  progress(options, kName, "learning curves of the best settings at lambda 0 and 0.95");
  if (Status s = learning_curves(spec, options, recordings, &a); !s.ok()) return s;
  ExperimentResult r = numbers(a);
  if (Status s = write_report(options, spec, sweep_file, a, r, since(t0)); !s.ok()) return s;
  r.wall_seconds = since(t0);
  return r;
}

}  // namespace dynamixel

Result<ExperimentResult> run_thesis_dynamixel(const ExperimentOptions& options) {
  return dynamixel::run_experiment(options);
}

}  // namespace horde::experiments
