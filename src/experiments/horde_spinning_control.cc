// horde-spinning-control: eight control demons learn off-policy, in parallel,
// to maximise one sensor each while the Critterbot spins at random (Sutton et
// al. 2011, section 5.2, figures 4 and 5; the Horde slides, "Learning
// off-policy control").
//
// The question and the answer are examples/hordes/spinning_control.toml: the
// actions rotate right / rotate left / stop, eight Greedy-GQ(lambda) control
// demons (gamma 0.98, lambda 0.4, alpha_theta 0.1, alpha_w 0.001) over four
// joint tilings of the magnetometer, ir0 and wheel0's velocity, the previous
// action and a bias: 6,148 features. The behaviour (which depends on the
// previous action, so it lives here, not in the file) picks one of the three
// actions at random with a 50% bias toward repeating the previous one.
//
// Evaluation as the paper: at regular points the learned weights are copied
// and each demon's greedy policy is run with learning off for 250 steps, ten
// times from each of three start angles; the mean (normalised) cumulant over
// those steps is the demon's score (figure 5). Then one demon at a time is
// learned on-policy, behaving epsilon-greedily in its own values, to count the
// steps it takes to become as competent (the paper: about 25,000 each).
//
// The engine exposes a control demon's max_a q(s, a) (values()), not the
// per-action values a greedy policy needs, so the greedy policies are rebuilt
// from the demons' weights (Horde::weights) and a mirror of the engine's
// feature set: a FeatureSet built from the same config and fed the same
// signals in the same order, so its tile coder's IHT hands out the same
// indices as the engine's (stacked_action_values() below; a test checks it
// reproduces values()).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "experiments/common.h"
#include "experiments/experiments.h"
#include "horde/report/report.h"
#include "horde/features/feature_set.h"
#include "horde/engine/horde.h"
#include "horde/robots/robot.h"

namespace horde::experiments {

// ---------------------------------------------------------------------------
// Pieces shared with horde_light_seeking.cc and the tests (which declare them).

// q(s, a) = w . phi(s, a) for every action a, from x(s) as the engine stacks
// it (horde.cc, docs/horde-file.md): the unshared components of x(s) are
// copied into action a's block at a * stacked + (their offset among the
// unshared components), the shared ones follow the n blocks once.
// REQUIRES: shared.size() == set.num_components(), w.size() == n * stacked +
// shared size, q.size() == n.
void stacked_action_values(const FeatureSet& set, const std::vector<bool>& shared, SparseView x,
                           std::span<const double> w, std::span<double> q) {
  std::size_t stacked_size = 0;
  for (std::size_t c = 0; c < set.num_components(); ++c)
    if (!shared[c]) stacked_size += set.component_size(c);
  const std::size_t n_actions = q.size();
  std::fill(q.begin(), q.end(), 0.0);
  for (std::size_t j = 0; j < x.size(); ++j) {
    const std::size_t i = x.indices[j];
    // The component of feature i, and how many features of its kind
    // (stacked or shared) come before that component.
    std::size_t c = 0, stacked_before = 0, shared_before = 0;
    while (i >= set.offset(c) + set.component_size(c)) {
      (shared[c] ? shared_before : stacked_before) += set.component_size(c);
      ++c;
    }
    const std::size_t local = i - set.offset(c);
    const double v = x.value(j);
    if (shared[c]) {
      const double wi = w[n_actions * stacked_size + shared_before + local];
      for (std::size_t a = 0; a < n_actions; ++a) q[a] += v * wi;
    } else {
      for (std::size_t a = 0; a < n_actions; ++a)
        q[a] += v * w[a * stacked_size + stacked_before + local];
    }
  }
}

// The action of largest q, the lowest index among ties, as the engine's
// control demons choose it (learners/control_learner.h); NaN never wins.
std::size_t greedy_action(std::span<const double> q) {
  std::size_t best = 0;
  double best_q = -std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < q.size(); ++a)
    if (q[a] > best_q) {
      best_q = q[a];
      best = a;
    }
  return best;
}

// The paper's behaviour: "randomly select one of the three actions, with a
// bias (50% probability) toward repeating the action taken on the previous
// time step" (section 5.2). With probability `repeat` the previous action,
// else one of the n uniformly: b(prev) = repeat + (1 - repeat) / n, every
// other action (1 - repeat) / n; uniform before the first action
// (previous < 0).
void biased_random_probabilities(int previous, double repeat, std::span<double> probs) {
  const double n = static_cast<double>(probs.size());
  const bool has_previous = previous >= 0 && static_cast<std::size_t>(previous) < probs.size();
  for (std::size_t a = 0; a < probs.size(); ++a) {
    probs[a] = has_previous ? (1.0 - repeat) / n : 1.0 / n;
    if (has_previous && a == static_cast<std::size_t>(previous)) probs[a] += repeat;
  }
}

// The first evaluation point whose score reaches `target`, or NaN when none
// does: the steps a learner needed to become that competent.
double steps_to_reach(std::span<const double> steps, std::span<const double> scores,
                      double target) {
  for (std::size_t i = 0; i < scores.size(); ++i)
    if (scores[i] >= target) return steps[i];
  return std::nan("");
}

// A seed for one independent piece of work from the run's seed and the
// piece's coordinates (splitmix64), so no result depends on which thread ran
// it or in which order.
std::uint64_t derive_seed(std::uint64_t seed, std::initializer_list<std::uint64_t> where) {
  std::uint64_t z = seed;
  for (std::uint64_t w : where) {
    z += 0x9E3779B97F4A7C15ull + w;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
  }
  return z;
}

// Draws an action from probs with one uniform number.
std::size_t sample_action(std::span<const double> probs, std::mt19937_64& rng) {
  const double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  double cumulative = 0.0;
  for (std::size_t a = 0; a + 1 < probs.size(); ++a) {
    cumulative += probs[a];
    if (u < cumulative) return a;
  }
  return probs.size() - 1;
}

namespace {

constexpr std::string_view kName = "horde-spinning-control";

// Where the robot spins: 0.4 m from the east wall, so the IR sensors see it
// (at the pen's centre every IR reads ~0: the walls are 1 m away), 1.2 m from
// the charging station's beacon and 1.7 m from the lamp, so the beacon and
// the thermal sensor each have a best heading too (docs/robots/critterbot.md).
constexpr double kStartX = 0.85;
constexpr double kStartY = -0.1;

// The paper's rewards were "the value of one of eight sensors approximately
// normalized to a 0 to 1 range" (section 5.2). These are the simulated
// sensors' physical ranges (docs/robots/critterbot.md); the demons learn from
// and are scored on (reading - lo) / (hi - lo).
struct Normalisation {
  std::string_view prefix;
  double lo, hi;
};
constexpr Normalisation kNormalisations[] = {
    {"ir", 0.0, 255.0},              // reading 0-255
    {"beacon", 0.0, 255.0},          // reading 0-255, flashing: its best average is ~0.5 of its peak
    {"mag_", -13.0, 13.0},           // the 13 uT horizontal field
    {"wheel", -10.0, 10.0},          // the commanded +-10 rad/s
    {"thermal", 22.0, 52.0},         // 22 degC ambient + at most 30 near the lamp
    {"light", 0.0, 1023.0},
};

const Normalisation* find_normalisation(std::string_view sensor) {
  for (const Normalisation& n : kNormalisations)
    if (sensor.substr(0, n.prefix.size()) == n.prefix) return &n;
  return nullptr;
}

double normalise(std::string_view sensor, double reading) {
  const Normalisation* n = find_normalisation(sensor);
  return n ? (reading - n->lo) / (n->hi - n->lo) : reading;
}

}  // namespace

// The question the experiment asks, from the file's. Two readings of the
// paper that the file cannot carry as written (its test pins the paper's
// literal numbers):
//  - rewards: each cumulant, a raw sensor in the file, becomes
//    (reading - lo) / (hi - lo), the paper's "approximately normalized to a 0
//    to 1 range". It matters: the thermal sensor's 22 degC floor swamps its
//    1 degC of signal in the values, and its demon learns nothing raw.
//  - step sizes: alpha_theta = 0.1 and alpha_w = 0.001 are taken per active
//    feature, i.e. divided by ||phi||_1 = 6 (4 tilings, the previous action and
//    the bias), the usual convention of the Horde code base. Used literally
//    per feature (an effective step of 0.6, times rho up to 6) the off-policy
//    curves swing between near-optimal and random from one evaluation to the
//    next (docs/experiments/horde-spinning-control.md).
Result<HordeSpec> spinning_question(HordeSpec spec) {
  for (DemonSpec& d : spec.demons) {
    if (d.cumulant.kind != Expression::Kind::kSignal)
      return Status::InvalidArgument(fmt::format("demon \"{}\": the cumulant must be a sensor", d.name));
    const std::string& sensor = spec.signals[d.cumulant.index].name;
    const Normalisation* n = find_normalisation(sensor);
    if (!n)
      return Status::InvalidArgument(fmt::format("demon \"{}\": no range known for \"{}\"", d.name, sensor));
    Expression r;
    r.kind = Expression::Kind::kFormula;
    r.text = fmt::format("({} - ({})) / {}", sensor, n->lo, n->hi - n->lo);
    r.signals = {d.cumulant.index};
    r.where = d.cumulant.where;
    d.cumulant = std::move(r);
    Result<FeatureSetLayout> layout = feature_set_layout(spec.feature_sets[d.feature_set]);
    if (!layout.ok()) return layout.status();
    const auto active =
        static_cast<double>(layout.value().stacked_max_active + layout.value().shared_max_active);
    d.learner.params.alpha /= active;
    d.learner.params.alpha_h /= active;
  }
  if (Status st = validate(spec); !st.ok()) return st;
  return spec;
}

namespace {

// What the experiment measures and how often (the paper's numbers; quick mode
// shrinks them).
struct Plan {
  std::uint64_t offpolicy_steps = 100'000;  // "for 100,000 time steps"
  std::uint64_t offpolicy_every = 10'000;   // "occasionally interrupted learning"
  std::uint64_t onpolicy_steps = 50'000;    // twice the paper's ~25,000
  std::uint64_t onpolicy_every = 2'500;
  double onpolicy_epsilon = 0.1;            // the paper does not say; see the report
  std::vector<std::size_t> onpolicy_demons = {};  // empty: every demon
  std::size_t eval_steps = 250;             // "for 250 time steps"
  std::size_t repetitions = 10;             // "ten times from each of three ..."
  std::vector<double> start_headings = {0.0, 120.0, 240.0};  // "... starting positions (angles)"
  std::size_t oracle_headings = 36;         // the upper bound's stationary headings
  std::size_t trace_steps = 100;            // figure 4's motions
  double repeat = 0.5;                      // "a bias (50% probability) toward repeating"
  double competence = 0.9;                  // the fraction of the off-policy gain to reach
};

Plan make_plan(bool quick) {
  Plan p;
  if (!quick) return p;
  p.offpolicy_steps = 10'000;
  p.offpolicy_every = 10'000;
  p.onpolicy_steps = 3'000;
  p.onpolicy_every = 1'500;
  p.onpolicy_demons = {5};  // the wheel velocity: the quickest to learn
  p.repetitions = 1;
  p.oracle_headings = 8;
  return p;
}

// The spec and how the robot's readings reach it.
struct Setup : SensorWiring {
  HordeSpec spec;
  RobotOptions robot;
  std::vector<std::size_t> cumulant_sensor;  // (demons) robot sensor of the demon's cumulant
  std::vector<std::string> cumulant_name;    // (demons) that sensor's name
  std::size_t feature_set = 0;
  std::size_t mag_x = kNone, mag_y = kNone;  // robot sensors, for the headings of figure 4
  double file_alpha = 0, file_alpha_h = 0;   // the file's step sizes, before spinning_question()
};

Result<Setup> make_setup(std::uint64_t seed) {
  Setup s;
  Result<HordeSpec> spec = shipped_horde("spinning_control.toml");
  if (!spec.ok()) return spec.status();
  s.spec = std::move(spec).value();
  s.robot = {.seed = seed,
             .time_step = s.spec.time_step,
             .action_set = "rotate",
             .settings = {{"start_x", fmt::format("{}", kStartX)},
                          {"start_y", fmt::format("{}", kStartY)}}};
  Result<std::unique_ptr<Robot>> robot = make_robot("critterbot", s.robot);
  if (!robot.ok()) return robot.status();
  const RobotInfo& info = robot.value()->info();
  if (robot.value()->action_set().actions != s.spec.actions)
    return Status::InvalidArgument(std::string(kName) +
                                   ": the horde file's actions are not the Critterbot's rotate set");
  auto sensor_index = [&](const std::string& name) {
    for (std::size_t i = 0; i < info.sensors.size(); ++i)
      if (info.sensors[i].name == name) return i;
    return kNone;
  };
  Result<SensorWiring> wiring = wire_sensors(kName, s.spec, info);
  if (!wiring.ok()) return wiring.status();
  static_cast<SensorWiring&>(s) = std::move(wiring).value();
  for (const DemonSpec& d : s.spec.demons) {
    if (d.kind != DemonSpec::Kind::kControl || d.cumulant.kind != Expression::Kind::kSignal ||
        s.signal_sensor[d.cumulant.index] == kNone || d.feature_set != s.spec.demons[0].feature_set)
      return Status::InvalidArgument(fmt::format(
          "{}: demon \"{}\" must be a control demon whose cumulant is a sensor, over the first "
          "demon's features", kName, d.name));
    s.cumulant_sensor.push_back(s.robot_sensor[s.signal_sensor[d.cumulant.index]]);
    s.cumulant_name.push_back(s.spec.signals[d.cumulant.index].name);
  }
  s.feature_set = s.spec.demons.at(0).feature_set;
  s.file_alpha = s.spec.demons[0].learner.params.alpha;
  s.file_alpha_h = s.spec.demons[0].learner.params.alpha_h;
  Result<HordeSpec> question = spinning_question(std::move(s.spec));
  if (!question.ok()) return question.status();
  s.spec = std::move(question).value();
  if (Status st = check_features_read_sensors(kName, s.spec, s, s.feature_set); !st.ok())
    return st;
  s.mag_x = sensor_index("mag_x");
  s.mag_y = sensor_index("mag_y");
  return s;
}

// A copy of learning at one moment: the step, the mirror feature set (its IHT)
// and the weights of the demons that were learning.
struct Snapshot {
  std::uint64_t step;
  FeatureSet features;
  std::vector<std::vector<double>> w;
  std::size_t frozen = 0;  // demons the engine had frozen for divergence
};

// One learning run: the engine, the robot, the mirror and the behaviour.
// `behaviour` is kNone for the paper's biased random behaviour, else the
// engine's own (an epsilon-greedy policy of the demon learning on-policy).
Result<std::vector<Snapshot>> learn(const Setup& s, const HordeSpec& spec, const Plan& plan,
                                    std::uint64_t steps, std::uint64_t every,
                                    std::uint64_t seed) {
  Result<std::unique_ptr<Horde>> made = Horde::create(spec);
  if (!made.ok()) return made.status();
  Horde& horde = *made.value();
  RobotOptions ro = s.robot;
  ro.seed = seed;
  Result<std::unique_ptr<Robot>> robot_made = make_robot("critterbot", ro);
  if (!robot_made.ok()) return robot_made.status();
  Robot& robot = *robot_made.value();
  Result<FeatureSet> mirror_made = FeatureSet::create(spec.feature_sets[s.feature_set].config);
  if (!mirror_made.ok()) return mirror_made.status();
  FeatureSet mirror = std::move(mirror_made).value();
  SparseVector x = mirror.make_vector();

  std::vector<double> readings(robot.info().sensors.size()), observation(s.robot_sensor.size()),
      signals(spec.signals.size()), probs(spec.actions.size());
  std::mt19937_64 rng(derive_seed(seed, {1}));
  std::vector<Snapshot> snapshots;
  int previous = kNoAction;
  for (std::uint64_t t = 0;; ++t) {
    robot.observe(readings);
    s.fill(readings, observation, signals);
    horde.observe(observation);
    mirror.compute(signals, previous, &x);  // the IHT sees what the engine's sees
    if (t % every == 0 || t == steps) {
      Snapshot snap{t, mirror, {}};
      for (std::size_t k = 0; k < horde.n_demons(); ++k) {
        snap.w.push_back(horde.weights(k));
        if (horde.frozen(k)) ++snap.frozen;
      }
      snapshots.push_back(std::move(snap));
    }
    if (t == steps) break;
    if (spec.behaviour == kNone) biased_random_probabilities(previous, plan.repeat, probs);
    else horde.behaviour(probs);
    const std::size_t a = sample_action(probs, rng);
    horde.act(a, probs[a]);
    robot.step(a);
    previous = static_cast<int>(a);
  }
  return snapshots;
}

// The spec that learns demon k alone, on-policy: its behaviour is the
// epsilon-greedy policy of the demon's own values.
Result<HordeSpec> onpolicy_spec(const HordeSpec& spec, std::size_t k, double epsilon) {
  HordeSpec one = spec;
  one.demons = {spec.demons[k]};
  PolicySpec behave;
  behave.name = "explore_" + spec.demons[k].name;
  behave.kind = PolicySpec::Kind::kEpsilonGreedy;
  behave.demon = 0;
  behave.epsilon = epsilon;
  one.policies = {behave};
  one.behaviour = 0;
  if (Status st = fill_dependencies(&one); !st.ok()) return st;
  if (Status st = validate(one); !st.ok()) return st;
  return one;
}

// Robots for the evaluation runs, reused across them: reset() puts a robot in
// its start state and reseeds its noise, so a run's result does not depend on
// which robot ran it.
class RobotPool {
 public:
  explicit RobotPool(RobotOptions options) : options_(std::move(options)) {}
  Result<std::unique_ptr<Robot>> acquire() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!free_.empty()) {
        std::unique_ptr<Robot> r = std::move(free_.back());
        free_.pop_back();
        return r;
      }
    }
    return make_robot("critterbot", options_);
  }
  void release(std::unique_ptr<Robot> r) {
    std::lock_guard<std::mutex> lock(mu_);
    free_.push_back(std::move(r));
  }

 private:
  RobotOptions options_;
  std::mutex mu_;
  std::vector<std::unique_ptr<Robot>> free_;
};

// Who chooses the actions of an evaluation run.
struct Controller {
  const Snapshot* snapshot = nullptr;  // the greedy policy of snapshot->w[weights]
  std::size_t weights = 0;
  int constant = -1;                   // >= 0: always this action
  // Otherwise the paper's biased random behaviour, with this bias.
  double repeat = 0.5;
};

// One evaluation run: from start_heading, `steps` steps under the controller,
// learning off. Returns the mean reading of every robot sensor over S_1 ..
// S_steps; `headings`, when given, gets the heading (degrees, from the
// magnetometer) of S_0 .. S_steps.
Result<std::vector<double>> run_episode(const Setup& s, Robot& robot, const Controller& control,
                                        double start_heading, std::size_t steps,
                                        std::uint64_t seed, std::vector<double>* headings = nullptr) {
  if (Status st = robot.set("start_heading", fmt::format("{}", start_heading)); !st.ok()) return st;
  robot.reset(seed);
  const HordeSpec& spec = s.spec;
  const std::size_t n_sensors = robot.info().sensors.size();
  std::vector<double> readings(n_sensors), sums(n_sensors, 0.0), observation(s.robot_sensor.size()),
      signals(spec.signals.size()), probs(spec.actions.size()), q(spec.actions.size());
  std::mt19937_64 rng(derive_seed(seed, {2}));
  std::optional<FeatureSet> features;
  if (control.snapshot) features.emplace(control.snapshot->features);  // its IHT may grow
  SparseVector x(features ? features->max_active() : 0);
  const std::vector<bool>& shared = spec.feature_sets[s.feature_set].shared;
  int previous = kNoAction;
  for (std::size_t t = 0;; ++t) {
    robot.observe(readings);
    if (headings)
      headings->push_back(std::atan2(readings[s.mag_x], readings[s.mag_y]) * 180.0 /
                          std::numbers::pi);
    if (t > 0)
      for (std::size_t i = 0; i < n_sensors; ++i) sums[i] += readings[i];
    if (t == steps) break;
    std::size_t a = 0;
    if (control.snapshot) {
      s.fill(readings, observation, signals);
      features->compute(signals, previous, &x);
      stacked_action_values(*features, shared, x.view(), control.snapshot->w[control.weights], q);
      a = greedy_action(q);
    } else if (control.constant >= 0) {
      a = static_cast<std::size_t>(control.constant);
    } else {
      biased_random_probabilities(previous, control.repeat, probs);
      a = sample_action(probs, rng);
    }
    robot.step(a);
    previous = static_cast<int>(a);
  }
  for (double& v : sums) v /= static_cast<double>(steps);
  return sums;
}

// One evaluation of one demon at one snapshot: what the learning curves plot.
struct CurvePoint {
  std::string phase;  // "off-policy" or "on-policy"
  std::size_t demon = 0;
  std::uint64_t step = 0;
  std::vector<double> scores;  // (headings x repetitions) mean normalised cumulant
};

struct Results {
  std::vector<CurvePoint> curves;
  std::vector<std::vector<double>> random;  // (runs) x (demons)
  std::vector<std::vector<double>> oracle;  // (policies) x (demons)
  std::vector<std::string> oracle_label;
  std::vector<std::vector<double>> traces;  // (demons) headings of the final policy
};

// Every evaluation run, in parallel: the snapshots of every learning run, the
// behaviour's own runs, the upper bound's constant-action runs and figure 4's
// traces.
Status evaluate(const Setup& s, const Plan& plan, const std::vector<Snapshot>& offpolicy,
                const std::vector<std::vector<Snapshot>>& onpolicy,
                const ExperimentOptions& options, Results* out) {
  const std::size_t n_demons = s.spec.demons.size();
  const std::size_t per_point = plan.start_headings.size() * plan.repetitions;
  struct Job {
    CurvePoint* point = nullptr;  // a learning-curve evaluation
    std::vector<double>* row = nullptr;  // a behaviour or upper-bound run: every demon's sensor
    Controller control;
    std::size_t demon = 0, slot = 0;
    double heading = 0.0;
    std::uint64_t seed = 0;
  };
  std::vector<Job> jobs;
  auto add_curve = [&](const std::string& phase, std::size_t demon, const Snapshot& snap) {
    out->curves.push_back({phase, demon, snap.step, std::vector<double>(per_point)});
  };
  for (const Snapshot& snap : offpolicy)
    for (std::size_t k = 0; k < n_demons; ++k) add_curve("off-policy", k, snap);
  std::vector<std::size_t> on_demons = plan.onpolicy_demons;
  if (on_demons.empty())
    for (std::size_t k = 0; k < n_demons; ++k) on_demons.push_back(k);
  for (std::size_t j = 0; j < onpolicy.size(); ++j)
    for (const Snapshot& snap : onpolicy[j]) add_curve("on-policy", on_demons[j], snap);
  // Jobs point into out->curves: built after it stops growing.
  std::size_t c = 0;
  auto add_jobs = [&](const Snapshot& snap, std::size_t weights, std::uint64_t tag) {
    CurvePoint& p = out->curves[c++];
    for (std::size_t h = 0; h < plan.start_headings.size(); ++h)
      for (std::size_t r = 0; r < plan.repetitions; ++r)
        jobs.push_back({.point = &p,
                        .control = {.snapshot = &snap, .weights = weights, .repeat = plan.repeat},
                        .demon = p.demon,
                        .slot = h * plan.repetitions + r,
                        .heading = plan.start_headings[h],
                        .seed = derive_seed(options.seed, {tag, p.demon, snap.step, h, r})});
  };
  for (const Snapshot& snap : offpolicy)
    for (std::size_t k = 0; k < n_demons; ++k) add_jobs(snap, k, 10);
  for (std::size_t j = 0; j < onpolicy.size(); ++j)
    for (const Snapshot& snap : onpolicy[j]) add_jobs(snap, 0, 11);

  out->random.assign(per_point, std::vector<double>(n_demons));
  for (std::size_t h = 0; h < plan.start_headings.size(); ++h)
    for (std::size_t r = 0; r < plan.repetitions; ++r)
      jobs.push_back({.row = &out->random[h * plan.repetitions + r],
                      .control = {.repeat = plan.repeat},
                      .heading = plan.start_headings[h],
                      .seed = derive_seed(options.seed, {12, h, r})});
  // The upper bound: each constant action from each of the oracle headings
  // (stopping there, or spinning on), the best of which a policy that first
  // had to turn could only approach.
  for (std::size_t a = 0; a < s.spec.actions.size(); ++a)
    for (std::size_t h = 0; h < plan.oracle_headings; ++h)
      out->oracle_label.push_back(fmt::format(
          "{} from {}", s.spec.actions[a], 360.0 * static_cast<double>(h) /
                                                 static_cast<double>(plan.oracle_headings)));
  out->oracle.assign(out->oracle_label.size(), std::vector<double>(n_demons));
  for (std::size_t a = 0, i = 0; a < s.spec.actions.size(); ++a)
    for (std::size_t h = 0; h < plan.oracle_headings; ++h, ++i)
      jobs.push_back({.row = &out->oracle[i],
                      .control = {.constant = static_cast<int>(a)},
                      .heading = 360.0 * static_cast<double>(h) /
                                 static_cast<double>(plan.oracle_headings),
                      .seed = derive_seed(options.seed, {13, a, h})});

  RunProgress ticker(options, kName, "evaluation runs", jobs.size() + n_demons,
                     std::chrono::seconds(5));
  RobotPool pool(s.robot);
  Status st = parallel_for(jobs.size(), worker_threads(options), [&](std::size_t i) -> Status {
    const Job& job = jobs[i];
    Result<std::unique_ptr<Robot>> robot = pool.acquire();
    if (!robot.ok()) return robot.status();
    Result<std::vector<double>> means =
        run_episode(s, *robot.value(), job.control, job.heading, plan.eval_steps, job.seed);
    pool.release(std::move(robot).value());
    if (!means.ok()) return means.status();
    if (job.point) {
      job.point->scores[job.slot] =
          normalise(s.cumulant_name[job.demon], means.value()[s.cumulant_sensor[job.demon]]);
    } else {
      for (std::size_t k = 0; k < n_demons; ++k)
        (*job.row)[k] = normalise(s.cumulant_name[k], means.value()[s.cumulant_sensor[k]]);
    }
    ticker.done();
    return Status::Ok();
  });
  if (!st.ok()) return st;
  // Figure 4: each final policy from the standard start (heading 0).
  out->traces.assign(n_demons, {});
  return parallel_for(n_demons, worker_threads(options), [&](std::size_t k) -> Status {
    Result<std::unique_ptr<Robot>> robot = pool.acquire();
    if (!robot.ok()) return robot.status();
    Result<std::vector<double>> means =
        run_episode(s, *robot.value(), {.snapshot = &offpolicy.back(), .weights = k}, 0.0,
                    plan.trace_steps, derive_seed(options.seed, {14, k}), &out->traces[k]);
    pool.release(std::move(robot).value());
    ticker.done();
    return means.ok() ? Status::Ok() : means.status();
  });
}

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
  Result<Report> made = Report::create(options.out_dir, "Horde: off-policy learning of eight spinning control policies");
  if (!made.ok()) return made.status();
  Report& report = made.value();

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
  for (const auto& [file, table] : {std::pair<const char*, const Table*>{"learning_curves.csv", &curves},
                                    {"evaluation_runs.csv", &runs},
                                    {"summary.csv", &summary},
                                    {"upper_bound_runs.csv", &oracle},
                                    {"policy_headings.csv", &traces}})
    if (Status st = report.write_csv(file, *table); !st.ok()) return st;

  report.heading("What the paper did");
  report.text(
      "Sutton et al. (2011), section 5.2: the Critterbot spun in place under a biased random "
      "behaviour (rotate right, rotate left or stop, repeating the previous action with a 50% "
      "bias) while eight Greedy-GQ(lambda) control demons learned off-policy, for 100,000 steps "
      "of about 100 ms, to maximise one sensor each (four IR sensors, the magnetometer, one "
      "wheel's velocity, a thermal sensor and the charging station's IR beacon; gamma 0.98, "
      "lambda 0.4, alpha_theta 0.1, alpha_w 0.001; four joint tilings of the magnetometer, an IR "
      "sensor and a wheel velocity, 8 regions each, the previous action and a bias: 6,148 "
      "features). Learning was interrupted now and then to run each demon's greedy policy "
      "on-policy for 250 steps with learning off, 10 times from each of 3 start angles "
      "(figure 5). **Finding:** all eight demons learned near-optimal policies (figure 4 shows "
      "four of them); learning a single demon on-policy took about 25,000 steps, so eight "
      "off-policy demons in 100,000 steps is four times longer for eight policies.");
  report.heading("What we did");
  const DemonSpec& d0 = s.spec.demons[0];
  report.text(fmt::format(
      "The simulated Critterbot (docs/robots/critterbot.md) with the `rotate` actions at 0.1 s "
      "steps, spinning at ({}, {}) m: 0.4 m from the east wall, so that the IR sensors see "
      "something (at the centre of the pen every IR reads about 0). Questions and features: "
      "`examples/hordes/spinning_control.toml`, with two readings of the paper the file does "
      "not carry (see *Simplifications*): each reward is normalised, `{}` for the first demon "
      "(IR and beacon / 255, magnetometer over -13..13 uT, wheel velocity over -10..10 rad/s, "
      "thermal over 22..52 degC), and the step sizes {} and {} are per active feature, "
      "divided by the 6 active features: alpha = {:.5g}, alpha_h = {:.5g}.",
      kStartX, kStartY, d0.cumulant.text, s.file_alpha, s.file_alpha_h,
      d0.learner.params.alpha, d0.learner.params.alpha_h));
  report.text(fmt::format(
      "{} off-policy steps from the biased random behaviour, the weights copied every {} "
      "steps; each copy's {} greedy policies run with learning off for {} steps, {} times from "
      "each of the start headings {} degrees (the repetitions differ in their sensor noise). "
      "The score is the mean normalised reward over the run. The greedy policy is rebuilt from "
      "the demon's weights and a mirror of the engine's feature set (the engine exposes "
      "max_a q, not q(s, .)). *random* is the behaviour's own score; *best* an upper bound: the "
      "best of holding one action for the whole run from {} start headings (stopping at the "
      "best heading from step 0, or spinning on). The on-policy comparison learns each of {} "
      "demon(s) alone for {} steps with the same learner and parameters, behaving "
      "epsilon-greedily (epsilon {}) in its own values, evaluated the same way every {} steps. "
      "*offpolicy_steps* and *onpolicy_steps* are the first evaluation at which a demon reached "
      "{:.0f}% of the way from the behaviour's score to the off-policy demon's final score.",
      plan.offpolicy_steps, plan.offpolicy_every, s.spec.demons.size(), plan.eval_steps,
      plan.repetitions, fmt::join(plan.start_headings, ", "), plan.oracle_headings,
      plan.onpolicy_demons.empty() ? s.spec.demons.size() : plan.onpolicy_demons.size(),
      plan.onpolicy_steps, plan.onpolicy_epsilon, plan.onpolicy_every, 100.0 * plan.competence));
  report.heading("Results");
  report.table(summary);
  report.plot({.file = "learning_curves.png",
               .title = "Off-policy learning curves (figure 5)",
               .xlabel = "time steps of off-policy training",
               .ylabel = "mean normalised reward, greedy policy, learning off",
               .series = {{.csv = "learning_curves.csv", .x = "step", .y = "mean",
                           .label = "", .yerr = "se", .where = {"phase=off-policy"},
                           .split_by = "sensor"}},
               .caption = fmt::format("Each point: {} evaluation runs of {} steps.",
                                      plan.start_headings.size() * plan.repetitions,
                                      plan.eval_steps)});
  report.plot({.file = "onpolicy_curves.png",
               .title = "One demon at a time, learned on-policy",
               .xlabel = "time steps of on-policy training",
               .ylabel = "mean normalised reward, greedy policy, learning off",
               .series = {{.csv = "learning_curves.csv", .x = "step", .y = "mean",
                           .label = "", .yerr = "se", .where = {"phase=on-policy"},
                           .split_by = "sensor"}},
               .caption = "Compare with the off-policy curves, where all eight learned at once."});
  report.plot({.file = "policy_headings.png",
               .title = "The final policies from the standard start (figure 4)",
               .xlabel = "time step (0.1 s)",
               .ylabel = "heading (degrees, unwrapped)",
               .series = {{.csv = "policy_headings.csv", .x = "step", .y = "heading_deg",
                           .label = "", .split_by = "sensor"}},
               .caption = "The heading from the magnetometer under each demon's greedy policy."});
  report.heading("Simplifications");
  report.text(
      "The pen holds one lamp, one charging station and walls; the sensors are modelled "
      "(docs/robots/critterbot.md). The thermal sensor and the beacon are weak at any spot "
      "where the IR sensors also see a wall (1.7 m from the lamp, 1.2 m from the beacon), so "
      "their scores are small in absolute terms: compare them with *best*. The file's "
      "cumulants are the raw readings and its step sizes the paper's literal numbers (its test "
      "pins both); the experiment normalises the rewards as the paper did (the thermal "
      "sensor's 22 degC floor otherwise swamps its 1 degC of signal) and reads the step sizes "
      "per active feature (used per feature, an effective step of 0.6 times rho up to 6, the "
      "off-policy curves swing between near-optimal and random from one evaluation to the "
      "next). The paper does not say how the on-policy demon explored; we use epsilon-greedy "
      "with the same learner.");
  report.text(fmt::format("Wall time: {:.1f} s with {} threads.", wall_seconds,
                          worker_threads(options)));
  return report.finish(options.plots);
}

}  // namespace

Result<ExperimentResult> run_horde_spinning_control(const ExperimentOptions& options) {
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

}  // namespace horde::experiments
