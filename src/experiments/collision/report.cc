// thesis-collision, the experiment: the runs' data simulated in parallel, the
// sweep over them, and the report (its prose is
// src/experiments/templates/thesis-collision.md).
#include "horde/report/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <utility>

#include "experiments/collision/collision.h"
#include "experiments/common.h"
#include "experiments/experiments.h"
#include "experiments/report_template.h"
#include "horde/learners/registry.h"

namespace horde::experiments::collision {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// What the report says about one run's data.
struct RunSummary {
  std::size_t learning_steps = 0;
  std::size_t samples = 0;
  std::size_t simulated = 0;
  std::size_t reflex = 0;
  std::size_t bumps = 0;
  std::size_t zero_returns = 0;  // excursions that did not bump in 100 steps
  double mean_return = 0.0;
  double seconds = 0.0;
};

RunSummary summarise_run(const RunData& d, double seconds) {
  RunSummary s;
  s.learning_steps = d.steps.size();
  s.samples = d.samples.size();
  s.simulated = d.simulated_steps;
  for (const RunData::Cycle& c : d.cycles) {
    s.reflex += c.reflex;
    s.bumps += c.bumps;
    s.zero_returns += c.first_bump == 0 ? 1 : 0;
  }
  for (const RunData::Sample& x : d.samples) s.mean_return += x.ret;
  if (!d.samples.empty()) s.mean_return /= static_cast<double>(d.samples.size());
  s.seconds = seconds;
  return s;
}

std::string num(double v) { return fmt::format("{}", v); }

double plotted(double msre, double cap) { return std::isfinite(msre) && msre <= cap ? msre : kNaN; }

std::string title_of(const std::string& learner) {
  const LearnerInfo* info = find_learner(learner);
  return info ? std::string(info->title) : learner;
}

Status write_tables(const Study& s, const std::vector<RunSummary>& runs,
                    const ReportTemplate& prose, Report& report) {
  const double cap = 1.5 * s.zero_msre;
  Table run_table({"run", "learning_steps", "evaluation_samples", "mean_return",
                   "no_bump_excursions", "bumps", "reflex_steps", "simulated_steps", "seconds"});
  for (std::size_t r = 0; r < runs.size(); ++r)
    run_table.add({static_cast<std::int64_t>(r), static_cast<std::int64_t>(runs[r].learning_steps),
                   static_cast<std::int64_t>(runs[r].samples), runs[r].mean_return,
                   static_cast<std::int64_t>(runs[r].zero_returns),
                   static_cast<std::int64_t>(runs[r].bumps),
                   static_cast<std::int64_t>(runs[r].reflex),
                   static_cast<std::int64_t>(runs[r].simulated), runs[r].seconds});
  Table curves({"learner", "lambda", "step", "msre", "stderr", "plotted", "setting"});
  Table best({"learner", "title", "lambda", "setting", "asymptotic_msre", "stderr", "initial_msre",
              "final_msre", "runs"});
  Table alpha({"learner", "lambda", "alpha", "asymptotic_msre", "stderr", "plotted", "setting"});
  Table lambda({"learner", "lambda", "asymptotic_msre", "stderr", "setting"});
  Table studies({"learner", "lambda", "eta", "beta", "alpha", "asymptotic_msre", "stderr",
                 "plotted", "diverged", "curve"});
  for (const std::string& l : s.learners) {
    for (std::size_t k = 0; k < s.lambdas.size(); ++k) {
      const double lam = s.lambdas[k];
      for (const auto& [a, st] : step_sizes(s, l, k))
        alpha.add({l, lam, a, st ? st->asymptotic : kNaN, st ? st->stderr_ : kNaN,
                   st ? plotted(st->asymptotic, cap) : kNaN, st ? st->text : std::string()});
      const Setting* b = s.best_at(l, k);
      if (b == nullptr) continue;
      const Curve c = mean_curve(*b);
      for (std::size_t i = 0; i < c.x.size(); ++i)
        curves.add({l, lam, c.x[i], c.mean[i], c.stderr_[i], plotted(c.mean[i], cap), b->text});
      best.add({l, title_of(l), lam, b->text, b->asymptotic, b->stderr_, c.mean.front(),
                c.mean.back(), static_cast<std::int64_t>(b->runs.size())});
      lambda.add({l, lam, b->asymptotic, b->stderr_, b->text});
    }
  }
  for (const Setting& st : s.settings) {
    const double lam = st.param("lambda"), eta = st.param("eta"), beta = st.param("beta");
    std::string curve = fmt::format("{} lambda={}", st.learner, lam);
    if (!std::isnan(eta)) curve += fmt::format(" eta={}", eta);
    if (!std::isnan(beta)) curve += fmt::format(" beta={}", beta);
    studies.add({st.learner, lam, eta, beta, st.param("alpha"), st.asymptotic, st.stderr_,
                 st.diverged ? kNaN : plotted(st.asymptotic, cap),
                 static_cast<std::int64_t>(st.diverged ? 1 : 0), curve});
  }
  for (const auto& [name, t] : {std::pair<const char*, const Table*>{"runs.csv", &run_table},
                                {"learning_curves.csv", &curves},
                                {"best_settings.csv", &best},
                                {"step_size_sensitivity.csv", &alpha},
                                {"lambda_sensitivity.csv", &lambda},
                                {"parameter_studies.csv", &studies}})
    if (Status st = report.write_csv(name, *t); !st.ok()) return st;
  report.heading("The data");
  if (Status st = prose.append(report, "the-data"); !st.ok()) return st;
  report.table(run_table);
  report.heading("Best setting per learner");
  if (Status st = prose.append(report, "best-settings"); !st.ok()) return st;
  report.table(best, 100);
  return Status::Ok();
}

void declare_plots(const Study& s, Report& report) {
  const std::string lam0 = num(s.lambdas.front());
  const std::string lamx = num(s.lambdas.back());
  for (const std::string& lam : s.lambdas.size() > 1 ? std::vector<std::string>{lam0, lamx}
                                                     : std::vector<std::string>{lam0}) {
    const std::string fig = lam == lam0 ? "8.3" : "8.5";
    report.plot({.file = fmt::format("curves_lambda{}.png", lam),
                 .title = fmt::format("Learning curves, lambda = {} (thesis figure {})", lam, fig),
                 .xlabel = "learning step",
                 .ylabel = "MSRE",
                 .series = {{.csv = "learning_curves.csv",
                             .x = "step",
                             .y = "plotted",
                             .label = "",
                             .yerr = "stderr",
                             .where = {"lambda=" + lam},
                             .split_by = "learner"}},
                 .caption = "The best setting of each learner (lowest asymptotic MSRE); mean over "
                            "runs with a standard-error band; points above 1.5 times the MSRE of "
                            "w = 0 are left out (`learning_curves.csv`)."});
    report.plot({.file = fmt::format("step_size_lambda{}.png", lam),
                 .title = fmt::format("Step-size sensitivity, lambda = {} (thesis figure {})", lam,
                                      lam == lam0 ? "8.4" : "8.6"),
                 .xlabel = "alpha (per feature)",
                 .ylabel = "asymptotic MSRE",
                 .series = {{.csv = "step_size_sensitivity.csv",
                             .x = "alpha",
                             .y = "plotted",
                             .label = "",
                             .yerr = "stderr",
                             .where = {"lambda=" + lam},
                             .split_by = "learner",
                             .style = "line"}},
                 .logx = true,
                 .caption = "Best over the other parameters at each step size; points above 1.5 "
                            "times the MSRE of w = 0, and diverged ones, are left out "
                            "(`step_size_sensitivity.csv`)."});
  }
  if (s.lambdas.size() > 1) {
    report.plot(
        {.file = "lambda_sensitivity.png",
         .title = "Best asymptotic MSRE against lambda (zeta for ABTD)",
         .xlabel = "lambda",
         .ylabel = "asymptotic MSRE",
         .series = {{.csv = "lambda_sensitivity.csv",
                     .x = "lambda",
                     .y = "asymptotic_msre",
                     .label = "",
                     .yerr = "stderr",
                     .split_by = "learner",
                     .style = "line"}},
         .caption = "Each learner's best setting at each lambda (`lambda_sensitivity.csv`)."});
    std::vector<PlotSeries> traces;
    for (const char* l : {"td", "etd", "abtd"})
      traces.push_back({.csv = "parameter_studies.csv",
                        .x = "alpha",
                        .y = "plotted",
                        .label = "",
                        .where = {std::string("learner=") + l},
                        .split_by = "curve"});
    report.plot({.file = "figure_8_7.png",
                 .title = "TD, ETD and ABTD over the step size at each lambda (thesis figure 8.7)",
                 .xlabel = "alpha (per feature)",
                 .ylabel = "asymptotic MSRE",
                 .series = traces,
                 .logx = true,
                 .caption = "One line per learner and lambda (`parameter_studies.csv`)."});
  }
  report.plot({.file = "figure_8_8.png",
               .title = "GTD over the step size, per lambda and eta (thesis figure 8.8)",
               .xlabel = "alpha (per feature)",
               .ylabel = "asymptotic MSRE",
               .series = {{.csv = "parameter_studies.csv",
                           .x = "alpha",
                           .y = "plotted",
                           .label = "",
                           .where = {"learner=gtd"},
                           .split_by = "curve"}},
               .logx = true,
               .caption = "One line per (lambda, eta) (`parameter_studies.csv`)."});
  report.plot({.file = "figure_8_9.png",
               .title = "ETD(lambda, beta) over the step size, per beta (thesis figure 8.9)",
               .xlabel = "alpha (per feature)",
               .ylabel = "asymptotic MSRE",
               .series = {{.csv = "parameter_studies.csv",
                           .x = "alpha",
                           .y = "plotted",
                           .label = "",
                           .where = {"learner=etdb", "lambda=" + lam0},
                           .split_by = "curve"},
                          {.csv = "parameter_studies.csv",
                           .x = "alpha",
                           .y = "plotted",
                           .label = "",
                           .where = {"learner=td", "lambda=" + lam0},
                           .split_by = "curve",
                           .style = "dashed"},
                          {.csv = "parameter_studies.csv",
                           .x = "alpha",
                           .y = "plotted",
                           .label = "",
                           .where = {"learner=etd", "lambda=" + lam0},
                           .split_by = "curve",
                           .style = "dashed"}},
               .logx = true,
               .caption = "At the smallest lambda; TD (beta = 0) and ETD (beta = gamma) dashed "
                          "(`parameter_studies.csv`)."});
}

// "a b c" of the learners, ranked.
std::string ranking(const Study& s, std::size_t k) {
  std::vector<std::pair<double, std::string>> v;
  for (const std::string& l : s.learners)
    if (const Setting* b = s.best_at(l, k)) v.emplace_back(b->asymptotic, l);
  std::sort(v.begin(), v.end());
  std::string out;
  for (const auto& [m, l] : v) out += fmt::format("{}{} {:.4f}", out.empty() ? "" : ", ", l, m);
  return out;
}

Status write_findings(const Study& s, const ExperimentResult& r, const ReportTemplate& prose,
                      Report& report) {
  const double lam0 = s.lambdas.front(), lamx = s.lambdas.back();
  auto n = [&](const std::string& name) { return r.number(name); };
  std::string betas;
  for (double beta : values_of(s, "etdb", "beta"))
    betas += fmt::format("{}beta {}: {}", betas.empty() ? "" : ", ", beta,
                         n(fmt::format("{}_beta{}_converging_alphas", key("etdb", lam0), beta)));
  // The number key(l, lambda) + suffix, as the placeholder `name`.
  auto value = [&](std::string name, const char* l, double lambda, const char* suffix) {
    return std::pair<std::string, TemplateValue>(std::move(name), n(key(l, lambda) + suffix));
  };
  TemplateValues head = {{"lam0", lam0},
                         {"learners", s.learners.size()},
                         {"ranking_lam0", ranking(s, 0)},
                         {"spread_lam0", n(fmt::format("lambda{}_spread", lam0))}};
  for (const char* l : {"gtd", "etdb", "pgtd"})
    head.push_back(value(fmt::format("rank_{}_lam0", l), l, lam0, "_rank"));
  Result<std::string> text = prose.render("findings", head);
  if (!text.ok()) return text.status();
  std::string table = text.value() + "\n";
  if (s.lambdas.size() > 1) {
    TemplateValues mid = {{"lam0", lam0},
                          {"lamx", lamx},
                          {"spread_lam0", n(fmt::format("lambda{}_spread", lam0))},
                          {"spread_lamx", n(fmt::format("lambda{}_spread", lamx))},
                          {"ranking_lamx", ranking(s, s.lambdas.size() - 1)}};
    for (const char* l : {"abtd", "gtd"})
      mid.push_back(value(fmt::format("rank_{}_lamx", l), l, lamx, "_rank"));
    for (const char* l : {"etd", "td", "gtd", "abtd"}) {
      mid.push_back(value(fmt::format("msre_{}_lam0", l), l, lam0, "_asymptotic_msre"));
      mid.push_back(value(fmt::format("msre_{}_lamx", l), l, lamx, "_asymptotic_msre"));
    }
    for (const char* l : {"gtd", "htd", "gtd2"}) {
      mid.push_back(value(fmt::format("eta_spread_{}_lam0", l), l, lam0, "_eta_spread"));
      mid.push_back(value(fmt::format("eta_spread_{}_lamx", l), l, lamx, "_eta_spread"));
    }
    for (const char* l : {"abtd", "td"})
      mid.push_back(value(fmt::format("converging_{}_lamx", l), l, lamx, "_converging_alphas"));
    Result<std::string> rows = prose.render("findings-lambdas", mid);
    if (!rows.ok()) return rows.status();
    table += rows.value() + "\n";
  }
  TemplateValues tail = {{"lam0", lam0}, {"converging_etdb_betas", betas}};
  for (const char* l : {"etd", "td", "etdb"})
    tail.push_back(value(fmt::format("alpha_{}_lam0", l), l, lam0, "_best_alpha"));
  for (const char* l : {"td", "htd", "abtd", "gtd", "gtd2", "pgtd", "pgtd2", "etd", "etdb", "ptd"})
    tail.push_back(value(fmt::format("converging_{}_lam0", l), l, lam0, "_converging_alphas"));
  Result<std::string> rows = prose.render("findings-tail", tail);
  if (!rows.ok()) return rows.status();
  report.heading("Findings, the thesis' and ours");
  report.text(table + rows.value());
  return prose.append(report, "findings-note");
}

Status write_method(const ExperimentOptions& options, const SweepSpec& spec,
                    const ReportTemplate& prose, Report& report) {
  if (Status s = prose.append(report, "intro"); !s.ok()) return s;
  report.heading("What the thesis did, and what we do");
  return prose.append(report, "method",
                      {{"runs", spec.runs},
                       {"excursions", options.quick ? kQuickExcursions : kExcursions},
                       {"quick", std::string(options.quick ? " (quick mode)" : "")}});
}

}  // namespace

Result<ExperimentResult> run_experiment(const ExperimentOptions& options) {
  const Clock::time_point t0 = Clock::now();
  Result<SweepSpec> shipped = shipped_sweep(kSweepFile);
  if (!shipped.ok()) return shipped.status();
  SweepSpec spec = options.quick ? quick_spec(shipped.value()) : shipped.value();
  spec.seed = options.seed;
  const std::size_t threads = worker_threads(options);
  const std::size_t excursions = options.quick ? kQuickExcursions : kExcursions;

  // The runs' data first, all in parallel: the sweep runner prepares a run
  // when its first cell needs it, and the other threads then wait for it.
  std::vector<std::shared_ptr<const RunData>> data(spec.runs);
  std::vector<RunSummary> summaries(spec.runs);
  std::atomic<std::size_t> done{0};
  const Status prepared = parallel_for(spec.runs, threads, [&](std::size_t r) -> Status {
    const Clock::time_point t = Clock::now();
    Result<std::shared_ptr<const RunData>> d = prepare_data(spec.seed + r, excursions);
    if (!d.ok()) return d.status();
    data[r] = d.value();
    summaries[r] = summarise_run(*d.value(), seconds_since(t));
    progress(options, kName,
             fmt::format("run {} simulated ({}/{}): {} learning steps, {} samples, {} steps in "
                         "{:.0f} s",
                         r, ++done, spec.runs, summaries[r].learning_steps, summaries[r].samples,
                         summaries[r].simulated, summaries[r].seconds));
    return Status::Ok();
  });
  if (!prepared.ok()) return prepared;
  const double data_seconds = seconds_since(t0);

  // The sweep, handing the runner the prepared data (each run's is freed
  // once its cells are done) and keeping every cell's rows for the report.
  std::mutex mu;
  std::map<std::string, std::vector<SweepRow>> rows;
  SweepTask task = collision_task();
  task.prepare = [&](std::size_t run, std::uint64_t seed,
                     bool quick) -> Result<std::shared_ptr<const SweepRunData>> {
    {
      std::lock_guard<std::mutex> lock(mu);
      if (run < data.size() && data[run] != nullptr && seed == spec.seed + run &&
          quick == options.quick) {
        std::shared_ptr<const SweepRunData> d = std::move(data[run]);
        data[run].reset();
        return d;
      }
    }
    return prepare_run(run, seed, quick);
  };
  task.evaluate = [&mu, &rows](const SweepCell& cell, const SweepRunData& d,
                               bool quick) -> Result<std::vector<SweepRow>> {
    Result<std::vector<SweepRow>> r = evaluate_cell(cell, d, quick);
    if (r.ok()) {
      std::lock_guard<std::mutex> lock(mu);
      rows[cell.id()] = r.value();
    }
    return r;
  };
  // A fresh sweep every time: the report needs every cell's rows.
  const std::string sweep_dir = (fs::path(options.out_dir) / "sweep").string();
  std::error_code ec;
  fs::remove_all(sweep_dir, ec);
  Result<SweepResult> swept = run_sweep(spec, task,
                                        {.out_dir = sweep_dir,
                                         .threads = threads,
                                         .quick = options.quick,
                                         .max_runs = 0,
                                         .progress = options.progress,
                                         .plots = options.plots});
  if (!swept.ok()) return swept.status();

  Result<std::vector<Setting>> settings = collect(spec, rows);
  if (!settings.ok()) return settings.status();
  const Study study = make_study(std::move(settings).value());
  ExperimentResult result;
  set_numbers(study, &result);
  std::vector<double> per_run;
  double simulated = 0.0, sim_seconds = 0.0, reflex = 0.0, bumps = 0.0, zero = 0.0, ret = 0.0;
  for (const RunSummary& s : summaries) {
    per_run.push_back(static_cast<double>(s.learning_steps));
    simulated += static_cast<double>(s.simulated);
    sim_seconds += s.seconds;
    reflex += static_cast<double>(s.reflex);
    bumps += static_cast<double>(s.bumps);
    zero += static_cast<double>(s.zero_returns);
    ret += s.mean_return;
  }
  const double runs = static_cast<double>(spec.runs);
  result.set("runs", runs);
  result.set("excursions_per_run", static_cast<double>(excursions));
  result.set("learning_steps_per_run", mean(per_run));
  result.set("mean_return", ret / runs);
  result.set("no_bump_excursion_fraction", zero / (runs * static_cast<double>(excursions)));
  result.set("bumps_per_run", bumps / runs);
  result.set("reflex_step_fraction", reflex / simulated);
  result.set("simulated_steps_per_second", simulated / sim_seconds);
  result.set("data_seconds", data_seconds);
  result.set("sweep_seconds", swept.value().wall_seconds);
  result.set("cells", static_cast<double>(swept.value().cells));

  Result<ProseReport> made =
      start_report(kName, options, "Collision prediction on the Kobuki (thesis chapter 8)");
  if (!made.ok()) return made.status();
  Report& report = made.value().report;
  const ReportTemplate& prose = made.value().prose;
  if (Status s = write_method(options, spec, prose, report); !s.ok()) return s;
  if (Status s = write_tables(study, summaries, prose, report); !s.ok()) return s;
  report.heading("Figures");
  declare_plots(study, report);
  result.wall_seconds = seconds_since(t0);
  if (Status s = write_findings(study, result, prose, report); !s.ok()) return s;
  report.heading("Simplifications and cost");
  if (Status s = prose.append(report, "simplifications",
                              {{"steps_per_second", result.number("simulated_steps_per_second")},
                               {"reflex_percent", 100.0 * result.number("reflex_step_fraction")},
                               {"wall", result.wall_seconds},
                               {"data_seconds", data_seconds},
                               {"sweep_seconds", swept.value().wall_seconds},
                               {"cells", swept.value().cells},
                               {"threads", threads}});
      !s.ok())
    return s;
  if (Status s = report.finish(options.plots); !s.ok()) return s;
  result.wall_seconds = seconds_since(t0);
  return result;
}

}  // namespace horde::experiments::collision
