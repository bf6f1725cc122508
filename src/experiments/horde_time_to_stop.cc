// horde-time-to-stop: the second prediction demon of the Horde paper (Sutton
// et al. 2011, section 5.1 and figure 3; the Horde slides, "Predicting
// stopping time").
//
// "How much time do I need to stop?" The simulated Critterbot spins at full
// speed and rests on a fixed interval; one GQ(lambda) demon (the shipped
// time_to_stop.toml) learns, live through the Horde engine, the number of
// 30 ms steps of resting until the wheel's velocity is below a threshold.
// The floor is carpet, then air (the robot lifted), then wood, changed after
// visits 338 and 534 as in the paper. Figure 3's evaluation: for every rest
// episode (a visit), the prediction q(S_t, stop) on its first step against
// the actual return from that step (the engine's online return).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "experiments/common.h"
#include "experiments/experiments.h"
#include "horde/report/report.h"
#include "horde/engine/horde.h"
#include "horde/robots/robot.h"

namespace horde::experiments {

// Exposed for tests/experiments/horde_time_to_stop_test.cc, which declares
// them again.
namespace time_to_stop {

// The behaviour of the slides ("Drive 2 seconds; Brake 2 seconds; repeat"):
// 67 steps of 30 ms spinning, then 67 resting. The longest stop, on wood
// (1.56 s = 52 steps), ends inside the rest, so every return is observed.
inline constexpr std::uint64_t kSpinSteps = 67;
inline constexpr std::uint64_t kRestSteps = 67;

// Whether step t of the timer rests (true) or spins (false).
bool resting(std::uint64_t t) { return t % (kSpinSteps + kRestSteps) >= kSpinSteps; }

// The surface of visit v (1-based) when the floor changes after visits
// `first_switch` and `second_switch`: 0 carpet, 1 air, 2 wood (the paper's
// order: "from stopping on carpet, to stopping when suspended in the air, to
// stopping on a wood floor").
int surface_of_visit(std::size_t v, std::size_t first_switch, std::size_t second_switch) {
  if (v <= first_switch) return 0;
  return v <= second_switch ? 1 : 2;
}

// The mean |prediction - return| over visits [from, to) (NaN when empty).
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
constexpr Shape kFull{.runs = 10, .first_switch = 338, .second_switch = 534, .visits = 800,
                      .window = 10};
constexpr Shape kQuick{.runs = 2, .first_switch = 100, .second_switch = 180, .visits = 260,
                       .window = 5};

// What one run measured, per visit (0-based here; visit v + 1 in the paper's
// numbering).
struct RunVisits {
  std::vector<double> prediction;  // q(S_t, stop) on the rest's first step
  std::vector<double> prediction_td;  // the same from the alpha_h = 0 twin (below)
  std::vector<double> ret;         // the return from that step (steps to stop)
  std::vector<double> speed;       // wheel0_velocity there
  std::vector<int> surface;
};

// Collects the engine's counted returns (the whole return lay inside a rest).
class ReturnsByStep final : public ReturnSink {
 public:
  explicit ReturnsByStep(std::vector<double>* ret) : ret_(ret) {}
  void on_return(const CompletedReturn& r) override {
    if (r.weight > 0.0 && r.t < ret_->size()) (*ret_)[r.t] = r.ret;
  }

 private:
  std::vector<double>* ret_;
};

// One run: spin and rest on the timer, the floor switched after the
// schedule's visits, the horde learning live.
Result<RunVisits> simulate(const HordeSpec& spec, std::uint64_t seed, const Shape& shape) {
  RobotOptions ro{.seed = seed, .time_step = spec.time_step, .action_set = "spin"};
  Result<std::unique_ptr<Robot>> robot = make_robot("critterbot", ro);
  if (!robot.ok()) return robot.status();
  Robot& r = *robot.value();
  if (spec.actions != r.action_set().actions)
    return Status::InvalidArgument(fmt::format(
        "{}: the actions must be the critterbot's \"spin\" set (spin, stop)", kHordeFile));
  Result<std::unique_ptr<Horde>> horde = Horde::create(spec);
  if (!horde.ok()) return horde.status();
  Horde& h = *horde.value();
  Result<SensorWiring> map = wire_sensors(kName, spec, r.info());
  if (!map.ok()) return map.status();
  const std::size_t spin = spec.find_action("spin"), stop = spec.find_action("stop");
  const std::size_t wheel = spec.find_signal("wheel0_velocity");
  std::size_t wheel_obs = kNone;  // its place in the horde's observation
  const std::vector<std::size_t> sensors = spec.sensor_signals();
  for (std::size_t k = 0; k < sensors.size(); ++k)
    if (sensors[k] == wheel) wheel_obs = k;
  if (wheel_obs == kNone)
    return Status::InvalidArgument(
        fmt::format("{}: no sensor signal \"wheel0_velocity\"", kHordeFile));

  const std::uint64_t steps = shape.visits * (kSpinSteps + kRestSteps);
  std::vector<double> ret_by_step(steps, kNaN);
  ReturnsByStep sink(&ret_by_step);
  RunVisits out;
  std::vector<std::uint64_t> onset;  // the first rest step of each visit
  std::vector<double> readings(r.info().sensors.size());
  std::vector<double> obs(h.sensors().size());
  int surface = 0;
  for (std::uint64_t t = 0; t < steps; ++t) {
    const bool rest = resting(t);
    if (t % (kSpinSteps + kRestSteps) == 0) {
      // A new cycle: the floor of the visit that its rest will be.
      const std::size_t v = static_cast<std::size_t>(t / (kSpinSteps + kRestSteps)) + 1;
      const int s = surface_of_visit(v, shape.first_switch, shape.second_switch);
      if (s != surface) {
        if (Status st = r.set("floor", kSurfaces[s]); !st.ok()) return st;
        surface = s;
      }
    }
    r.observe(readings);
    for (std::size_t k = 0; k < obs.size(); ++k) obs[k] = readings[map.value().robot_sensor[k]];
    h.observe(obs, &sink);
    const std::size_t a = rest ? stop : spin;
    h.act(a, 1.0);  // the timer decides alone: b = 1
    if (rest && !resting(t - 1)) {
      onset.push_back(t);
      out.prediction.push_back(h.predictions()[0]);
      out.prediction_td.push_back(h.predictions()[1]);
      out.speed.push_back(obs[wheel_obs]);
      out.surface.push_back(surface);
    }
    r.step(a);
  }
  for (std::uint64_t t : onset) out.ret.push_back(ret_by_step[t]);
  return out;
}

// The numbers of one run, per surface.
struct SurfaceResult {
  double mean_return = kNaN;       // steps
  double final_prediction = kNaN;  // on the surface's last visit
  double final_prediction_td = kNaN;  // the alpha_h = 0 twin's
  double error_after = kNaN;       // first `window` visits on the surface
  double error_before = kNaN;      // last `window` visits on it
  double mean_speed = kNaN;        // the wheel's velocity at the rest's start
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
                    const std::vector<std::vector<SurfaceResult>>& results,
                    ExperimentResult* out, double wall) {
  Result<Report> created = Report::create(options.out_dir, "Time to stop (Horde, figure 3)");
  if (!created.ok()) return created.status();
  Report& report = created.value();
  const DemonSpec& d = spec.demons[0];
  const FeatureComponentConfig& c0 = spec.feature_sets[d.feature_set].config.components[0];
  if (!std::holds_alternative<TileCoderConfig>(c0) ||
      std::get<TileCoderConfig>(c0).inputs.size() != 1)
    return Status::InvalidArgument(
        fmt::format("{}: expected one tiling of the wheel's velocity", kHordeFile));
  const TileInput& tiles = std::get<TileCoderConfig>(c0).inputs[0];

  Table visits({"run", "visit", "surface", "speed", "prediction", "return", "abs_error",
                "prediction_td"});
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
  report.text(
      "Section 5.1 and figure 3 of Sutton et al. (2011): one prediction demon asks \"how much "
      "time do I need to stop?\": pi(s, STOP) = 1, r = 1, z = 0, gamma = 0 once the wheel's "
      "velocity sensor is below a fixed threshold, else 1. Answer: GQ(lambda) with lambda = 0.1, "
      "alpha_theta = 0.1, alpha_w = 0.001, over a single tiling of eight regions of the wheel's "
      "velocity; 30 ms steps; the behaviour alternated at fixed intervals between spinning at "
      "full speed and resting (the slides: drive 2 s, brake 2 s, about 35 minutes). The floor "
      "was changed after visits 338 and 534, from carpet to the robot suspended in the air to "
      "wood. Figure 3 plots the prediction on visits to a region of high velocity while "
      "stopping against the actual return: the demon \"learned to correctly predict the return "
      "(time steps to stopping) on carpet, then adapted its prediction when the environment "
      "changed to air and then to wood flooring\". The paper gives no error numbers.");
  report.heading("What we did");
  report.text(fmt::format(
      "The simulated Critterbot (docs/robots/critterbot.md, action set `spin`, {} s steps) "
      "spins for {} steps and rests for {} (2 s each), b = 1. Its `floor` setting is carpet for "
      "visits 1-{}, air for {}-{} and wood for {}-{} ({} visits in all: the paper's switches, our "
      "total). A visit is a rest: its first step, from full spinning speed. The demon is `{}` of "
      "`{}`: gamma = `{}`, lambda = {}, {} with alpha = {} and alpha_h = {}, over {} tiles of "
      "wheel0_velocity in [{}, {}) ({} rad/s each, edges at the threshold 0.5 and at 8 rad/s, "
      "so that the stopped wheel has a region of its own and every surface's spinning speed, "
      "8.6 to 9.9 rad/s, lies in one region, figure 3's \"region of high velocity\"). It "
      "learns live through the Horde engine; the return is the engine's online return. {} runs, "
      "seeds {}..{}, in parallel; the numbers are means over runs. \"After a switch\" is the mean "
      "|prediction - return| over the first {} visits on the new surface, \"before the next\" "
      "over the last {} on it.",
      spec.time_step, kSpinSteps, kRestSteps, shape.first_switch, shape.first_switch + 1,
      shape.second_switch, shape.second_switch + 1, shape.visits, shape.visits, d.name,
      kHordeFile, d.gamma.text, d.lambda.value, d.learner.algorithm, d.learner.params.alpha,
      d.learner.params.alpha_h, tiles.tiles, tiles.min, tiles.max,
      (tiles.max - tiles.min) / tiles.tiles, shape.runs, options.seed,
      options.seed + shape.runs - 1,
      shape.window, shape.window));
  report.heading("Our figure");
  report.plot({.file = "time_to_stop.png",
               .title = "Time to stop: prediction and return per visit (run 0)",
               .xlabel = "visit (rest from spinning speed)",
               .ylabel = "steps of 30 ms to stop",
               .series = {{.csv = "visits.csv", .x = "visit", .y = "return",
                           .label = "return", .where = {"run=0"}, .style = "points"},
                          {.csv = "visits.csv", .x = "visit", .y = "prediction",
                           .label = "prediction (GQ, the paper's demon)", .where = {"run=0"}},
                          {.csv = "visits.csv", .x = "visit", .y = "prediction_td",
                           .label = "prediction with alpha_h = 0 (off-policy TD)",
                           .where = {"run=0"}, .style = "dashed"}},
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
  report.text(fmt::format(
      "Stopping takes {:.1f} steps on carpet, {:.1f} in the air and {:.1f} on wood ({:.2f}, "
      "{:.2f} and {:.2f} s; docs/robots/critterbot.md measured 0.27, 0.78 and 1.56 s). The "
      "prediction ends each surface at {:.1f}, {:.1f} and {:.1f}. Right after the switch to air "
      "the error is {:.1f} steps and falls to {:.2f} before the next switch; after the switch to "
      "wood it is {:.1f} and falls to {:.2f}: the demon adapts to each surface, as in figure 3.\n\n"
      "It settles below the return, the more so the longer the stop ({:.0f} %, {:.0f} % and "
      "{:.0f} % below on carpet, air and wood), and the cause is GQ's gradient correction. "
      "While the wheel slows within one tile, x(S_t+1, stop) = x(S_t, stop), gamma = 1 and "
      "rho = 1, so the trace settles at x / (1 - lambda) and GQ's two updates become "
      "proportional: theta gains alpha (delta / (1 - lambda) - w.x) x and w gains alpha_w "
      "times the same, so theta - (alpha / alpha_w) w does not move on these steps. w soaks up "
      "the self-transitions' TD error and theta's gain on them falls towards 0; only the "
      "tile's entry and exit steps move theta - 100 w, and the drift back to the TD answer "
      "takes far more visits than a surface gets. The twin demon `{}_td`, identical but for "
      "alpha_h = 0 (h stays 0: off-policy TD(lambda)), ends each surface at {:.1f}, {:.1f} and "
      "{:.1f} ({:.0f} %, {:.0f} % and {:.0f} % below): what is left is the constant step size, "
      "which leaves a tile's value at its lowest on entry, where the prediction is read.",
      out->number("mean_return_carpet"), out->number("mean_return_air"),
      out->number("mean_return_wood"), out->number("mean_return_carpet") * spec.time_step,
      out->number("mean_return_air") * spec.time_step,
      out->number("mean_return_wood") * spec.time_step, out->number("final_prediction_carpet"),
      out->number("final_prediction_air"), out->number("final_prediction_wood"),
      out->number("error_after_switch_air"), out->number("error_before_next_switch_air"),
      out->number("error_after_switch_wood"), out->number("error_before_next_switch_wood"),
      below("carpet", ""), below("air", ""), below("wood", ""), d.name,
      out->number("final_prediction_td_carpet"), out->number("final_prediction_td_air"),
      out->number("final_prediction_td_wood"), below("carpet", "td_"), below("air", "td_"),
      below("wood", "td_")));
  report.heading("Simplifications");
  report.text(
      "The paper's velocity threshold and the region's bounds are not given: we stop at "
      "|wheel0_velocity| <= 0.5 rad/s and place the tiles' edges there. The total number of visits is ours "
      "(the slides' 35 minutes of 4 s cycles would be only 525 visits, fewer than the paper's "
      "534 before wood, so the slides' count cannot be per rest). In the simulation the "
      "surfaces differ only in rolling resistance (and the air in having none), and every "
      "stop from the same speed takes nearly the same time; the real robot's stops varied "
      "more. Every visit is in visits.csv.");
  report.text(fmt::format("Wall time: {:.1f} s with {} threads{}.", wall, worker_threads(options),
                          options.quick ? " (quick mode)" : ""));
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
