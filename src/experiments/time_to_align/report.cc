// thesis-time-to-align: the report (its prose is
// src/experiments/templates/thesis-time-to-align.md) and its CSVs.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "experiments/common.h"
#include "experiments/report_template.h"
#include "experiments/time_to_align/experiment.h"

namespace horde::experiments::time_to_align {
namespace {

double stddev(std::span<const double> v) {
  return standard_error(v) * std::sqrt(static_cast<double>(v.size()));
}

// The fraction of a learner's tests at its last point that turned the short
// way: a return no more than 10 steps short of the optimal policy's from the
// same start (the long way round takes 19 to 50 steps more from these starts).
double short_way_fraction(const LearnerResult& r, const Baselines& b) {
  const std::size_t last = r.points() - 1;
  double n = 0.0, good = 0.0;
  for (std::size_t i = 0; i < kStartHeadings.size(); ++i)
    for (double g : r.at(last, i + 1)) {
      n += 1.0;
      if (g >= b.optimal_from(i) - 10.0) good += 1.0;
    }
  return n > 0.0 ? good / n : kNaN;
}

// The learners whose number `prefix + learner`, times `sign`, is within
// `tolerance` of the best: "Q-learning" or "Q-learning and Greedy-ABQ(zeta)
// (within 0.5)".
std::string leaders(const std::vector<LearnerResult>& results, const ExperimentResult& numbers,
                    const std::string& prefix, double sign, double tolerance) {
  double best = -std::numeric_limits<double>::infinity();
  for (const LearnerResult& r : results)
    best = std::max(best, sign * numbers.number(prefix + r.learner));
  std::vector<std::string> names;
  for (const LearnerResult& r : results)
    if (sign * numbers.number(prefix + r.learner) >= best - tolerance)
      names.push_back(learner_title(r.learner));
  if (names.size() == 1) return names.front();
  return fmt::format("{} (within {})", fmt::join(names, " and "), tolerance);
}

// returns.csv (every test), returns_mean.csv (over runs), the summary table,
// and the numbers of each learner at each point; `steps` gets the points.
void returns_tables(const Findings& f, Table* returns, Table* means, Table* summary,
                    ExperimentResult* result, std::vector<double>* steps) {
  for (const LearnerResult& r : f.results) {
    for (std::size_t run = 0; run < r.runs.size(); ++run)
      for (const SweepRow& row : r.runs[run]->rows) {
        std::vector<Table::Cell> cells = {r.learner, static_cast<std::int64_t>(run),
                                          static_cast<std::int64_t>(row.x)};
        for (double m : row.metrics) cells.emplace_back(m);
        returns->add(std::move(cells));
      }
    for (std::size_t p = 0; p < r.points(); ++p) {
      const std::vector<double> v = r.at(p);
      const double step = r.runs.front()->rows[p].x;
      const double m = mean(v), se = standard_error(v), sd = stddev(v);
      means->add({r.learner, static_cast<std::int64_t>(step), m, se, sd,
                  *std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end())});
      summary->add(
          {learner_title(r.learner), r.setting, static_cast<std::int64_t>(step), m, se, sd});
      result->set(fmt::format("return_{}_{}", static_cast<std::int64_t>(step), r.learner), m);
      result->set(fmt::format("stddev_{}_{}", static_cast<std::int64_t>(step), r.learner), sd);
      if (p + 1 == r.points()) {
        result->set("return_final_" + r.learner, m);
        result->set("stddev_final_" + r.learner, sd);
        result->set("short_way_final_" + r.learner, short_way_fraction(r, *f.baselines));
      }
      if (&r == &f.results.front()) steps->push_back(step);
    }
  }
}

// Figure 7.2: q(o, a) after the last step, averaged over runs and per run.
void curve_tables(const Findings& f, const std::vector<std::string>& actions, Table* curves,
                  Table* curves_runs, ExperimentResult* result) {
  for (const LearnerResult& r : f.results) {
    const ActionValueCurve& first = r.runs.front()->curve;
    double largest = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < first.orientation.size(); ++k) {
      std::vector<Table::Cell> row = {r.learner, first.orientation[k]};
      for (std::size_t a = 0; a < actions.size(); ++a) {
        std::vector<double> v;
        for (std::size_t run = 0; run < r.runs.size(); ++run)
          v.push_back(r.runs[run]->curve.q[a][k]);
        row.emplace_back(mean(v));
        largest = std::max(largest, mean(v));
      }
      curves->add(std::move(row));
      for (std::size_t run = 0; run < r.runs.size(); ++run) {
        std::vector<Table::Cell> rr = {r.learner, static_cast<std::int64_t>(run),
                                       first.orientation[k]};
        for (std::size_t a = 0; a < actions.size(); ++a)
          rr.emplace_back(r.runs[run]->curve.q[a][k]);
        curves_runs->add(std::move(rr));
      }
    }
    // Every return is at most 0, so a positive action value is learned wrong.
    result->set("q_max_final_" + r.learner, largest);
  }
}

// How often the behaviour saw the station in the recordings.
double aligned_fraction(const Findings& f) {
  double aligned_states = 0.0, states = 0.0;
  for (std::size_t run = 0; run < f.runs; ++run) {
    auto data = f.collector->data(f.spec->seed + run);
    const auto* d = data ? dynamic_cast<const RunData*>(data.get()) : nullptr;
    if (d == nullptr) continue;
    for (const Batch& b : d->batches) {
      aligned_states += static_cast<double>(b.aligned_states);
      states += static_cast<double>(b.gamma.size());
    }
  }
  return states > 0 ? aligned_states / states : kNaN;
}

void declare_plots(const Findings& f, const std::vector<std::string>& actions,
                   const std::string& final_step, const Table& summary, Report& report) {
  report.heading("Figure 7.4: return of the greedy policy against the evaluation point");
  PlotSpec p{.file = "figure-7-4.png",
             .title = "Time to align: mean return over runs",
             .xlabel = "evaluation point (steps of behaviour data)",
             .ylabel = "return (steps to alignment, negated)",
             .caption =
                 "Mean over runs of the mean return from the 4 starts, with the "
                 "standard error over runs; dashed: the random behaviour and the "
                 "optimal policy (returns_mean.csv, reference.csv)."};
  for (const LearnerResult& r : f.results)
    p.series.push_back({.csv = "returns_mean.csv",
                        .x = "step",
                        .y = "return",
                        .label = learner_title(r.learner),
                        .yerr = "stderr",
                        .where = {"learner=" + r.learner}});
  for (const char* policy : {"policy=random behaviour", "policy=optimal policy"})
    p.series.push_back({.csv = "reference.csv",
                        .x = "step",
                        .y = "return",
                        .where = {policy},
                        .split_by = "policy",
                        .style = "dashed"});
  report.plot(std::move(p));
  for (const LearnerResult& r : f.results)
    report.plot({.file = fmt::format("figure-7-4-{}.png", r.learner),
                 .title = learner_title(r.learner),
                 .xlabel = "evaluation point (steps)",
                 .ylabel = "return",
                 .series = {{.csv = "returns.csv",
                             .x = "step",
                             .y = "return",
                             .label = "run",
                             .where = {"learner=" + r.learner},
                             .split_by = "run",
                             .style = "dashed"},
                            {.csv = "returns_mean.csv",
                             .x = "step",
                             .y = "return",
                             .label = "mean over runs",
                             .where = {"learner=" + r.learner}}},
                 .caption = fmt::format("As AAMAS figure 13: {} ({}), each run dashed, the mean "
                                        "solid (returns.csv).",
                                        learner_title(r.learner), r.setting)});
  report.table(summary);

  report.heading("Figure 7.2: action values against orientation");
  for (const LearnerResult& r : f.results) {
    PlotSpec q{.file = fmt::format("figure-7-2-{}.png", r.learner),
               .title = fmt::format("{} after {} steps", learner_title(r.learner), final_step),
               .xlabel = "orientation",
               .ylabel = "q(orientation, a)",
               .vlines = {0.0},
               .caption =
                   "Action values after the last step, mean over runs (action_values.csv; "
                   "each run in action_values_runs.csv). The optimal policy turns right "
                   "for orientations in (0, 1] and left below 0."};
    for (const std::string& a : actions)
      q.series.push_back({.csv = "action_values.csv",
                          .x = "orientation",
                          .y = a,
                          .label = a,
                          .where = {"learner=" + r.learner}});
    report.plot(std::move(q));
  }
}

// The findings table's lists: each learner's final return, the share of
// its tests that turned the short way, and its first point near optimal.
struct FindingTexts {
  std::string ranking, faster, short_way;
};

FindingTexts finding_texts(const Findings& f, const ExperimentResult& result,
                           double optimal_return) {
  FindingTexts t;
  for (const LearnerResult& r : f.results) {
    const double m = result.number("return_final_" + r.learner);
    const double sd = result.number("stddev_final_" + r.learner);
    t.ranking += fmt::format("{}{} {:.1f} (sd {:.1f})", t.ranking.empty() ? "" : ", ",
                             learner_title(r.learner), m, sd);
    t.short_way +=
        fmt::format("{}{} {:.0f}%", t.short_way.empty() ? "" : ", ", learner_title(r.learner),
                    100.0 * result.number("short_way_final_" + r.learner));
    // The first evaluation point whose mean is within 5 steps of optimal.
    std::string first = "never";
    for (std::size_t p = 0; p < r.points(); ++p)
      if (mean(r.at(p)) >= optimal_return - 5.0) {
        first = fmt::format("{} steps", r.runs.front()->rows[p].x);
        break;
      }
    t.faster +=
        fmt::format("{}{}: {}", t.faster.empty() ? "" : "; ", learner_title(r.learner), first);
  }
  return t;
}

// The means of the eta study, per eta, into a table and the numbers.
Table eta_means(const Table& study, double optimal_return, ExperimentResult* result) {
  Table t({"eta", "mean return", "stderr", "runs within 5 steps of optimal", "mean max q"});
  for (double eta : kEtaStudy) {
    std::vector<double> g, m;
    for (const auto& row : study.rows())
      if (std::get<double>(row[0]) == eta) {
        g.push_back(std::get<double>(row[2]));
        m.push_back(std::get<double>(row[3]));
      }
    const auto good =
        std::count_if(g.begin(), g.end(), [&](double v) { return v >= optimal_return - 5.0; });
    t.add({eta, mean(g), standard_error(g), static_cast<std::int64_t>(good), mean(m)});
    result->set(fmt::format("gq_eta_{}_return", eta), mean(g));
  }
  return t;
}

}  // namespace

Result<ExperimentResult> write_report(const ExperimentOptions& options, const Findings& f) {
  const Result<HordeSpec>& horde_spec = align_spec();
  if (!horde_spec.ok()) return horde_spec.status();
  const std::vector<std::string>& actions = horde_spec.value().actions;
  Result<ProseReport> made = start_report(
      kName, options, "Time to align: Q-learning, Greedy-GQ and Greedy-ABQ on the Kobuki");
  if (!made.ok()) return made.status();
  Report& report = made.value().report;
  const ReportTemplate& prose = made.value().prose;
  ExperimentResult result;

  std::vector<std::string> cols = {"learner", "run", "step"};
  for (const std::string& m : metric_names()) cols.push_back(m);
  Table returns(cols);
  Table means({"learner", "step", "return", "stderr", "stddev", "min", "max"});
  Table reference({"policy", "step", "return"});
  Table summary({"learner", "setting", "step", "mean return", "stderr", "sd over runs"});
  std::vector<double> steps;
  returns_tables(f, &returns, &means, &summary, &result, &steps);
  const Baselines& base = *f.baselines;
  const double random_return = base.mean(true), optimal_return = base.mean(false);
  result.set("return_random", random_return);
  result.set("return_optimal", optimal_return);
  for (double step : steps) {
    reference.add(
        {std::string("random behaviour"), static_cast<std::int64_t>(step), random_return});
    reference.add({std::string("optimal policy"), static_cast<std::int64_t>(step), optimal_return});
  }
  Table baseline_table({"policy", "start_heading", "episode", "return"});
  for (std::size_t i = 0; i < kStartHeadings.size(); ++i) {
    for (std::size_t e = 0; e < base.random[i].size(); ++e)
      baseline_table.add({std::string("random"), kStartHeadings[i], static_cast<std::int64_t>(e),
                          base.random[i][e]});
    for (std::size_t e = 0; e < base.optimal[i].size(); ++e)
      baseline_table.add({std::string("optimal"), kStartHeadings[i], static_cast<std::int64_t>(e),
                          base.optimal[i][e]});
  }
  std::vector<std::string> qcols = {"learner", "orientation"};
  std::vector<std::string> qrun_cols = {"learner", "run", "orientation"};
  for (const std::string& a : actions) qcols.push_back(a), qrun_cols.push_back(a);
  Table curves(qcols), curves_runs(qrun_cols);
  curve_tables(f, actions, &curves, &curves_runs, &result);
  for (const auto& [name, table] : {std::pair<const char*, const Table*>{"returns.csv", &returns},
                                    {"returns_mean.csv", &means},
                                    {"reference.csv", &reference},
                                    {"baselines.csv", &baseline_table},
                                    {"action_values.csv", &curves},
                                    {"action_values_runs.csv", &curves_runs}})
    if (Status s = report.write_csv(name, *table); !s.ok()) return s;
  result.set("behaviour_aligned_fraction", aligned_fraction(f));

  const FindingTexts texts = finding_texts(f, result, optimal_return);
  const std::string final_step =
      steps.empty() ? std::string("?") : fmt::format("{}", static_cast<std::int64_t>(steps.back()));
  const std::size_t batches = options.quick ? kQuickBatches : kBatchesPerRun;
  const std::size_t repeats = options.quick ? kQuickRandomRepeats : kRandomRepeats;
  std::string quick_note;
  if (options.quick) {
    Result<std::string> q = prose.render(
        "quick-note", {{"runs", f.runs}, {"batches", batches}, {"random_repeats", repeats}});
    if (!q.ok()) return q.status();
    quick_note = " " + q.value();
  }
  report.heading("What the thesis did");
  if (Status s = prose.append(report, "what-the-thesis-did"); !s.ok()) return s;
  report.heading("What we did");
  if (Status s =
          prose.append(report, "what-we-did",
                       {{"batches", batches},
                        {"batch_steps", kBatchSteps},
                        {"aligned_jitter", kAlignedJitter},
                        {"opposite_jitter", kOppositeJitter},
                        {"seed", f.spec->seed},
                        {"start_headings", fmt::format("{}", fmt::join(kStartHeadings, ", "))},
                        {"test_steps", kTestSteps},
                        {"random_repeats", repeats},
                        {"aligned_percent", 100.0 * result.number("behaviour_aligned_fraction")},
                        {"quick_note", quick_note}});
      !s.ok())
    return s;
  declare_plots(f, actions, final_step, summary, report);

  report.heading("Findings, ours beside the thesis'");
  if (Status s =
          prose.append(report, "findings",
                       {{"optimal_return", optimal_return},
                        {"random_return", random_return},
                        {"final_step", final_step},
                        {"short_way", texts.short_way},
                        {"ranking", texts.ranking},
                        {"best_mean", leaders(f.results, result, "return_final_", +1.0, 0.5)},
                        {"smallest_spread", leaders(f.results, result, "stddev_final_", -1.0, 0.5)},
                        {"first_within_5", texts.faster}});
      !s.ok())
    return s;
  if (f.eta_study) {
    if (Status s = report.write_csv("gq_eta.csv", *f.eta_study); !s.ok()) return s;
    const Table eta = eta_means(*f.eta_study, optimal_return, &result);
    report.heading("Greedy-GQ's second step size");
    if (Status s = prose.append(report, "eta-study", {{"runs", f.runs}}); !s.ok()) return s;
    report.table(eta);
  }
  report.heading("Simplifications and where the simulation differs");
  if (Status s = prose.append(report, "simplifications"); !s.ok()) return s;

  report.heading("The horde file");
  if (auto file = shipped_text(kHordeFile); file.ok())
    report.text("```toml\n" + file.value() + "```");

  const double wall = std::chrono::duration<double>(Clock::now() - f.start).count();
  report.heading("Wall time");
  if (Status s = prose.append(report, "wall-time",
                              {{"wall", wall},
                               {"threads", worker_threads(options)},
                               {"sweep_seconds", f.sweep_seconds},
                               {"runs", f.runs},
                               {"cells", f.cells},
                               {"quick_flag", std::string(options.quick ? " --quick" : "")}});
      !s.ok())
    return s;
  if (Status s = report.finish(options.plots); !s.ok()) return s;
  result.wall_seconds = wall;
  return result;
}

}  // namespace horde::experiments::time_to_align
