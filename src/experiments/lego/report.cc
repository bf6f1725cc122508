// lego-light-seeker: the experiment and its report (its prose is
// src/experiments/templates/lego-light-seeker.md).
#include "horde/report/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "experiments/common.h"
#include "experiments/experiments.h"
#include "experiments/lego/lego.h"
#include "experiments/report_template.h"

namespace horde::experiments {
namespace lego {
namespace {

std::string fmt_pm(double v, double se) { return fmt::format("{:.1f} ± {:.1f}", v, se); }

}  // namespace

Status write_report(const ExperimentOptions& options, const Shape& shape, const Question& q,
                    const std::vector<AgentConfig>& agents,
                    const std::vector<AgentSummary>& summaries,
                    const std::vector<std::vector<double>>& noise, ExperimentResult* out,
                    double wall) {
  Result<ProseReport> made =
      start_report(kName, options, "Lego light seeker (tables 1-3, figures 2-4)");
  if (!made.ok()) return made.status();
  Report& report = made.value().report;
  const ReportTemplate& prose = made.value().prose;

  // Figure 2.
  Table samples({"sample", "level", "reading"});
  Table noise_stats({"level", "samples", "mean", "sd", "min", "max", "paper_mean"});
  const double paper_levels[] = {22.5, 60.0};
  for (std::size_t l = 0; l < noise.size(); ++l) {
    const std::vector<double>& v = noise[l];
    double ss = 0.0;
    const double m = mean(v);
    for (std::size_t k = 0; k < v.size(); ++k) {
      samples.add({static_cast<std::int64_t>(k + 1), paper_levels[l], v[k]});
      ss += (v[k] - m) * (v[k] - m);
    }
    const double sd = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
    noise_stats.add({paper_levels[l], static_cast<std::int64_t>(v.size()), m, sd,
                     *std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end()),
                     paper_levels[l]});
    const std::string key = l == 0 ? "low" : "high";
    out->set("light_" + key + "_mean", m);
    out->set("light_" + key + "_sd", sd);
  }
  if (Status s = report.write_csv("figure2_samples.csv", samples); !s.ok()) return s;
  if (Status s = report.write_csv("figure2_noise.csv", noise_stats); !s.ok()) return s;

  // Tables 1-3 and the curves of Figures 3-4.
  Table tables({"agent", "table", "epsilon", "gamma", "initial_weights", "total_steps",
                "total_steps_se", "average_3_best", "average_3_best_se", "manual_resets",
                "manual_resets_se", "mean_steps_per_episode", "episodes_not_reached",
                "paper_total_steps", "paper_average_3_best", "paper_manual_resets"});
  Table curves({"agent", "episode", "steps", "steps_se"});
  for (std::size_t i = 0; i < agents.size(); ++i) {
    const AgentConfig& c = agents[i];
    const AgentSummary& s = summaries[i];
    const std::string table = c.hand_coded ? "1" : (c.gamma != q.gamma ? "3" : "2");
    const std::string init = c.hand_coded ? "Table 1" : fmt::format("[{:g}, {:g})", c.w_lo, c.w_hi);
    tables.add({c.label, table, c.epsilon, c.gamma, init, s.total, s.total_se, s.best3, s.best3_se,
                s.resets, s.resets_se, s.mean_steps, s.not_reached, c.paper_total, c.paper_best3,
                c.paper_resets});
    for (std::size_t e = 0; e < s.curve.size(); ++e)
      curves.add({c.key, static_cast<std::int64_t>(e + 1), s.curve[e], s.curve_se[e]});
    if (c.hand_coded) {
      out->set(c.key == "hand_coded" ? "hand_coded_steps" : c.key + "_steps", s.mean_steps);
      out->set(c.key + "_resets_per_10_episodes", s.resets_per_10);
    } else {
      out->set(c.key + "_total_steps", s.total);
      out->set(c.key + "_best3", s.best3);
      out->set(c.key + "_manual_resets", s.resets);
      out->set(c.key + "_first_episode", s.curve.front());
      out->set(c.key + "_not_reached", s.not_reached);
    }
  }
  if (Status s = report.write_csv("tables.csv", tables); !s.ok()) return s;
  Table weights({"agent", "action", "left", "middle", "right"});
  for (std::size_t i = 0; i < agents.size(); ++i)
    for (std::size_t a = 0; a < kActions; ++a) {
      const double* w = &summaries[i].weights[a * kReadings];
      weights.add({agents[i].key, q.spec.actions[a], w[0], w[1], w[2]});
    }
  if (Status s = report.write_csv("final_weights.csv", weights); !s.ok()) return s;
  if (Status s = report.write_csv("episodes.csv", curves); !s.ok()) return s;

  report.heading("What the paper did and found");
  if (Status s = prose.append(report, "what-the-paper-did"); !s.ok()) return s;
  report.heading("What we did");
  if (Status s = prose.append(report, "what-we-did",
                              {{"horde_file", std::string(kHordeFile)},
                               {"learner", q.demon().learner.algorithm},
                               {"alpha", q.demon().learner.params.alpha},
                               {"episodes", shape.episodes},
                               {"runs_per_set", shape.runs_per_set},
                               {"sets", shape.sets},
                               {"seed", options.seed},
                               {"max_steps", shape.max_steps}});
      !s.ok())
    return s;

  report.heading("Table 1: the hand-coded agent");
  Table t1({"epsilon", "steps_per_episode", "paper_steps", "manual_resets_per_10_episodes",
            "paper_resets"});
  for (std::size_t i = 0; i < agents.size(); ++i) {
    if (!agents[i].hand_coded) continue;
    t1.add({agents[i].epsilon, summaries[i].mean_steps, paper_hand_coded(agents[i].key),
            summaries[i].resets_per_10, agents[i].epsilon == 0.2 ? 2.0 : 0.0});
  }
  report.table(t1);
  if (Status s = prose.append(report, "table-1-note"); !s.ok()) return s;

  report.heading("Tables 2 and 3: the learning agents");
  Table t23({"agent", "total_steps", "average_3_best", "manual_resets", "paper_total",
             "paper_3_best", "paper_resets", "not_reached"});
  for (std::size_t i = 0; i < agents.size(); ++i) {
    const AgentConfig& c = agents[i];
    const AgentSummary& s = summaries[i];
    if (c.hand_coded) continue;
    t23.add({c.label, fmt_pm(s.total, s.total_se), fmt_pm(s.best3, s.best3_se),
             fmt_pm(s.resets, s.resets_se), c.paper_total, c.paper_best3, c.paper_resets,
             s.not_reached});
  }
  report.table(t23);

  std::vector<PlotSeries> fig3, fig4;
  for (const AgentConfig& c : agents) {
    if (c.hand_coded) continue;
    PlotSeries s{.csv = "episodes.csv",
                 .x = "episode",
                 .y = "steps",
                 .label = c.label,
                 .yerr = "steps_se",
                 .where = {"agent=" + c.key}};
    if (c.gamma == q.gamma) fig3.push_back(s);
    if (c.epsilon == 0.2 && c.w_hi < 1.0) fig4.push_back(s);
  }
  report.plot({.file = "figure3.png",
               .title = "Figure 3: steps per episode (mean over runs)",
               .xlabel = "episode",
               .ylabel = "steps to the goal",
               .series = fig3,
               .caption = "epsilon 0.1 / 0.2 with small random (rand.) or optimistic (OIV) "
                          "initial weights; bands: standard error over runs."});
  report.plot({.file = "figure4.png",
               .title = "Figure 4: effect of the discount rate (epsilon 0.2, rand.)",
               .xlabel = "episode",
               .ylabel = "steps to the goal",
               .series = fig4,
               .caption = "gamma = 0 is Table 2's epsilon = 0.2, rand. agent."});
  report.heading("Figure 2: the light sensor's noise");
  report.table(noise_stats);
  report.plot({.file = "figure2.png",
               .title = "Figure 2: light samples at two light levels",
               .xlabel = "sample",
               .ylabel = "light reading",
               .series = {{.csv = "figure2_samples.csv",
                           .x = "sample",
                           .y = "reading",
                           .where = {"level=22.5"},
                           .split_by = "level",
                           .style = "points"},
                          {.csv = "figure2_samples.csv",
                           .x = "sample",
                           .y = "reading",
                           .where = {"level=60"},
                           .split_by = "level",
                           .style = "points"}},
               .caption = "Readings straight ahead at two distances from the lamp (one sample "
                          "per reseeded reading)."});
  report.heading("Simplifications");
  if (Status s = prose.append(report, "simplifications"); !s.ok()) return s;
  if (Status s = prose.append(report, "wall-time", wall_time_values(wall, options)); !s.ok())
    return s;
  return report.finish(options.plots);
}

Result<ExperimentResult> run_experiment(const ExperimentOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Result<std::unique_ptr<Robot>> probe = make_robot("lego", {});
  if (!probe.ok()) return probe.status();
  Result<Question> question = read_question(probe.value()->info());
  if (!question.ok()) return question.status();
  const Question& q = question.value();
  const Shape shape = options.quick ? kQuick : kFull;

  std::vector<AgentConfig> agents;
  for (const AgentConfig& c : all_agents(q))
    if (shape.all_agents || c.key == kQuickAgent || c.key == "hand_coded") agents.push_back(c);
  const std::size_t runs = shape.runs_per_set * shape.sets;
  // One task per (agent, run), and one for Figure 2's samples.
  const std::size_t tasks = agents.size() * runs;
  std::vector<RunResult> results(tasks);
  std::vector<std::vector<double>> noise;
  RunProgress bar(options, kName, "runs", tasks, std::chrono::seconds(3));
  Status s = parallel_for(tasks + 1, worker_threads(options), [&](std::size_t k) -> Status {
    if (k == tasks) {
      Result<std::vector<std::vector<double>>> n = noise_samples(options.seed, shape.noise_samples);
      if (!n.ok()) return n.status();
      noise = std::move(n).value();
      return Status::Ok();
    }
    const std::size_t agent = k / runs, run = k % runs;
    Result<RunResult> r = run_agent(q, agents[agent], options.seed + run, shape);
    if (!r.ok()) return r.status();
    results[k] = std::move(r).value();
    bar.done();
    return Status::Ok();
  });
  if (!s.ok()) return s;

  std::vector<AgentSummary> summaries;
  for (std::size_t a = 0; a < agents.size(); ++a)
    summaries.push_back(
        summarize(std::span<const RunResult>(results).subspan(a * runs, runs), shape));
  ExperimentResult out;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (Status w = write_report(options, shape, q, agents, summaries, noise, &out, wall); !w.ok())
    return w;
  out.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace lego

Result<ExperimentResult> run_lego_light_seeker(const ExperimentOptions& options) {
  return lego::run_experiment(options);
}

}  // namespace horde::experiments
