// horde-time-to-stop: the second prediction demon of the Horde paper (Sutton
// et al. 2011, section 5.1 and figure 3; the Horde slides, "Predicting
// stopping time").
//
// "How much time do I need to stop?" The simulated Critterbot spins at full
// speed and rests on a fixed interval; one GQ(lambda) demon (the shipped
// time_to_stop.toml) learns, live through the Horde engine's run loop
// (run/runner.h: the robot as a RobotStream, the timer as its Behaviour, an
// observer recording each visit and changing the floor), the number of 30 ms
// steps of resting until the wheel's velocity is below a threshold.
// The floor is carpet, then air (the robot lifted), then wood, changed after
// visits 338 and 534 as in the paper. Figure 3's evaluation: for every rest
// episode (a visit), the prediction q(S_t, stop) on its first step against
// the actual return from that step (the engine's online return).
#include "experiments/horde_time_to_stop.h"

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
#include <variant>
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

namespace time_to_stop {

bool resting(std::uint64_t t) { return t % (kSpinSteps + kRestSteps) >= kSpinSteps; }

int surface_of_visit(std::size_t v, std::size_t first_switch, std::size_t second_switch) {
  if (v <= first_switch) return 0;
  return v <= second_switch ? 1 : 2;
}

double mean_abs_error(std::span<const double> prediction, std::span<const double> ret,
                      std::size_t from, std::size_t to) {
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t v = from; v < to && v < prediction.size(); ++v) {
    if (std::isnan(ret[v])) continue;
    sum += std::abs(prediction[v] - ret[v]);
    ++n;
  }
  return n == 0 ? std::numeric_limits<double>::quiet_NaN() : sum / static_cast<double>(n);
}

}  // namespace time_to_stop

namespace {

using namespace time_to_stop;

constexpr std::string_view kName = "horde-time-to-stop";
constexpr std::string_view kHordeFile = "time_to_stop.toml";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kSurfaces[] = {"carpet", "air", "wood"};
constexpr std::size_t kNumSurfaces = 3;

struct Shape {
  std::size_t runs;
  std::size_t first_switch;   // the floor changes after this visit ...
  std::size_t second_switch;  // ... and after this one
  std::size_t visits;         // in all
  std::size_t window;         // visits averaged right after a switch / before the next
};

// The paper's switches; the total, 800 (266 visits on wood), is our choice:
// the figure's axis is not in our copy of the paper.
constexpr Shape kFull{
    .runs = 10, .first_switch = 338, .second_switch = 534, .visits = 800, .window = 10};
constexpr Shape kQuick{
    .runs = 2, .first_switch = 100, .second_switch = 180, .visits = 260, .window = 5};

// What one run measured, per visit (0-based here; visit v + 1 in the paper's
// numbering).
struct RunVisits {
  std::vector<double> prediction;     // q(S_t, stop) on the rest's first step
  std::vector<double> prediction_td;  // the same from the alpha_h = 0 twin (below)
  std::vector<double> ret;            // the return from that step (steps to stop)
  std::vector<double> speed;          // wheel0_velocity there
  std::vector<int> surface;
};

// The timer: spin, then rest (b = 1: it decides alone).
class Timer final : public Behaviour {
 public:
  Timer(std::size_t spin, std::size_t stop) : spin_(spin), stop_(stop) {}
  ActionChoice choose(const Horde& /*horde*/, std::uint64_t t) override {
    return {.action = resting(t) ? stop_ : spin_, .b = 1.0};
  }

 private:
  std::size_t spin_, stop_;
};

// Records each visit's first rest step and the engine's counted returns (the
// whole return lay inside a rest), and changes the floor between cycles as
// the schedule says.
class VisitObserver final : public RunObserver {
 public:
  VisitObserver(const Shape& shape, Robot& robot, std::size_t wheel_obs, std::uint64_t steps,
                RunVisits* out)
      : shape_(shape), robot_(robot), wheel_obs_(wheel_obs), ret_by_step_(steps, kNaN), out_(out) {}

  bool wants_returns() const override { return true; }
  void on_return(const CompletedReturn& r) override {
    if (r.weight > 0.0 && r.t < ret_by_step_.size()) ret_by_step_[r.t] = r.ret;
  }
  Status on_step(const RunStep& step) override {
    const std::uint64_t t = step.t;
    if (resting(t) && !resting(t - 1)) {
      onset_.push_back(t);
      out_->prediction.push_back(step.horde->predictions()[0]);
      out_->prediction_td.push_back(step.horde->predictions()[1]);
      out_->speed.push_back(step.observation[wheel_obs_]);
      out_->surface.push_back(surface_);
    }
    // Before the next cycle's first observation: the floor of the visit
    // that its rest will be.
    if ((t + 1) % (kSpinSteps + kRestSteps) == 0) {
      const std::size_t v = static_cast<std::size_t>((t + 1) / (kSpinSteps + kRestSteps)) + 1;
      const int s = surface_of_visit(v, shape_.first_switch, shape_.second_switch);
      if (s != surface_) {
        if (Status st = robot_.set("floor", kSurfaces[s]); !st.ok()) return st;
        surface_ = s;
      }
    }
    return Status::Ok();
  }
  // The returns of the visits' first rest steps, once the run is over.
  void finish() {
    for (std::uint64_t t : onset_) out_->ret.push_back(ret_by_step_[t]);
  }

 private:
  const Shape& shape_;
  Robot& robot_;
  std::size_t wheel_obs_;  // wheel0_velocity's place in the horde's observation
  std::vector<double> ret_by_step_;
  std::vector<std::uint64_t> onset_;  // the first rest step of each visit
  RunVisits* out_;
  int surface_ = 0;
};

// One run: spin and rest on the timer, the floor switched after the
// schedule's visits, the horde learning live.
Result<RunVisits> simulate(const HordeSpec& spec, std::uint64_t seed, const Shape& shape) {
  RobotOptions ro{.seed = seed, .time_step = spec.time_step, .action_set = "spin"};
  Result<std::unique_ptr<Robot>> robot = make_robot("critterbot", ro);
  if (!robot.ok()) return robot.status();
  if (spec.actions != robot.value()->action_set().actions)
    return Status::InvalidArgument(fmt::format(
        "{}: the actions must be the critterbot's \"spin\" set (spin, stop)", kHordeFile));
  Result<std::unique_ptr<Horde>> horde = Horde::create(spec);
  if (!horde.ok()) return horde.status();
  const std::size_t wheel = spec.find_signal("wheel0_velocity");
  std::size_t wheel_obs = kNone;  // its place in the horde's observation
  const std::vector<std::size_t> sensors = spec.sensor_signals();
  for (std::size_t k = 0; k < sensors.size(); ++k)
    if (sensors[k] == wheel) wheel_obs = k;
  if (wheel_obs == kNone)
    return Status::InvalidArgument(
        fmt::format("{}: no sensor signal \"wheel0_velocity\"", kHordeFile));

  const std::uint64_t steps = shape.visits * (kSpinSteps + kRestSteps);
  Timer timer(spec.find_action("spin"), spec.find_action("stop"));
  Result<std::unique_ptr<Runner>> runner =
      Runner::create(*horde.value(), {.steps = steps, .behaviour = &timer});
  if (!runner.ok()) return runner.status();
  RunVisits out;
  RobotStream stream(std::move(robot).value(), {.seed = seed});
  VisitObserver observer(shape, stream.robot(), wheel_obs, steps, &out);
  runner.value()->add_observer(&observer);
  if (Result<RunSummary> run = runner.value()->run(stream); !run.ok()) return run.status();
  observer.finish();
  return out;
}

// The numbers of one run, per surface.
struct SurfaceResult {
  double mean_return = kNaN;          // steps
  double final_prediction = kNaN;     // on the surface's last visit
  double final_prediction_td = kNaN;  // the alpha_h = 0 twin's
  double error_after = kNaN;          // first `window` visits on the surface
  double error_before = kNaN;         // last `window` visits on it
  double mean_speed = kNaN;           // the wheel's velocity at the rest's start
};

std::vector<SurfaceResult> evaluate(const RunVisits& v, const Shape& shape) {
  const std::size_t bounds[] = {0, shape.first_switch, shape.second_switch, shape.visits};
  std::vector<SurfaceResult> out;
  for (std::size_t s = 0; s < kNumSurfaces; ++s) {
    const std::size_t from = bounds[s], to = bounds[s + 1];
    SurfaceResult r;
    std::vector<double> g, w;
    for (std::size_t k = from; k < to; ++k) {
      if (!std::isnan(v.ret[k])) g.push_back(v.ret[k]);
      w.push_back(v.speed[k]);
    }
    r.mean_return = mean(g);
    r.mean_speed = mean(w);
    r.final_prediction = v.prediction[to - 1];
    r.final_prediction_td = v.prediction_td[to - 1];
    r.error_after = mean_abs_error(v.prediction, v.ret, from, from + shape.window);
    r.error_before = mean_abs_error(v.prediction, v.ret, to - shape.window, to);
    out.push_back(r);
  }
  return out;
}

// The mean over runs of one field of the per-surface results.
double over_runs(const std::vector<std::vector<SurfaceResult>>& results, std::size_t s,
                 double SurfaceResult::*field) {
  std::vector<double> v;
  for (const auto& run : results) v.push_back(run[s].*field);
  return mean(v);
}

Status write_report(const ExperimentOptions& options, const Shape& shape, const HordeSpec& spec,
                    const std::vector<RunVisits>& runs,
                    const std::vector<std::vector<SurfaceResult>>& results, ExperimentResult* out,
                    double wall) {
  Result<ProseReport> made = start_report(kName, options, "Time to stop (Horde, figure 3)");
  if (!made.ok()) return made.status();
  Report& report = made.value().report;
  const ReportTemplate& prose = made.value().prose;
  const DemonSpec& d = spec.demons[0];
  const FeatureComponentConfig& c0 = spec.feature_sets[d.feature_set].config.components[0];
  if (!std::holds_alternative<TileCoderConfig>(c0) ||
      std::get<TileCoderConfig>(c0).inputs.size() != 1)
    return Status::InvalidArgument(
        fmt::format("{}: expected one tiling of the wheel's velocity", kHordeFile));
  const TileInput& tiles = std::get<TileCoderConfig>(c0).inputs[0];

  Table visits(
      {"run", "visit", "surface", "speed", "prediction", "return", "abs_error", "prediction_td"});
  for (std::size_t run = 0; run < runs.size(); ++run)
    for (std::size_t k = 0; k < runs[run].prediction.size(); ++k) {
      const RunVisits& v = runs[run];
      visits.add({static_cast<std::int64_t>(run), static_cast<std::int64_t>(k + 1),
                  std::string(kSurfaces[v.surface[k]]), v.speed[k], v.prediction[k], v.ret[k],
                  std::abs(v.prediction[k] - v.ret[k]), v.prediction_td[k]});
    }
  if (Status s = report.write_csv("visits.csv", visits); !s.ok()) return s;

  Table summary({"surface", "visits", "speed_at_rest_start", "mean_return_steps",
                 "mean_return_seconds", "final_prediction", "abs_error_first_visits",
                 "abs_error_last_visits", "final_prediction_td"});
  const std::size_t bounds[] = {0, shape.first_switch, shape.second_switch, shape.visits};
  std::vector<double> after, before;
  for (std::size_t s = 0; s < kNumSurfaces; ++s) {
    const double g = over_runs(results, s, &SurfaceResult::mean_return);
    const double y = over_runs(results, s, &SurfaceResult::final_prediction);
    const double ea = over_runs(results, s, &SurfaceResult::error_after);
    const double eb = over_runs(results, s, &SurfaceResult::error_before);
    const double y_td = over_runs(results, s, &SurfaceResult::final_prediction_td);
    summary.add({std::string(kSurfaces[s]), static_cast<std::int64_t>(bounds[s + 1] - bounds[s]),
                 over_runs(results, s, &SurfaceResult::mean_speed), g, g * spec.time_step, y, ea,
                 eb, y_td});
    const std::string name = kSurfaces[s];
    out->set("mean_return_" + name, g);
    out->set("final_prediction_" + name, y);
    out->set("final_prediction_td_" + name, y_td);
    out->set((s == 0 ? "error_first_visits_" : "error_after_switch_") + name, ea);
    out->set("error_before_next_switch_" + name, eb);
    if (s > 0) after.push_back(ea), before.push_back(eb);
  }
  out->set("error_after_switch", mean(after));
  out->set("error_before_next_switch", mean(before));
  if (Status s = report.write_csv("summary.csv", summary); !s.ok()) return s;

  report.heading("What the paper did and found");
  if (Status s = prose.append(report, "what-the-paper-did"); !s.ok()) return s;
  report.heading("What we did");
  if (Status s = prose.append(report, "what-we-did",
                              demon_values(d, kHordeFile,
                                           {{"time_step", spec.time_step},
                                            {"spin_steps", kSpinSteps},
                                            {"rest_steps", kRestSteps},
                                            {"first_switch", shape.first_switch},
                                            {"air_from", shape.first_switch + 1},
                                            {"second_switch", shape.second_switch},
                                            {"wood_from", shape.second_switch + 1},
                                            {"visits", shape.visits},
                                            {"tiles", static_cast<std::int64_t>(tiles.tiles)},
                                            {"tiles_min", tiles.min},
                                            {"tiles_max", tiles.max},
                                            {"tile_width", (tiles.max - tiles.min) / tiles.tiles},
                                            {"runs", shape.runs},
                                            {"first_seed", options.seed},
                                            {"last_seed", options.seed + shape.runs - 1},
                                            {"window", shape.window}}));
      !s.ok())
    return s;
  report.heading("Our figure");
  report.plot({.file = "time_to_stop.png",
               .title = "Time to stop: prediction and return per visit (run 0)",
               .xlabel = "visit (rest from spinning speed)",
               .ylabel = "steps of 30 ms to stop",
               .series = {{.csv = "visits.csv",
                           .x = "visit",
                           .y = "return",
                           .label = "return",
                           .where = {"run=0"},
                           .style = "points"},
                          {.csv = "visits.csv",
                           .x = "visit",
                           .y = "prediction",
                           .label = "prediction (GQ, the paper's demon)",
                           .where = {"run=0"}},
                          {.csv = "visits.csv",
                           .x = "visit",
                           .y = "prediction_td",
                           .label = "prediction with alpha_h = 0 (off-policy TD)",
                           .where = {"run=0"},
                           .style = "dashed"}},
               .vlines = {static_cast<double>(shape.first_switch) + 0.5,
                          static_cast<double>(shape.second_switch) + 0.5},
               .caption = "Like figure 3: carpet, then air, then wood (dotted lines: the "
                          "switches). The prediction follows each new surface's return; dashed: "
                          "the same demon with alpha_h = 0."});
  report.heading("Our numbers");
  report.table(summary);
  // How far below the return a surface's final prediction is, in percent.
  auto below = [&](const std::string& surface, const std::string& twin) {
    return 100.0 * (1.0 - out->number("final_prediction_" + twin + surface) /
                              out->number("mean_return_" + surface));
  };
  const double step = spec.time_step;
  auto n = [&](const std::string& name) { return out->number(name); };
  if (Status s = prose.append(report, "our-numbers",
                              {{"return_carpet", n("mean_return_carpet")},
                               {"return_air", n("mean_return_air")},
                               {"return_wood", n("mean_return_wood")},
                               {"seconds_carpet", n("mean_return_carpet") * step},
                               {"seconds_air", n("mean_return_air") * step},
                               {"seconds_wood", n("mean_return_wood") * step},
                               {"final_carpet", n("final_prediction_carpet")},
                               {"final_air", n("final_prediction_air")},
                               {"final_wood", n("final_prediction_wood")},
                               {"after_air", n("error_after_switch_air")},
                               {"before_air", n("error_before_next_switch_air")},
                               {"after_wood", n("error_after_switch_wood")},
                               {"before_wood", n("error_before_next_switch_wood")},
                               {"below_carpet", below("carpet", "")},
                               {"below_air", below("air", "")},
                               {"below_wood", below("wood", "")},
                               {"demon", d.name},
                               {"td_carpet", n("final_prediction_td_carpet")},
                               {"td_air", n("final_prediction_td_air")},
                               {"td_wood", n("final_prediction_td_wood")},
                               {"td_below_carpet", below("carpet", "td_")},
                               {"td_below_air", below("air", "td_")},
                               {"td_below_wood", below("wood", "td_")}});
      !s.ok())
    return s;
  report.heading("Simplifications");
  if (Status s = prose.append(report, "simplifications"); !s.ok()) return s;
  if (Status s = prose.append(report, "wall-time", wall_time_values(wall, options)); !s.ok())
    return s;
  return report.finish(options.plots);
}

}  // namespace

Result<ExperimentResult> run_horde_time_to_stop(const ExperimentOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Result<HordeSpec> spec = shipped_horde(kHordeFile);
  if (!spec.ok()) return spec.status();
  if (spec.value().demons.size() != 1)
    return Status::InvalidArgument(fmt::format("{}: expected one demon", kHordeFile));
  // A twin of the paper's demon with alpha_h = 0 (GQ without its gradient
  // correction: off-policy TD(lambda)), to show where the paper's demon's
  // gap to the return comes from. It learns beside the first, which it does
  // not change: each demon has its own weights.
  {
    DemonSpec twin = spec.value().demons[0];
    twin.name += "_td";
    twin.learner.params.alpha_h = 0.0;
    spec.value().demons.push_back(std::move(twin));
    if (Status st = fill_dependencies(&spec.value()); !st.ok()) return st;
  }
  const Shape shape = options.quick ? kQuick : kFull;

  std::vector<RunVisits> runs(shape.runs);
  std::vector<std::vector<SurfaceResult>> results(shape.runs);
  RunProgress bar(options, kName, "runs", shape.runs);
  Status s = parallel_for(shape.runs, worker_threads(options), [&](std::size_t run) -> Status {
    Result<RunVisits> v = simulate(spec.value(), options.seed + run, shape);
    if (!v.ok()) return v.status();
    results[run] = evaluate(v.value(), shape);
    runs[run] = std::move(v).value();
    bar.done();
    return Status::Ok();
  });
  if (!s.ok()) return s;

  ExperimentResult out;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (Status w = write_report(options, shape, spec.value(), runs, results, &out, wall); !w.ok())
    return w;
  out.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace horde::experiments
