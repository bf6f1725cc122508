// horde-spinning-control: the experiment and its report (its prose is
// src/experiments/templates/horde-spinning-control.md).
#include "horde/report/report.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "experiments/common.h"
#include "experiments/experiments.h"
#include "experiments/report_template.h"
#include "experiments/spinning_control/spinning_control.h"
#include "horde/util/random.h"

namespace horde::experiments {
namespace spinning_control {
namespace {

// Headings unwrapped into a continuous angle, so a spin climbs instead of
// jumping at +-180 degrees.
std::vector<double> unwrap_degrees(std::vector<double> h) {
  for (std::size_t i = 1; i < h.size(); ++i) {
    while (h[i] - h[i - 1] > 180.0) h[i] -= 360.0;
    while (h[i] - h[i - 1] < -180.0) h[i] += 360.0;
  }
  return h;
}

// The per-demon findings, in demon order.
struct Finding {
  std::string sensor;
  double random = 0, best = 0, final_off = 0, final_off_se = 0;
  double off_steps = std::nan(""), on_steps = std::nan(""), final_on = std::nan("");
};

std::vector<Finding> summarise(const Setup& s, const Plan& plan, const Results& r) {
  std::vector<Finding> f(s.spec.demons.size());
  for (std::size_t k = 0; k < f.size(); ++k) {
    f[k].sensor = s.cumulant_name[k];
    std::vector<double> random;
    for (const std::vector<double>& run : r.random) random.push_back(run[k]);
    f[k].random = mean(random);
    f[k].best = -std::numeric_limits<double>::infinity();
    for (const std::vector<double>& run : r.oracle) f[k].best = std::max(f[k].best, run[k]);
    std::vector<double> off_steps, off_scores, on_steps, on_scores;
    for (const CurvePoint& p : r.curves) {
      if (p.demon != k) continue;
      auto& steps = p.phase == "off-policy" ? off_steps : on_steps;
      auto& scores = p.phase == "off-policy" ? off_scores : on_scores;
      steps.push_back(static_cast<double>(p.step));
      scores.push_back(mean(p.scores));
      if (p.phase == "off-policy") f[k].final_off_se = standard_error(p.scores);
    }
    f[k].final_off = off_scores.back();
    if (!on_scores.empty()) f[k].final_on = on_scores.back();
    // Competence: `competence` of the way from the behaviour's score to the
    // off-policy demon's final one (undefined when it did not beat random).
    if (f[k].final_off > f[k].random) {
      const double target = f[k].random + plan.competence * (f[k].final_off - f[k].random);
      f[k].off_steps = steps_to_reach(off_steps, off_scores, target);
      if (!on_scores.empty()) f[k].on_steps = steps_to_reach(on_steps, on_scores, target);
    }
  }
  return f;
}

Status write_report(const Setup& s, const Plan& plan, const Results& r,
                    const std::vector<Finding>& findings, const ExperimentOptions& options,
                    double wall_seconds) {
  Result<ProseReport> made =
      start_report(kName, options, "Horde: off-policy learning of eight spinning control policies");
  if (!made.ok()) return made.status();
  Report& report = made.value().report;
  const ReportTemplate& prose = made.value().prose;

  Table curves({"phase", "demon", "sensor", "step", "mean", "se"});
  Table runs({"phase", "demon", "sensor", "step", "start_heading", "repetition", "score"});
  for (const CurvePoint& p : r.curves) {
    const std::string& sensor = s.cumulant_name[p.demon];
    curves.add({p.phase, s.spec.demons[p.demon].name, sensor, static_cast<std::int64_t>(p.step),
                mean(p.scores), standard_error(p.scores)});
    for (std::size_t i = 0; i < p.scores.size(); ++i)
      runs.add({p.phase, s.spec.demons[p.demon].name, sensor, static_cast<std::int64_t>(p.step),
                plan.start_headings[i / plan.repetitions],
                static_cast<std::int64_t>(i % plan.repetitions), p.scores[i]});
  }
  Table summary({"sensor", "random", "best", "final_offpolicy", "final_offpolicy_se",
                 "fraction_of_gain", "offpolicy_steps", "onpolicy_steps", "final_onpolicy"});
  for (const Finding& f : findings)
    summary.add({f.sensor, f.random, f.best, f.final_off, f.final_off_se,
                 (f.final_off - f.random) / (f.best - f.random), f.off_steps, f.on_steps,
                 f.final_on});
  Table oracle({"policy", "sensor", "score"});
  for (std::size_t i = 0; i < r.oracle.size(); ++i)
    for (std::size_t k = 0; k < findings.size(); ++k)
      oracle.add({r.oracle_label[i], findings[k].sensor, r.oracle[i][k]});
  Table traces({"demon", "sensor", "step", "heading_deg"});
  for (std::size_t k = 0; k < r.traces.size(); ++k) {
    const std::vector<double> h = unwrap_degrees(r.traces[k]);
    for (std::size_t t = 0; t < h.size(); ++t)
      traces.add({s.spec.demons[k].name, findings[k].sensor, static_cast<std::int64_t>(t), h[t]});
  }
  for (const auto& [file, table] :
       {std::pair<const char*, const Table*>{"learning_curves.csv", &curves},
        {"evaluation_runs.csv", &runs},
        {"summary.csv", &summary},
        {"upper_bound_runs.csv", &oracle},
        {"policy_headings.csv", &traces}})
    if (Status st = report.write_csv(file, *table); !st.ok()) return st;

  report.heading("What the paper did");
  if (Status st = prose.append(report, "what-the-paper-did"); !st.ok()) return st;
  report.heading("What we did");
  const DemonSpec& d0 = s.spec.demons[0];
  if (Status st = prose.append(report, "what-we-did",
                               {{"start_x", kStartX},
                                {"start_y", kStartY},
                                {"first_cumulant", d0.cumulant.text},
                                {"file_alpha", s.file_alpha},
                                {"file_alpha_h", s.file_alpha_h},
                                {"alpha", d0.learner.params.alpha},
                                {"alpha_h", d0.learner.params.alpha_h}});
      !st.ok())
    return st;
  if (Status st = prose.append(
          report, "evaluation",
          {{"offpolicy_steps", plan.offpolicy_steps},
           {"offpolicy_every", plan.offpolicy_every},
           {"demons", s.spec.demons.size()},
           {"eval_steps", plan.eval_steps},
           {"repetitions", plan.repetitions},
           {"start_headings", fmt::format("{}", fmt::join(plan.start_headings, ", "))},
           {"oracle_headings", plan.oracle_headings},
           {"onpolicy_demons",
            plan.onpolicy_demons.empty() ? s.spec.demons.size() : plan.onpolicy_demons.size()},
           {"onpolicy_steps", plan.onpolicy_steps},
           {"onpolicy_epsilon", plan.onpolicy_epsilon},
           {"onpolicy_every", plan.onpolicy_every},
           {"competence_percent", 100.0 * plan.competence}});
      !st.ok())
    return st;
  report.heading("Results");
  report.table(summary);
  report.plot(
      {.file = "learning_curves.png",
       .title = "Off-policy learning curves (figure 5)",
       .xlabel = "time steps of off-policy training",
       .ylabel = "mean normalised reward, greedy policy, learning off",
       .series = {{.csv = "learning_curves.csv",
                   .x = "step",
                   .y = "mean",
                   .label = "",
                   .yerr = "se",
                   .where = {"phase=off-policy"},
                   .split_by = "sensor"}},
       .caption = fmt::format("Each point: {} evaluation runs of {} steps.",
                              plan.start_headings.size() * plan.repetitions, plan.eval_steps)});
  report.plot({.file = "onpolicy_curves.png",
               .title = "One demon at a time, learned on-policy",
               .xlabel = "time steps of on-policy training",
               .ylabel = "mean normalised reward, greedy policy, learning off",
               .series = {{.csv = "learning_curves.csv",
                           .x = "step",
                           .y = "mean",
                           .label = "",
                           .yerr = "se",
                           .where = {"phase=on-policy"},
                           .split_by = "sensor"}},
               .caption = "Compare with the off-policy curves, where all eight learned at once."});
  report.plot({.file = "policy_headings.png",
               .title = "The final policies from the standard start (figure 4)",
               .xlabel = "time step (0.1 s)",
               .ylabel = "heading (degrees, unwrapped)",
               .series = {{.csv = "policy_headings.csv",
                           .x = "step",
                           .y = "heading_deg",
                           .label = "",
                           .split_by = "sensor"}},
               .caption = "The heading from the magnetometer under each demon's greedy policy."});
  report.heading("Simplifications");
  if (Status st = prose.append(report, "simplifications"); !st.ok()) return st;
  if (Status st = prose.append(report, "wall-time",
                               {{"wall", wall_seconds}, {"threads", worker_threads(options)}});
      !st.ok())
    return st;
  return report.finish(options.plots);
}

}  // namespace
Result<ExperimentResult> run_experiment(const ExperimentOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const Plan plan = make_plan(options.quick);
  Result<Setup> made = make_setup(options.seed);
  if (!made.ok()) return made.status();
  const Setup& s = made.value();

  // The learning runs are independent: the off-policy horde and each
  // on-policy demon, in parallel.
  std::vector<std::size_t> on_demons = plan.onpolicy_demons;
  if (on_demons.empty())
    for (std::size_t k = 0; k < s.spec.demons.size(); ++k) on_demons.push_back(k);
  std::vector<std::vector<Snapshot>> learned(1 + on_demons.size());
  RunProgress ticker(options, kName, "learning runs", learned.size(), std::chrono::seconds(5));
  Status st = parallel_for(learned.size(), worker_threads(options), [&](std::size_t j) -> Status {
    Result<std::vector<Snapshot>> snaps = Status::InvalidArgument("unset");
    if (j == 0) {
      snaps = learn(s, s.spec, plan, plan.offpolicy_steps, plan.offpolicy_every,
                    derive_seed(options.seed, {20}));
    } else {
      Result<HordeSpec> one = onpolicy_spec(s.spec, on_demons[j - 1], plan.onpolicy_epsilon);
      if (!one.ok()) return one.status();
      snaps = learn(s, one.value(), plan, plan.onpolicy_steps, plan.onpolicy_every,
                    derive_seed(options.seed, {21, on_demons[j - 1]}));
    }
    if (!snaps.ok()) return snaps.status();
    learned[j] = std::move(snaps).value();
    ticker.done();
    return Status::Ok();
  });
  if (!st.ok()) return st;

  Results results;
  const std::vector<std::vector<Snapshot>> onpolicy(learned.begin() + 1, learned.end());
  if (Status e = evaluate(s, plan, learned[0], onpolicy, options, &results); !e.ok()) return e;
  const std::vector<Finding> findings = summarise(s, plan, results);

  ExperimentResult result;
  std::size_t beating = 0;
  for (const Finding& f : findings) {
    result.set("final_" + f.sensor, f.final_off);
    result.set("random_" + f.sensor, f.random);
    result.set("best_" + f.sensor, f.best);
    result.set("offpolicy_steps_" + f.sensor, f.off_steps);
    result.set("onpolicy_steps_" + f.sensor, f.on_steps);
    if (f.final_off > f.random) ++beating;
  }
  result.set("demons_beating_random", static_cast<double>(beating));
  std::size_t frozen = learned[0].back().frozen;
  for (std::size_t j = 1; j < learned.size(); ++j) frozen += learned[j].back().frozen;
  result.set("frozen_demons", static_cast<double>(frozen));
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (Status w = write_report(s, plan, results, findings, options, result.wall_seconds); !w.ok())
    return w;
  return result;
}

}  // namespace spinning_control

Result<ExperimentResult> run_horde_spinning_control(const ExperimentOptions& options) {
  return spinning_control::run_experiment(options);
}

}  // namespace horde::experiments
