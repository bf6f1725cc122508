// horde-light-seeking: a control demon learns, off-line and off-policy from a
// recorded random walk, to drive the Critterbot to a light (Sutton et al.
// 2011, section 5.3 and figure 6; the Horde slides, "Learning light-seeking
// from random behaviour").
//
// The question and the answer are examples/hordes/light_seeking.toml: the 27
// wheel-velocity actions {+10, -10, 0}^3, a uniformly random behaviour, one
// Greedy-GQ(lambda) demon with gamma 0.9 whose cumulant is the front light
// sensor scaled to [0, 1], over 32 independent tilings of each of the four
// light sensors and a bias per action: 27 x (32 x 4 x 8 + 1) = 27,675
// features, 129 active.
//
// As the paper: a training set of 61,200 random steps (0.5 s each, about 8.5
// hours) is recorded once, then replayed through the engine's run loop twice
// (run/runner.h, the recording as a Stream; "two passes over the training
// set"). The learned greedy policy is then tested
// with learning off from the pen's centre, facing away from the light,
// against the random behaviour for the same time, over seven pairs of runs.
// The greedy policy is rebuilt from the demon's weights and a mirror of the
// engine's feature set (action_values.h).
#include "experiments/horde_light_seeking.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "experiments/action_values.h"
#include "experiments/common.h"
#include "experiments/experiments.h"
#include "experiments/report_template.h"
#include "horde/engine/horde.h"
#include "horde/features/feature_set.h"
#include "horde/report/report.h"
#include "horde/robots/robot.h"
#include "horde/run/runner.h"
#include "horde/streams/stream.h"
#include "horde/util/random.h"

namespace horde::experiments {

double heading_away_from(double x, double y, double light_x, double light_y) {
  return std::atan2(y - light_y, x - light_x) * 180.0 / std::numbers::pi;
}

namespace {

constexpr std::string_view kName = "horde-light-seeking";

// The lamp of the simulated pen (docs/robots/critterbot.md: "a bright light at
// nearly floor level ... against the south wall at (-0.5, -1.18)").
constexpr double kLampX = -0.5;
constexpr double kLampY = -1.18;

struct Plan {
  std::size_t training_steps = 61'200;  // "a training set of 61,200 time steps"
  std::size_t passes = 2;               // "in two passes over the training set"
  std::size_t pairs = 7;                // "averaged over seven such pairs of runs"
  std::size_t test_steps = 40;          // the paper does not say: 20 s at 0.5 s a step
  std::size_t final_steps = 10;         // "final": the mean over the test's last 10 steps
};

Plan make_plan(bool quick) {
  Plan p;
  if (!quick) return p;
  p.training_steps = 5'000;
  p.passes = 1;
  p.pairs = 3;
  return p;
}

// The spec and how the robot's readings reach it.
struct Setup : SensorWiring {
  HordeSpec spec;
  RobotOptions robot;
  std::vector<double> behaviour;  // the file's behaviour policy: fixed probabilities
  std::size_t light = 0;          // the robot sensor the cumulant scales
  std::string light_name;
  std::size_t feature_set = 0;
};

Result<Setup> make_setup(std::uint64_t seed) {
  Setup s;
  Result<HordeSpec> spec = shipped_horde("light_seeking.toml");
  if (!spec.ok()) return spec.status();
  s.spec = std::move(spec).value();
  s.robot = {.seed = seed, .time_step = s.spec.time_step, .action_set = "wheels27"};
  Result<std::unique_ptr<Robot>> robot = make_robot("critterbot", s.robot);
  if (!robot.ok()) return robot.status();
  if (robot.value()->action_set().actions != s.spec.actions)
    return Status::InvalidArgument(std::string(kName) +
                                   ": the horde file's actions are not the Critterbot's wheels27");
  const RobotInfo& info = robot.value()->info();
  Result<SensorWiring> wiring = wire_sensors(kName, s.spec, info);
  if (!wiring.ok()) return wiring.status();
  static_cast<SensorWiring&>(s) = std::move(wiring).value();
  if (s.spec.demons.size() != 1 || s.spec.demons[0].kind != DemonSpec::Kind::kControl)
    return Status::InvalidArgument(std::string(kName) + ": the file must have one control demon");
  if (s.spec.behaviour == kNone ||
      s.spec.policies[s.spec.behaviour].kind != PolicySpec::Kind::kFixed)
    return Status::InvalidArgument(std::string(kName) + ": the behaviour must be a fixed policy");
  s.behaviour = s.spec.policies[s.spec.behaviour].probabilities;
  // The light the cumulant reads: the sensor itself, or the one sensor its
  // formula scales.
  const DemonSpec& d = s.spec.demons[0];
  std::size_t light = d.cumulant.kind == Expression::Kind::kSignal ? d.cumulant.index : kNone;
  if (light != kNone && s.spec.signals[light].derived()) {
    const std::vector<std::size_t>& reads = s.spec.signals[light].formula.signals;
    light = reads.size() == 1 ? reads[0] : kNone;
  }
  if (light == kNone || s.signal_sensor[light] == kNone)
    return Status::InvalidArgument(std::string(kName) +
                                   ": the cumulant must be a light sensor or a scaling of one");
  s.light = s.robot_sensor[s.signal_sensor[light]];
  s.light_name = s.spec.signals[light].name;
  s.feature_set = d.feature_set;
  if (Status st = check_features_read_sensors(kName, s.spec, s, s.feature_set); !st.ok()) return st;
  return s;
}

// The training set: the observations S_0 .. S_N (engine sensors), the
// actions A_0 .. A_{N-1} and b(A_t|S_t) of one random walk, recorded once.
struct TrainingSet {
  std::size_t n_sensors = 0;
  std::vector<double> observations;  // ((N + 1) x n_sensors)
  std::vector<std::size_t> actions;  // (N)
  std::vector<double> b;             // (N)
  std::span<const double> observation(std::size_t t) const {
    return std::span<const double>(observations).subspan(t * n_sensors, n_sensors);
  }
};

Result<TrainingSet> record(const Setup& s, std::size_t steps, std::uint64_t seed) {
  RobotOptions ro = s.robot;
  ro.seed = seed;
  Result<std::unique_ptr<Robot>> made = make_robot("critterbot", ro);
  if (!made.ok()) return made.status();
  Robot& robot = *made.value();
  TrainingSet data;
  data.n_sensors = s.robot_sensor.size();
  data.observations.reserve((steps + 1) * data.n_sensors);
  data.actions.reserve(steps);
  data.b.reserve(steps);
  std::vector<double> readings(robot.info().sensors.size()), observation(data.n_sensors),
      signals(s.spec.signals.size());
  Random rng(derive_seed(seed, {1}));
  for (std::size_t t = 0;; ++t) {
    robot.observe(readings);
    s.fill(readings, observation, signals);
    data.observations.insert(data.observations.end(), observation.begin(), observation.end());
    if (t == steps) break;
    const std::size_t a = rng.pick(s.behaviour);
    data.actions.push_back(a);
    data.b.push_back(s.behaviour[a]);
    robot.step(a);
  }
  return data;
}

// The training set replayed as a stream: S_t with the recorded A_t and
// b(A_t|S_t) (the last observation has none).
class TrainingStream final : public Stream {
 public:
  TrainingStream(const TrainingSet& data, const HordeSpec& spec) : data_(data) {
    info_.source = "the recorded random walk";
    info_.robot = "critterbot";
    for (std::size_t i : spec.sensor_signals()) info_.sensors.push_back(spec.signals[i].sensor);
    info_.actions = spec.actions;
    info_.time_step = spec.time_step;
  }
  const StreamInfo& info() const override { return info_; }
  Result<bool> next(StreamStep& step) override {
    if (t_ > data_.actions.size()) return false;
    const std::span<const double> obs = data_.observation(t_);
    std::copy(obs.begin(), obs.end(), step.sensors.begin());
    step.time = static_cast<double>(t_) * info_.time_step;
    step.has_action = t_ < data_.actions.size();
    if (step.has_action) {
      step.action = data_.actions[t_];
      step.b = data_.b[t_];
    }
    ++t_;
    return true;
  }
  Status act(std::size_t action, double /*b*/) override {
    if (t_ <= data_.actions.size() && action != data_.actions[t_ - 1])
      return Status::InvalidArgument(fmt::format("{}: step {} took action {}, recorded {}",
                                                 info_.source, t_ - 1, action,
                                                 data_.actions[t_ - 1]));
    return Status::Ok();
  }

 private:
  const TrainingSet& data_;
  StreamInfo info_;
  std::size_t t_ = 0;
};

// Feeds the mirror feature set the signals of every observation the engine
// sees, so that its IHT hands out the engine's indices.
class MirrorObserver final : public RunObserver {
 public:
  MirrorObserver(const Setup& s, FeatureSet* mirror)
      : s_(s), mirror_(mirror), x_(mirror->make_vector()), signals_(s.spec.signals.size()) {}
  Status on_step(const RunStep& step) override {
    s_.signals_of(step.observation, signals_);
    mirror_->compute(signals_, &x_);
    return Status::Ok();
  }

 private:
  const Setup& s_;
  FeatureSet* mirror_;
  SparseVector x_;
  std::vector<double> signals_;
};

// What learning left after a pass: the mirror feature set and the weights.
struct Snapshot {
  std::size_t pass;
  FeatureSet features;
  std::vector<double> w;
};

// Replays the training set through the engine `passes` times, off-line and
// off-policy, with a break between passes (the last state of one pass does
// not lead to the first of the next).
Result<std::vector<Snapshot>> learn(const Setup& s, const TrainingSet& data, std::size_t passes,
                                    const ExperimentOptions& options) {
  Result<std::unique_ptr<Horde>> made = Horde::create(s.spec);
  if (!made.ok()) return made.status();
  Horde& horde = *made.value();
  Result<FeatureSet> mirror_made = FeatureSet::create(s.spec.feature_sets[s.feature_set].config);
  if (!mirror_made.ok()) return mirror_made.status();
  FeatureSet mirror = std::move(mirror_made).value();
  MirrorObserver observer(s, &mirror);
  Result<std::unique_ptr<Runner>> runner = Runner::create(horde, {});
  if (!runner.ok()) return runner.status();
  runner.value()->add_observer(&observer);
  std::vector<Snapshot> snapshots;
  for (std::size_t pass = 1; pass <= passes; ++pass) {
    // A second run of the runner starts a new trajectory.
    TrainingStream stream(data, s.spec);
    if (Result<RunSummary> run = runner.value()->run(stream); !run.ok()) return run.status();
    if (horde.frozen(0))
      return Status::Diverged(fmt::format("{}: the demon diverged in pass {}", kName, pass));
    snapshots.push_back({pass, mirror, horde.weights(0)});
    progress(options, kName,
             fmt::format("pass {}/{} over {} steps", pass, passes, data.actions.size()));
  }
  return snapshots;
}

// One test run from the centre facing away from the light, learning off:
// the light reading of S_0 .. S_steps under the greedy policy of `snapshot`,
// or under the behaviour when snapshot is null.
Result<std::vector<double>> test_run(const Setup& s, const Snapshot* snapshot, std::size_t steps,
                                     std::uint64_t seed) {
  RobotOptions ro = s.robot;
  ro.seed = seed;
  ro.settings = {{"start_x", "0"},
                 {"start_y", "0"},
                 {"start_heading", fmt::format("{}", heading_away_from(0, 0, kLampX, kLampY))}};
  Result<std::unique_ptr<Robot>> made = make_robot("critterbot", ro);
  if (!made.ok()) return made.status();
  Robot& robot = *made.value();
  robot.reset(seed);  // from the start pose the settings give
  std::vector<double> readings(robot.info().sensors.size()), observation(s.robot_sensor.size()),
      signals(s.spec.signals.size()), light;
  std::optional<FeatureSet> features;
  std::optional<ActionValues> values;
  if (snapshot) {
    features.emplace(snapshot->features);
    Result<ActionValues> q = ActionValues::create(
        *features, s.spec.feature_sets[s.feature_set].shared, s.spec.actions.size());
    if (!q.ok()) return q.status();
    values.emplace(std::move(q).value());
  }
  SparseVector x(features ? features->max_active() : 0);
  Random rng(derive_seed(seed, {2}));
  for (std::size_t t = 0;; ++t) {
    robot.observe(readings);
    light.push_back(readings[s.light]);
    if (t == steps) break;
    std::size_t a = 0;
    if (snapshot) {
      s.fill(readings, observation, signals);
      features->compute(signals, &x);
      a = values->greedy(x.view(), snapshot->w);
    } else {
      a = rng.pick(s.behaviour);
    }
    robot.step(a);
  }
  return light;
}

// The test of figure 6: `pairs` pairs of runs (learned, random), each pair
// with its own seed; per step the mean and standard error of the light.
struct Curves {
  std::vector<std::vector<double>> learned, random;  // (pairs) x (steps + 1)
};

Result<Curves> test(const Setup& s, const Plan& plan, const Snapshot& snapshot,
                    const ExperimentOptions& options) {
  Curves c;
  c.learned.assign(plan.pairs, {});
  c.random.assign(plan.pairs, {});
  Status st = parallel_for(2 * plan.pairs, worker_threads(options), [&](std::size_t i) -> Status {
    const std::size_t pair = i / 2;
    const bool learned = i % 2 == 0;
    Result<std::vector<double>> light = test_run(s, learned ? &snapshot : nullptr, plan.test_steps,
                                                 derive_seed(options.seed, {30, pair}));
    if (!light.ok()) return light.status();
    (learned ? c.learned : c.random)[pair] = std::move(light).value();
    return Status::Ok();
  });
  if (!st.ok()) return st;
  return c;
}

// The mean over runs at step t, and over the last `last` steps of every run.
double mean_at(const std::vector<std::vector<double>>& runs, std::size_t t) {
  std::vector<double> v;
  for (const std::vector<double>& r : runs) v.push_back(r[t]);
  return mean(v);
}
double se_at(const std::vector<std::vector<double>>& runs, std::size_t t) {
  std::vector<double> v;
  for (const std::vector<double>& r : runs) v.push_back(r[t]);
  return standard_error(v);
}
double final_mean(const std::vector<std::vector<double>>& runs, std::size_t last) {
  std::vector<double> v;
  for (const std::vector<double>& r : runs)
    for (std::size_t t = r.size() - last; t < r.size(); ++t) v.push_back(r[t]);
  return mean(v);
}

Status write_report(const Setup& s, const Plan& plan, const std::vector<Curves>& curves,
                    const ExperimentResult& result, const ExperimentOptions& options) {
  Result<ProseReport> made =
      start_report(kName, options, "Horde: off-policy learning of light seeking");
  if (!made.ok()) return made.status();
  Report& report = made.value().report;
  const ReportTemplate& prose = made.value().prose;
  Table per_step({"pass", "step", "learned_mean", "learned_se", "random_mean", "random_se"});
  Table runs({"pass", "policy", "pair", "step", "light"});
  for (std::size_t p = 0; p < curves.size(); ++p) {
    const Curves& c = curves[p];
    const auto pass = static_cast<std::int64_t>(p + 1);
    for (std::size_t t = 0; t <= plan.test_steps; ++t)
      per_step.add({pass, static_cast<std::int64_t>(t), mean_at(c.learned, t), se_at(c.learned, t),
                    mean_at(c.random, t), se_at(c.random, t)});
    for (std::size_t k = 0; k < plan.pairs; ++k)
      for (std::size_t t = 0; t <= plan.test_steps; ++t) {
        runs.add({pass, "learned", static_cast<std::int64_t>(k), static_cast<std::int64_t>(t),
                  c.learned[k][t]});
        runs.add({pass, "random", static_cast<std::int64_t>(k), static_cast<std::int64_t>(t),
                  c.random[k][t]});
      }
  }
  Table numbers({"name", "value"});
  for (const auto& [name, value] : result.numbers) numbers.add({name, value});
  for (const auto& [file, table] :
       {std::pair<const char*, const Table*>{"light_per_step.csv", &per_step},
        {"test_runs.csv", &runs},
        {"numbers.csv", &numbers}})
    if (Status st = report.write_csv(file, *table); !st.ok()) return st;

  report.heading("What the paper did");
  if (Status st = prose.append(report, "what-the-paper-did"); !st.ok()) return st;
  report.heading("What we did");
  if (Status st =
          prose.append(report, "what-we-did",
                       {{"lamp_x", kLampX},
                        {"lamp_y", kLampY},
                        {"training_steps", plan.training_steps},
                        {"passes", plan.passes},
                        {"heading", heading_away_from(0, 0, kLampX, kLampY)},
                        {"test_steps", plan.test_steps},
                        {"test_seconds", static_cast<double>(plan.test_steps) * s.spec.time_step},
                        {"pairs", plan.pairs},
                        {"light", s.light_name},
                        {"final_steps", plan.final_steps}});
      !st.ok())
    return st;
  report.heading("Results");
  report.table(numbers);
  report.plot({.file = "light_per_step.png",
               .title = "Light readings, learned policy against random behaviour (figure 6)",
               .xlabel = "time step (0.5 s)",
               .ylabel = fmt::format("{} reading (mean over {} runs)", s.light_name, plan.pairs),
               .series = {{.csv = "light_per_step.csv",
                           .x = "step",
                           .y = "learned_mean",
                           .label = "learned policy",
                           .yerr = "learned_se",
                           .where = {fmt::format("pass={}", plan.passes)}},
                          {.csv = "light_per_step.csv",
                           .x = "step",
                           .y = "random_mean",
                           .label = "random behaviour",
                           .yerr = "random_se",
                           .where = {fmt::format("pass={}", plan.passes)}}},
               .caption = "Mean +- standard error over the pairs of runs."});
  report.heading("Simplifications");
  if (Status st = prose.append(report, "simplifications"); !st.ok()) return st;
  if (Status st =
          prose.append(report, "wall-time",
                       {{"wall", result.wall_seconds}, {"threads", worker_threads(options)}});
      !st.ok())
    return st;
  return report.finish(options.plots);
}

}  // namespace

Result<ExperimentResult> run_horde_light_seeking(const ExperimentOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const Plan plan = make_plan(options.quick);
  Result<Setup> made = make_setup(options.seed);
  if (!made.ok()) return made.status();
  const Setup& s = made.value();

  progress(options, kName, fmt::format("recording {} random steps", plan.training_steps));
  Result<TrainingSet> data = record(s, plan.training_steps, derive_seed(options.seed, {10}));
  if (!data.ok()) return data.status();
  Result<std::vector<Snapshot>> snapshots = learn(s, data.value(), plan.passes, options);
  if (!snapshots.ok()) return snapshots.status();

  std::vector<Curves> curves;
  for (const Snapshot& snap : snapshots.value()) {
    Result<Curves> c = test(s, plan, snap, options);
    if (!c.ok()) return c.status();
    curves.push_back(std::move(c).value());
  }

  ExperimentResult result;
  const Curves& last = curves.back();
  result.set("learned_final_light", final_mean(last.learned, plan.final_steps));
  result.set("random_final_light", final_mean(last.random, plan.final_steps));
  result.set("learned_mean_light", final_mean(last.learned, plan.test_steps + 1));
  result.set("random_mean_light", final_mean(last.random, plan.test_steps + 1));
  result.set("start_light", mean_at(last.learned, 0));
  for (std::size_t p = 0; p + 1 < curves.size(); ++p)
    result.set(fmt::format("learned_final_light_pass{}", p + 1),
               final_mean(curves[p].learned, plan.final_steps));
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (Status w = write_report(s, plan, curves, result, options); !w.ok()) return w;
  return result;
}

}  // namespace horde::experiments
