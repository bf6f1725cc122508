// horde-time-to-obstacle: the first prediction demon of the Horde paper
// (Sutton et al. 2011, section 5.1 and figure 2; the Horde slides,
// "Predicting collision time").
//
// "How much time do I have before hitting an obstacle?" The simulated
// Critterbot drives at a wall again and again under a timer that cycles
// forward, reverse and rest; one GQ(lambda) demon (the shipped
// time_to_obstacle.toml) learns, live through the Horde engine's run loop
// (run/runner.h: the robot as a RobotStream, the timer as its Behaviour, an
// observer recording each step), the number of 30 ms steps of driving forward
// until the front IR reading passes the threshold. Figure 2's evaluation: for every approach (a
// visit) and each of the regions IR = 190-199, 210-219 and 230-239, the demon's prediction q(S_t,
// forward) on the step the approach entered the region, against the actual return from that step
// (the engine's online return, docs/online-returns.md).
#include "experiments/horde_time_to_obstacle.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "experiments/common.h"
#include "experiments/experiments.h"
#include "experiments/report_template.h"
#include "horde/engine/horde.h"
#include "horde/report/report.h"
#include "horde/robots/robot.h"
#include "horde/run/runner.h"
#include "horde/streams/robot_stream.h"

namespace horde::experiments {

namespace time_to_obstacle {

int cycle_phase(std::uint64_t t) {
  const std::uint64_t k = t % kCycleSteps;
  if (k < kForwardSteps) return 0;
  return k < kForwardSteps + kReverseSteps ? 1 : 2;
}

std::vector<std::int64_t> region_entries(std::span<const double> ir0, std::span<const int> actions,
                                         int forward, double lo, double hi) {
  std::vector<std::int64_t> entries;
  bool in_approach = false;
  for (std::size_t t = 0; t < ir0.size(); ++t) {
    if (actions[t] != forward) {
      in_approach = false;
      continue;
    }
    if (!in_approach) entries.push_back(-1);
    in_approach = true;
    if (entries.back() < 0 && ir0[t] >= lo && ir0[t] < hi)
      entries.back() = static_cast<std::int64_t>(t);
  }
  return entries;
}

}  // namespace time_to_obstacle

namespace {

using namespace time_to_obstacle;

constexpr std::string_view kName = "horde-time-to-obstacle";
constexpr std::string_view kHordeFile = "time_to_obstacle.toml";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Figure 2's three regions of the front IR reading.
constexpr double kRegions[] = {190.0, 210.0, 230.0};
constexpr std::size_t kNumRegions = 3;
constexpr double kRegionWidth = 10.0;

struct Shape {
  std::size_t runs;
  std::uint64_t steps;
  std::size_t early_visits;  // "first visits": the error while it learns
  std::size_t late_visits;   // "last visits": the error once it has learned
};

// The slides: "Experience ~ 25 minutes" at 30 ms = 50,000 steps (357 approaches).
constexpr Shape kFull{.runs = 10, .steps = 50000, .early_visits = 10, .late_visits = 50};
constexpr Shape kQuick{.runs = 2, .steps = 5600, .early_visits = 5, .late_visits = 10};

// What one run recorded, step by step.
struct RunTrace {
  std::vector<double> ir0;         // (steps) the front IR reading of S_t
  std::vector<int> actions;        // (steps) A_t
  std::vector<double> prediction;  // (steps) q(S_t, A_t), before learning from S_{t+1}
  std::vector<double> ret;         // (steps) G_t of the target policy, NaN when unknown
};

// The timer (b(A_t|S_t) = 1, so rho_t = pi(A_t|S_t) is 1 on forward steps
// and 0 on the others), and the horde's action index of each of its phases.
class Timer final : public Behaviour {
 public:
  explicit Timer(std::vector<std::size_t> phase_action) : phase_action_(std::move(phase_action)) {}
  ActionChoice choose(const Horde& /*horde*/, std::uint64_t t) override {
    return {.action = phase_action_[static_cast<std::size_t>(cycle_phase(t))], .b = 1.0};
  }

 private:
  std::vector<std::size_t> phase_action_;  // forward, reverse, rest
};

Result<std::vector<std::size_t>> phase_actions(const HordeSpec& spec, const Robot& robot) {
  if (spec.actions != robot.action_set().actions)
    return Status::InvalidArgument(fmt::format(
        "{}: the actions must be the critterbot's \"drive\" set (forward, reverse, rest)",
        kHordeFile));
  std::vector<std::size_t> out;
  for (const char* name : {"forward", "reverse", "rest"}) out.push_back(spec.find_action(name));
  return out;
}

// Records each step's front IR reading, action and prediction, and the
// returns that the engine's online check counted (the behaviour drove
// forward all the way: weight 1).
class TraceObserver final : public RunObserver {
 public:
  TraceObserver(RunTrace* trace, std::size_t ir_obs) : trace_(trace), ir_obs_(ir_obs) {}
  bool wants_returns() const override { return true; }
  void on_return(const CompletedReturn& r) override {
    if (r.weight > 0.0 && r.t < trace_->ret.size()) trace_->ret[r.t] = r.ret;
  }
  Status on_step(const RunStep& step) override {
    if (step.t >= trace_->ir0.size()) return Status::Ok();
    trace_->ir0[step.t] = step.observation[ir_obs_];
    trace_->actions[step.t] = static_cast<int>(step.action);
    trace_->prediction[step.t] = step.horde->predictions()[0];
    return Status::Ok();
  }

 private:
  RunTrace* trace_;
  std::size_t ir_obs_;  // ir0's place in the horde's observation
};

// One run: the robot 0.5 m from the east wall's... centre line facing it, the
// timer's behaviour, the horde learning live.
Result<RunTrace> simulate(const HordeSpec& spec, std::uint64_t seed, std::uint64_t steps) {
  RobotOptions ro{.seed = seed, .time_step = spec.time_step, .action_set = "drive"};
  // The front of the shell starts 0.53 m from the east wall, facing it.
  ro.settings = {{"start_x", "0.5"}, {"start_y", "0"}, {"start_heading", "0"}};
  Result<std::unique_ptr<Robot>> robot = make_robot("critterbot", ro);
  if (!robot.ok()) return robot.status();
  Result<std::unique_ptr<Horde>> horde = Horde::create(spec);
  if (!horde.ok()) return horde.status();
  Result<std::vector<std::size_t>> phase = phase_actions(spec, *robot.value());
  if (!phase.ok()) return phase.status();
  const std::size_t ir = spec.find_signal("ir0");
  if (ir == kNone || spec.signals[ir].derived())
    return Status::InvalidArgument(fmt::format("{}: no sensor signal \"ir0\"", kHordeFile));
  std::size_t ir_obs = 0;  // ir0's place in the horde's observation
  for (std::size_t s : spec.sensor_signals()) {
    if (s == ir) break;
    ++ir_obs;
  }

  RunTrace trace;
  trace.ir0.assign(steps, kNaN);
  trace.actions.assign(steps, -1);
  trace.prediction.assign(steps, kNaN);
  trace.ret.assign(steps, kNaN);
  Timer timer(std::move(phase).value());
  TraceObserver observer(&trace, ir_obs);
  Result<std::unique_ptr<Runner>> runner =
      Runner::create(*horde.value(), {.steps = steps, .behaviour = &timer});
  if (!runner.ok()) return runner.status();
  runner.value()->add_observer(&observer);
  RobotStream stream(std::move(robot).value(), {.seed = seed});
  if (Result<RunSummary> run = runner.value()->run(stream); !run.ok()) return run.status();
  return trace;
}

// One visit of one region: the step it was entered, prediction and return.
struct Visit {
  std::size_t visit = 0;  // the approach's index in the run
  std::size_t step = 0;
  double prediction = kNaN;
  double ret = kNaN;
};

// Every approach that entered the region and whose return is known.
std::vector<Visit> visits_of(const RunTrace& trace, int forward, double lo) {
  const std::vector<std::int64_t> entries =
      region_entries(trace.ir0, trace.actions, forward, lo, lo + kRegionWidth);
  std::vector<Visit> out;
  for (std::size_t v = 0; v < entries.size(); ++v) {
    if (entries[v] < 0) continue;
    const auto t = static_cast<std::size_t>(entries[v]);
    if (std::isnan(trace.ret[t])) continue;
    out.push_back({.visit = v, .step = t, .prediction = trace.prediction[t], .ret = trace.ret[t]});
  }
  return out;
}

// Mean |prediction - return| over visits [from, to) of a run's list.
double mean_abs_error(std::span<const Visit> visits) {
  std::vector<double> e;
  for (const Visit& v : visits) e.push_back(std::abs(v.prediction - v.ret));
  return mean(e);
}

// What one run measured per region.
struct RegionResult {
  std::vector<Visit> visits;
  double early_error = kNaN, late_error = kNaN;
  double late_return = kNaN, late_prediction = kNaN;
};

RegionResult evaluate_region(const RunTrace& trace, int forward, double lo, const Shape& shape) {
  RegionResult r;
  r.visits = visits_of(trace, forward, lo);
  const std::span<const Visit> all(r.visits);
  const std::size_t n = all.size();
  if (n == 0) return r;
  r.early_error = mean_abs_error(all.first(std::min(shape.early_visits, n)));
  const std::span<const Visit> late = all.last(std::min(shape.late_visits, n));
  r.late_error = mean_abs_error(late);
  std::vector<double> g, y;
  for (const Visit& v : late) g.push_back(v.ret), y.push_back(v.prediction);
  r.late_return = mean(g);
  r.late_prediction = mean(y);
  return r;
}

std::string region_label(double lo) { return fmt::format("{:.0f}-{:.0f}", lo, lo + 9); }

Status write_report(const ExperimentOptions& options, const Shape& shape, const HordeSpec& spec,
                    const std::vector<std::vector<RegionResult>>& results, ExperimentResult* out,
                    double wall) {
  Result<ProseReport> made = start_report(kName, options, "Time to obstacle (Horde, figure 2)");
  if (!made.ok()) return made.status();
  Report& report = made.value().report;
  const ReportTemplate& prose = made.value().prose;
  const DemonSpec& d = spec.demons[0];

  Table visits({"run", "visit", "region", "step", "prediction", "return", "abs_error"});
  for (std::size_t run = 0; run < results.size(); ++run)
    for (std::size_t k = 0; k < kNumRegions; ++k)
      for (const Visit& v : results[run][k].visits)
        visits.add({static_cast<std::int64_t>(run), static_cast<std::int64_t>(v.visit), kRegions[k],
                    static_cast<std::int64_t>(v.step), v.prediction, v.ret,
                    std::abs(v.prediction - v.ret)});
  if (Status s = report.write_csv("visits.csv", visits); !s.ok()) return s;

  Table summary({"region", "visits_per_run", "abs_error_first_visits", "abs_error_last_visits",
                 "mean_return_last_visits", "mean_prediction_last_visits"});
  for (std::size_t k = 0; k < kNumRegions; ++k) {
    std::vector<double> n, early, late, g, y;
    for (const auto& run : results) {
      n.push_back(static_cast<double>(run[k].visits.size()));
      early.push_back(run[k].early_error);
      late.push_back(run[k].late_error);
      g.push_back(run[k].late_return);
      y.push_back(run[k].late_prediction);
    }
    const std::string key = fmt::format("{:.0f}", kRegions[k]);
    summary.add({region_label(kRegions[k]), mean(n), mean(early), mean(late), mean(g), mean(y)});
    out->set("abs_error_first_visits_" + key, mean(early));
    out->set("abs_error_last_visits_" + key, mean(late));
    out->set("mean_return_" + key, mean(g));
    out->set("mean_prediction_" + key, mean(y));
    out->set("visits_" + key, mean(n));
  }
  if (Status s = report.write_csv("summary.csv", summary); !s.ok()) return s;

  report.heading("What the paper did and found");
  if (Status s = prose.append(report, "what-the-paper-did"); !s.ok()) return s;
  report.heading("What we did");
  if (Status s = prose.append(
          report, "what-we-did",
          demon_values(d, kHordeFile,
                       {{"time_step", spec.time_step},
                        {"forward_steps", kForwardSteps},
                        {"reverse_steps", kReverseSteps},
                        {"rest_steps", kRestSteps},
                        {"runs", shape.runs},
                        {"steps", shape.steps},
                        {"minutes", static_cast<double>(shape.steps) * spec.time_step / 60.0},
                        {"first_seed", options.seed},
                        {"last_seed", options.seed + shape.runs - 1},
                        {"early_visits", shape.early_visits},
                        {"late_visits", shape.late_visits}}));
      !s.ok())
    return s;
  report.heading("Our figure");
  std::vector<PlotSeries> series;
  for (double lo : kRegions) {
    const std::string where = fmt::format("region={:.0f}", lo);
    series.push_back({.csv = "visits.csv",
                      .x = "visit",
                      .y = "return",
                      .label = "return IR " + region_label(lo),
                      .where = {"run=0", where},
                      .style = "points"});
    series.push_back({.csv = "visits.csv",
                      .x = "visit",
                      .y = "prediction",
                      .label = "prediction IR " + region_label(lo),
                      .where = {"run=0", where}});
  }
  report.plot({.file = "time_to_obstacle.png",
               .title = "Time to obstacle: prediction and return per visit (run 0)",
               .xlabel = "visit (approach to the wall)",
               .ylabel = "steps of 30 ms to the threshold",
               .series = series,
               .caption = "Like figure 2: the prediction q(S_t, forward) on entering each region "
                          "(line) against the actual return from that step (points)."});
  report.heading("Our numbers");
  report.table(summary);
  if (Status s = prose.append(report, "our-numbers",
                              {{"first_190", out->number("abs_error_first_visits_190")},
                               {"first_210", out->number("abs_error_first_visits_210")},
                               {"first_230", out->number("abs_error_first_visits_230")},
                               {"last_190", out->number("abs_error_last_visits_190")},
                               {"last_210", out->number("abs_error_last_visits_210")},
                               {"last_230", out->number("abs_error_last_visits_230")}});
      !s.ok())
    return s;
  report.heading("Simplifications");
  if (Status s = prose.append(report, "simplifications"); !s.ok()) return s;
  if (Status s = prose.append(report, "wall-time", wall_time_values(wall, options)); !s.ok())
    return s;
  return report.finish(options.plots);
}

}  // namespace

Result<ExperimentResult> run_horde_time_to_obstacle(const ExperimentOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Result<HordeSpec> spec = shipped_horde(kHordeFile);
  if (!spec.ok()) return spec.status();
  if (spec.value().demons.size() != 1)
    return Status::InvalidArgument(fmt::format("{}: expected one demon", kHordeFile));
  const int forward = static_cast<int>(spec.value().find_action("forward"));
  const Shape shape = options.quick ? kQuick : kFull;

  std::vector<std::vector<RegionResult>> results(shape.runs);
  RunProgress bar(options, kName, "runs", shape.runs);
  Status s = parallel_for(shape.runs, worker_threads(options), [&](std::size_t run) -> Status {
    Result<RunTrace> trace = simulate(spec.value(), options.seed + run, shape.steps);
    if (!trace.ok()) return trace.status();
    std::vector<RegionResult> regions;
    for (double lo : kRegions)
      regions.push_back(evaluate_region(trace.value(), forward, lo, shape));
    results[run] = std::move(regions);
    bar.done();
    return Status::Ok();
  });
  if (!s.ok()) return s;

  ExperimentResult out;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (Status w = write_report(options, shape, spec.value(), results, &out, wall); !w.ok()) return w;
  out.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace horde::experiments
