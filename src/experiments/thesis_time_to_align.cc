// The time-to-align case study (Rafiee 2018, MSc thesis, chapter 7; Rafiee,
// Ghiassian, White & Sutton 2019, AAMAS, section 6) on the simulated Kobuki.
//
// The question and features are the demon "align" of
// examples/experiments/thesis_time_to_align.toml: turn left or right in place
// until the front IR receiver sees the charging station, cumulant -1 per step,
// a wrap tile coder over the gyro's orientation. The thesis recorded 80
// batches of 1,000 steps of a behaviour that repeats its previous turn with
// probability 0.9, half starting aligned and half roughly opposite, and learned
// offline from 4 runs of 20 batches; it tested each learner's greedy policy on
// the robot after 1,000, 5,000, 10,000 and 20,000 steps from 4 starting
// orientations for 250 steps and reported the return (figure 7.4). Here the
// sweep task "thesis-time-to-align" does one learner setting on one run: the
// run's batches are recorded once (prepare), each cell learns over them and
// tests its greedy policy on a fresh simulated Kobuki (evaluate). The
// experiment runs the thesis' selected settings (examples/sweeps/
// thesis-time-to-align.toml) and adds figure 7.2 (the learned action values
// against orientation), a random-behaviour and an optimal-policy baseline.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "experiments/common.h"
#include "experiments/experiments.h"
#include "horde/questions/compiled_expression.h"
#include "horde/report/report.h"
#include "horde/features/action_features.h"
#include "horde/features/feature_set.h"
#include "horde/learners/control_registry.h"
#include "horde/robots/robot.h"

namespace horde::experiments {
namespace time_to_align {

constexpr std::string_view kName = "thesis-time-to-align";
constexpr std::string_view kHordeFile = "thesis_time_to_align.toml";
constexpr std::string_view kSweepFile = "thesis-time-to-align.toml";
constexpr std::string_view kFullSweepFile = "thesis-time-to-align-full.toml";
constexpr std::string_view kDemon = "align";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The protocol: the thesis' numbers that are not part of the question.
// "The behavior policy selected between turning left and right randomly at
// each time step with a 90 percent bias toward repeating the previous action"
// (7.3); with no previous action (a batch's first step) both are equally likely.
constexpr double kRepeat = 0.9;
constexpr std::size_t kBatchSteps = 1000;   // "80 batches of data each of size 1000" (7.3)
constexpr std::size_t kBatchesPerRun = 20;  // "20 batches of data for each run" (7.3)
// Quick mode: 8,000 steps per run, by which Q-learning and Greedy-ABQ have
// learned in most runs (they need 5,000 to 10,000 steps).
constexpr std::size_t kQuickBatches = 8;
// "the evaluation points were 1000, 5000, 10000, 20000 times steps"; "The
// length of the tests were 250 time steps" (7.4).
constexpr std::array<std::size_t, 4> kEvaluationPoints = {1000, 5000, 10000, 20000};
constexpr std::size_t kTestSteps = 250;
// The four starting orientations of the tests, degrees from facing the
// station (counter-clockwise positive). Figure 7.3 shows them only as a
// picture; these four, two on each side, give an optimal policy about the
// -30 the thesis quotes (7.4): about 21 steps from +-90 and 38 from +-150.
constexpr std::array<double, 4> kStartHeadings = {90.0, 150.0, -150.0, -90.0};
// Where a batch starts: "For half of the batches, the Kobuki started from the
// orientation at which it was aligned with the charging station and for the
// other half, it started from roughly the opposite orientation" (7.3). The
// robot was put back by hand, so each start is jittered (uniform, degrees).
constexpr double kAlignedJitter = 5.0;
constexpr double kOppositeJitter = 20.0;
// Episodes of the random-behaviour baseline per starting orientation.
constexpr std::size_t kRandomRepeats = 25;
constexpr std::size_t kQuickRandomRepeats = 3;
// Figure 7.2's orientations: a grid over the circle.
constexpr std::size_t kCurvePoints = 101;

// ---- Seeds and random numbers ------------------------------------------

// splitmix64: decorrelates the seeds of batches, tests and baselines.
std::uint64_t mix(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ULL + stream + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// A small deterministic generator of uniforms in [0, 1) (the same numbers on
// every standard library, unlike std::uniform_real_distribution).
class Uniform {
 public:
  explicit Uniform(std::uint64_t seed) : state_(seed) {}
  double operator()() {
    state_ += 0x9E3779B97F4A7C15ULL;
    return static_cast<double>(mix(state_, 0) >> 11) * 0x1.0p-53;
  }

 private:
  std::uint64_t state_;
};

// ---- The behaviour and the return ----------------------------------------

// b(a | previous action): kRepeat for repeating, 1 - kRepeat for switching
// between the two turns; uniform with no previous action (previous < 0).
double behaviour_probability(int previous, std::size_t action, std::size_t n_actions = 2) {
  if (previous < 0) return 1.0 / static_cast<double>(n_actions);
  if (static_cast<std::size_t>(previous) == action) return kRepeat;
  return (1.0 - kRepeat) / static_cast<double>(n_actions - 1);
}

// Draws the behaviour's next action.
std::size_t behaviour_action(int previous, std::size_t n_actions, Uniform& u) {
  const double r = u();
  double cdf = 0.0;
  for (std::size_t a = 0; a + 1 < n_actions; ++a) {
    cdf += behaviour_probability(previous, a, n_actions);
    if (r < cdf) return a;
  }
  return n_actions - 1;
}

// The return of a test, accumulated forward:
// G_0 = C_1 + (1 - gamma_1) Z_1 + gamma_1 (C_2 + ...). With the question's
// cumulant -1 and continuation 0 once aligned it is the number of steps to
// alignment, negated; the test stops once the product of the gammas is 0.
struct ForwardReturn {
  double g = 0.0;
  double discount = 1.0;
  void add(double c_tp1, double z_tp1, double gamma_tp1) {
    g += discount * (c_tp1 + (1.0 - gamma_tp1) * z_tp1);
    discount *= gamma_tp1;
  }
  bool open() const { return discount != 0.0; }
};

double trajectory_return(std::span<const double> cumulants, std::span<const double> gammas) {
  ForwardReturn r;
  for (std::size_t k = 0; k < cumulants.size() && k < gammas.size() && r.open(); ++k)
    r.add(cumulants[k], 0.0, gammas[k]);
  return r.g;
}

std::vector<double> test_start_headings() {
  return {kStartHeadings.begin(), kStartHeadings.end()};
}

// ---- The question, evaluated on the robot's readings ---------------------

const Result<HordeSpec>& align_spec() {
  static const Result<HordeSpec> spec = shipped_horde(kHordeFile);
  return spec;
}

// The demon "align" of the horde file on one robot: the spec's signals (its
// sensors read from the robot by name, then its formulas), x(s) from the
// demon's feature set, phi(s, a) stacked as the Horde engine stacks it (the
// non-shared components copied into one block per action, the shared ones
// after the blocks; features/action_features.h), and the question's
// cumulant, continuation, terminal pseudo-reward and lambda at that state.
// Not movable: the compiled expressions point into signals_.
class AlignQuestion {
 public:
  AlignQuestion(const AlignQuestion&) = delete;
  AlignQuestion& operator=(const AlignQuestion&) = delete;

  // `features`: the feature set to compute x(s) with (a recording's, whose
  // IHT has seen its tiles), or none for a fresh one. robot may be null when
  // only features of given signals are needed (compute_at).
  static Result<std::unique_ptr<AlignQuestion>> create(const HordeSpec& spec,
                                                       const RobotInfo* robot,
                                                       const FeatureSet* features);

  // Reads S_t from the robot's readings (info().sensors order) and computes
  // everything at it. InvalidArgument when a signal is not finite.
  Status observe(std::span<const double> sensors);
  // Computes x(s) and phi(s, a) from given signal values (figure 7.2).
  void compute_at(std::span<const double> signals);

  std::span<const SparseView> phi() const { return phi_; }
  double cumulant() const { return cumulant_; }
  double gamma() const { return gamma_; }
  double terminal() const { return terminal_; }
  double lambda() const { return lambda_; }
  double signal(std::size_t i) const { return signals_[i]; }
  std::size_t n_signals() const { return signals_.size(); }
  std::size_t n_actions() const { return n_actions_; }
  std::size_t n_features() const { return stacker_->size(); }
  // The robot's index of the question's action a.
  std::size_t robot_action(std::size_t a) const { return robot_action_[a]; }
  const FeatureSet& features() const { return *features_; }

 private:
  AlignQuestion() = default;
  Status build(const HordeSpec& spec, const RobotInfo* robot, const FeatureSet* features);
  void stack();

  std::size_t n_actions_ = 0;
  std::vector<double> signals_;  // (n_signals): fixed size, compiled expressions point here
  std::vector<double> demon_values_;
  std::vector<std::size_t> sensor_of_signal_;  // robot sensor index, or kNone (derived)
  std::vector<CompiledExpression> formulas_;    // (n_signals); used for derived signals
  std::vector<bool> derived_;
  CompiledExpression cumulant_expr_, gamma_expr_, terminal_expr_, lambda_expr_;
  std::optional<FeatureSet> features_;
  SparseVector x_, x_state_, x_shared_;
  // Per component of the feature set: shared or not, its range in x(s) and
  // its offset in the per-action or the shared part (as the engine does).
  std::vector<bool> shared_;
  std::vector<FeatureIndex> begin_, end_, new_offset_;
  std::optional<ActionStacker> stacker_;
  std::vector<SparseView> phi_;
  std::vector<std::size_t> robot_action_;
  double cumulant_ = 0.0, gamma_ = 0.0, terminal_ = 0.0, lambda_ = 0.0;
};

Result<std::unique_ptr<AlignQuestion>> AlignQuestion::create(const HordeSpec& spec,
                                                             const RobotInfo* robot,
                                                             const FeatureSet* features) {
  std::unique_ptr<AlignQuestion> q(new AlignQuestion());
  if (Status s = q->build(spec, robot, features); !s.ok()) return s;
  return q;
}

Status AlignQuestion::build(const HordeSpec& spec, const RobotInfo* robot,
                            const FeatureSet* features) {
  const std::size_t d = spec.find_demon(kDemon);
  if (d == kNone || spec.demons[d].kind != DemonSpec::Kind::kControl)
    return Status::InvalidArgument(fmt::format("{}: no [[control]] demon \"{}\"", spec.file, kDemon));
  const DemonSpec& demon = spec.demons[d];
  n_actions_ = spec.actions.size();
  signals_.assign(spec.signals.size(), 0.0);
  demon_values_.assign(spec.demons.size(), kNaN);
  sensor_of_signal_.assign(spec.signals.size(), kNone);
  derived_.assign(spec.signals.size(), false);
  formulas_.resize(spec.signals.size());
  for (std::size_t i = 0; i < spec.signals.size(); ++i) {
    const SignalSpec& s = spec.signals[i];
    if (s.derived()) {
      derived_[i] = true;
      auto c = CompiledExpression::compile(s.formula, spec, signals_, demon_values_);
      if (!c.ok()) return c.status();
      formulas_[i] = std::move(c).value();
      continue;
    }
    if (robot == nullptr) continue;
    for (std::size_t j = 0; j < robot->sensors.size(); ++j)
      if (robot->sensors[j].name == s.sensor) sensor_of_signal_[i] = j;
    if (sensor_of_signal_[i] == kNone)
      return Status::InvalidArgument(fmt::format("{}: signal \"{}\": the {} has no sensor \"{}\"",
                                                 spec.file, s.name, robot->name, s.sensor));
  }
  auto compile = [&](const Expression& e, CompiledExpression* out) {
    auto c = CompiledExpression::compile(e, spec, signals_, demon_values_);
    if (!c.ok()) return c.status();
    *out = std::move(c).value();
    return Status::Ok();
  };
  if (Status s = compile(demon.cumulant, &cumulant_expr_); !s.ok()) return s;
  if (Status s = compile(demon.gamma, &gamma_expr_); !s.ok()) return s;
  if (Status s = compile(demon.terminal, &terminal_expr_); !s.ok()) return s;
  if (Status s = compile(demon.lambda, &lambda_expr_); !s.ok()) return s;

  const FeatureSetSpec& fs = spec.feature_sets[demon.feature_set];
  if (features != nullptr) {
    features_.emplace(*features);
  } else {
    auto set = FeatureSet::create(fs.config);
    if (!set.ok()) return set.status();
    features_.emplace(std::move(set).value());
  }
  x_ = features_->make_vector();
  x_state_ = features_->make_vector();
  x_shared_ = features_->make_vector();
  std::size_t state_size = 0, shared_size = 0;
  for (std::size_t c = 0; c < features_->num_components(); ++c) {
    shared_.push_back(c < fs.shared.size() && fs.shared[c]);
    begin_.push_back(features_->offset(c));
    end_.push_back(static_cast<FeatureIndex>(features_->offset(c) + features_->component_size(c)));
    std::size_t& size = shared_.back() ? shared_size : state_size;
    new_offset_.push_back(static_cast<FeatureIndex>(size));
    size += features_->component_size(c);
  }
  auto st = ActionStacker::create({.num_actions = n_actions_,
                                   .state_size = state_size,
                                   .state_max_active = std::min(features_->max_active(), state_size),
                                   .shared_size = shared_size,
                                   .shared_max_active =
                                       std::min(features_->max_active(), shared_size)});
  if (!st.ok()) return st.status();
  stacker_.emplace(std::move(st).value());
  phi_.assign(n_actions_, SparseView{});

  if (robot != nullptr) {
    const ActionSet& set = robot->action_sets.front();
    for (const std::string& name : spec.actions) {
      auto it = std::find(set.actions.begin(), set.actions.end(), name);
      if (it == set.actions.end())
        return Status::InvalidArgument(fmt::format("{}: action \"{}\": the {}'s {} actions are {}",
                                                   spec.file, name, robot->name, set.name,
                                                   fmt::join(set.actions, ", ")));
      robot_action_.push_back(static_cast<std::size_t>(it - set.actions.begin()));
    }
  }
  return Status::Ok();
}

Status AlignQuestion::observe(std::span<const double> sensors) {
  for (std::size_t i = 0; i < signals_.size(); ++i) {
    signals_[i] = derived_[i] ? formulas_[i].eval() : sensors[sensor_of_signal_[i]];
    if (!std::isfinite(signals_[i]))
      return Status::InvalidArgument(fmt::format("signal {} is not finite", i));
  }
  compute_at(signals_);
  cumulant_ = cumulant_expr_.eval();
  gamma_ = std::clamp(gamma_expr_.eval(), 0.0, 1.0);
  terminal_ = terminal_expr_.eval();
  lambda_ = std::clamp(lambda_expr_.eval(), 0.0, 1.0);
  if (!std::isfinite(cumulant_) || !std::isfinite(terminal_))
    return Status::InvalidArgument("the cumulant or terminal pseudo-reward is not finite");
  return Status::Ok();
}

void AlignQuestion::compute_at(std::span<const double> signals) {
  features_->compute(signals, &x_);
  stack();
}

// Splits x(s) into its per-action and shared parts and stacks phi(s, a).
void AlignQuestion::stack() {
  x_state_.clear();
  x_shared_.clear();
  const SparseView v = x_.view();
  for (std::size_t j = 0; j < v.size(); ++j) {
    const FeatureIndex i = v.indices[j];
    std::size_t c = 0;
    while (i >= end_[c]) ++c;
    SparseVector& part = shared_[c] ? x_shared_ : x_state_;
    part.push_back(i - begin_[c] + new_offset_[c], v.value(j));
  }
  stacker_->stack(x_state_.view(), x_shared_.view());
  for (std::size_t a = 0; a < n_actions_; ++a) phi_[a] = stacker_->phi(a);
}

// ---- The recording ----------------------------------------------------------

// phi(S_t, a) of every recorded state and action, in flat arrays.
class PhiTable {
 public:
  explicit PhiTable(std::size_t n_actions) : n_actions_(n_actions) { begin_.push_back(0); }
  void add(std::span<const SparseView> phi) {
    for (const SparseView& v : phi) {
      if (!v.binary() && values_.empty()) values_.assign(indices_.size(), 1.0);
      for (std::size_t k = 0; k < v.size(); ++k) {
        indices_.push_back(v.indices[k]);
        if (!values_.empty()) values_.push_back(v.value(k));
      }
      begin_.push_back(indices_.size());
    }
  }
  std::size_t states() const { return (begin_.size() - 1) / n_actions_; }
  // phi(S_t, a) for every a into out (n_actions views).
  void views(std::size_t t, std::span<SparseView> out) const {
    for (std::size_t a = 0; a < n_actions_; ++a) {
      const std::size_t b = begin_[t * n_actions_ + a], e = begin_[t * n_actions_ + a + 1];
      out[a].indices = std::span<const FeatureIndex>(indices_).subspan(b, e - b);
      out[a].values = values_.empty() ? std::span<const double>{}
                                      : std::span<const double>(values_).subspan(b, e - b);
    }
  }

 private:
  std::size_t n_actions_;
  std::vector<FeatureIndex> indices_;
  std::vector<double> values_;  // empty while every phi is binary
  std::vector<std::size_t> begin_;
};

// One batch: S_0 .. S_n of the behaviour from one start.
struct Batch {
  bool aligned_start = false;
  double start_heading = 0.0;  // degrees
  PhiTable phi;
  std::vector<double> cumulant, gamma, terminal, lambda;  // (n + 1): at S_t
  std::vector<std::size_t> action;                        // (n): A_t
  std::vector<double> b;                                  // (n): b(A_t|S_t)
  std::size_t aligned_states = 0;                         // states with gamma = 0
  explicit Batch(std::size_t n_actions) : phi(n_actions) {}
};

// One run's recording, shared by every cell of the run.
struct RunData final : SweepRunData {
  std::uint64_t seed = 0;
  std::vector<Batch> batches;
  std::optional<FeatureSet> features;  // as the recording left it (its IHT)
  double min_b = 1.0;                  // the smallest b(A_t|S_t) recorded
  std::size_t steps() const {
    std::size_t n = 0;
    for (const Batch& b : batches) n += b.action.size();
    return n;
  }
};

RobotOptions kobuki_options(std::uint64_t seed) {
  // The pen's centre, 1.355 m from the station: facing it (heading 0) the
  // front receiver is inside its centre region (docs/robots/kobuki.md).
  return {.seed = seed,
          .time_step = 0.1,
          .action_set = "drive",
          .settings = {{"camera", "off"}, {"start_x", "0"}, {"start_y", "0"}}};
}

// Puts the robot at `heading` (degrees) and reads S_0.
Status start_at(Robot& robot, double heading, std::uint64_t seed, AlignQuestion& q,
             std::vector<double>& sensors) {
  if (Status s = robot.set("start_heading", fmt::format("{:.6f}", heading)); !s.ok()) return s;
  robot.reset(seed);
  robot.observe(sensors);
  return q.observe(sensors);
}

Status step(Robot& robot, std::size_t a, AlignQuestion& q, std::vector<double>& sensors) {
  robot.step(q.robot_action(a));
  robot.observe(sensors);
  return q.observe(sensors);
}

Status record_batch(Robot& robot, AlignQuestion& q, std::uint64_t seed, bool aligned, Batch* out) {
  Uniform u(mix(seed, 1));
  const double jitter = aligned ? kAlignedJitter : kOppositeJitter;
  out->aligned_start = aligned;
  out->start_heading = (aligned ? 0.0 : 180.0) + jitter * (2.0 * u() - 1.0);
  std::vector<double> sensors(robot.info().sensors.size());
  if (Status s = start_at(robot, out->start_heading, seed, q, sensors); !s.ok()) return s;
  auto record_state = [&] {
    out->phi.add(q.phi());
    out->cumulant.push_back(q.cumulant());
    out->gamma.push_back(q.gamma());
    out->terminal.push_back(q.terminal());
    out->lambda.push_back(q.lambda());
    if (q.gamma() == 0.0) ++out->aligned_states;
  };
  record_state();
  int previous = -1;
  for (std::size_t t = 0; t < kBatchSteps; ++t) {
    const std::size_t a = behaviour_action(previous, q.n_actions(), u);
    out->action.push_back(a);
    out->b.push_back(behaviour_probability(previous, a, q.n_actions()));
    previous = static_cast<int>(a);
    if (Status s = step(robot, a, q, sensors); !s.ok()) return s;
    record_state();
  }
  return Status::Ok();
}

// A run's batches: half start aligned, half roughly opposite, alternating,
// the first one's kind set by the run's seed; each batch has its own robot
// seed (gyro bias, slide direction, noise).
Result<std::shared_ptr<const SweepRunData>> prepare(std::uint64_t seed, bool quick) {
  const Result<HordeSpec>& spec = align_spec();
  if (!spec.ok()) return spec.status();
  auto robot = make_robot("kobuki", kobuki_options(seed));
  if (!robot.ok()) return robot.status();
  auto q = AlignQuestion::create(spec.value(), &robot.value()->info(), nullptr);
  if (!q.ok()) return q.status();
  auto data = std::make_shared<RunData>();
  data->seed = seed;
  const std::size_t n = quick ? kQuickBatches : kBatchesPerRun;
  for (std::size_t k = 0; k < n; ++k) {
    Batch batch(q.value()->n_actions());
    const bool aligned = (k + seed) % 2 == 0;
    if (Status s = record_batch(*robot.value(), *q.value(), mix(seed, 100 + k), aligned, &batch);
        !s.ok())
      return s;
    for (double b : batch.b) data->min_b = std::min(data->min_b, b);
    data->batches.push_back(std::move(batch));
  }
  data->features.emplace(q.value()->features());
  return std::shared_ptr<const SweepRunData>(std::move(data));
}

// ---- Learning and testing ---------------------------------------------------

// The action values of figure 7.2 at the end of learning.
struct ActionValueCurve {
  std::vector<double> orientation;     // (kCurvePoints)
  std::vector<std::vector<double>> q;  // (n_actions x kCurvePoints)
};

// The evaluation points within `steps` recorded steps: the thesis' four, or
// only the last step in quick mode.
std::vector<std::size_t> evaluation_points(std::size_t steps, bool quick) {
  if (quick) return {steps};
  std::vector<std::size_t> points;
  for (std::size_t p : kEvaluationPoints)
    if (p <= steps) points.push_back(p);
  if (points.empty() || points.back() != steps) points.push_back(steps);
  return points;
}

std::uint64_t test_seed(std::uint64_t run_seed, std::size_t point, std::size_t start) {
  return mix(run_seed ^ 0x7E57ULL, point * kStartHeadings.size() + start);
}

// One test: the greedy policy of `learner` on the robot from `heading` for up
// to kTestSteps steps, learning off. NaN when the action values are not
// finite (the learner diverged).
Result<double> greedy_return(Robot& robot, AlignQuestion& q, const ControlLearner<double>& learner,
                             double heading, std::uint64_t seed) {
  std::vector<double> sensors(robot.info().sensors.size());
  if (Status s = start_at(robot, heading, seed, q, sensors); !s.ok()) return s;
  std::vector<double> values(q.n_actions());
  ForwardReturn g;
  for (std::size_t k = 0; k < kTestSteps && g.open(); ++k) {
    learner.action_values(q.phi(), values);
    for (double v : values)
      if (!std::isfinite(v)) return kNaN;
    if (Status s = step(robot, learner.greedy_action(q.phi()), q, sensors); !s.ok()) return s;
    g.add(q.cumulant(), q.terminal(), q.gamma());
  }
  return g.g;
}

// The learner a cell names, with the task's Greedy-ABQ bounds: psi0 = 1 for
// a greedy target (max(pi, b) = 1 at the greedy action) and psi_max = 1 /
// min b, the smallest max(pi, b) being a non-greedy action's b.
LearnerSpec cell_learner(const SweepCell& cell, const RunData& data) {
  LearnerSpec spec = to_learner_spec(cell);
  spec.params.psi0 = 1.0;
  spec.params.psi_max = 1.0 / data.min_b;
  return spec;
}

Result<std::vector<SweepRow>> learn_and_test(const SweepCell& cell, const RunData& data, bool quick,
                                             ActionValueCurve* curve) {
  const Result<HordeSpec>& spec = align_spec();
  if (!spec.ok()) return spec.status();
  auto robot = make_robot("kobuki", kobuki_options(data.seed));
  if (!robot.ok()) return robot.status();
  auto made = AlignQuestion::create(spec.value(), &robot.value()->info(), &*data.features);
  if (!made.ok()) return made.status();
  AlignQuestion& q = *made.value();
  auto l = make_control_learner<double>(cell_learner(cell, data), q.n_features(), q.n_actions());
  if (!l.ok()) return l.status();
  ControlLearner<double>& learner = *l.value();
  // The cell's lambda (Greedy-GQ's trace parameter); without one, the horde
  // file's lambda(S_t).
  const double cell_lambda = cell.param("lambda");

  const std::vector<std::size_t> points = evaluation_points(data.steps(), quick);
  std::vector<SweepRow> rows;
  std::vector<SparseView> phi_t(q.n_actions()), phi_tp1(q.n_actions());
  std::size_t learned = 0, next = 0;
  auto test = [&]() -> Status {
    SweepRow row{.x = static_cast<double>(learned), .metrics = {0.0}};
    for (std::size_t i = 0; i < kStartHeadings.size(); ++i) {
      auto g = greedy_return(*robot.value(), q, learner, kStartHeadings[i],
                             test_seed(data.seed, next, i));
      if (!g.ok()) return g.status();
      row.metrics.push_back(g.value());
      row.metrics[0] += g.value() / static_cast<double>(kStartHeadings.size());
    }
    rows.push_back(std::move(row));
    ++next;
    return Status::Ok();
  };
  for (const Batch& batch : data.batches) {
    // Each batch is an episode of its own: traces start afresh.
    learner.reset_traces();
    for (std::size_t t = 0; t < batch.action.size(); ++t) {
      batch.phi.views(t, phi_t);
      batch.phi.views(t + 1, phi_tp1);
      const ActionTransition tr{.phi_t = phi_t,
                                .a_t = batch.action[t],
                                .b_t = batch.b[t],
                                .phi_tp1 = phi_tp1,
                                .gamma_t = t == 0 ? 0.0 : batch.gamma[t],
                                .gamma_tp1 = batch.gamma[t + 1],
                                .lambda = std::isnan(cell_lambda) ? batch.lambda[t] : cell_lambda};
      learner.update(tr, batch.cumulant[t + 1], batch.terminal[t + 1]);
      ++learned;
      if (next < points.size() && learned == points[next])
        if (Status s = test(); !s.ok()) return s;
    }
  }
  if (curve != nullptr) {
    const std::size_t o = spec.value().find_signal("orientation");
    if (o == kNone) return Status::InvalidArgument("the horde file has no signal \"orientation\"");
    std::vector<double> signals(q.n_signals(), 0.0), values(q.n_actions());
    curve->orientation.clear();
    curve->q.assign(q.n_actions(), std::vector<double>{});
    for (std::size_t k = 0; k < kCurvePoints; ++k) {
      signals[o] = -1.0 + 2.0 * static_cast<double>(k) / static_cast<double>(kCurvePoints - 1);
      q.compute_at(signals);
      learner.action_values(q.phi(), values);
      curve->orientation.push_back(signals[o]);
      for (std::size_t a = 0; a < q.n_actions(); ++a) curve->q[a].push_back(values[a]);
    }
  }
  return rows;
}

// ---- Pieces the unit tests check ---------------------------------------------

// The horde file's orientation at a gyro heading (rad).
Result<double> orientation_of_heading(double heading) {
  const Result<HordeSpec>& spec = align_spec();
  if (!spec.ok()) return spec.status();
  const HordeSpec& s = spec.value();
  const std::size_t h = s.find_signal("heading"), o = s.find_signal("orientation");
  if (h == kNone || o == kNone) return Status::NotFound("no heading or orientation signal");
  std::vector<double> signals(s.signals.size(), 0.0), demons(s.demons.size(), kNaN);
  auto c = CompiledExpression::compile(s.signals[o].formula, s, signals, demons);
  if (!c.ok()) return c.status();
  signals[h] = heading;
  return c.value().eval();
}

// phi(s, a) of the demon's feature set at an orientation, one index list per
// action, from a fresh feature set; and the length of phi.
Result<std::pair<std::vector<std::vector<FeatureIndex>>, std::size_t>> phi_of_orientation(
    std::span<const double> orientations) {
  const Result<HordeSpec>& spec = align_spec();
  if (!spec.ok()) return spec.status();
  auto q = AlignQuestion::create(spec.value(), nullptr, nullptr);
  if (!q.ok()) return q.status();
  const std::size_t o = spec.value().find_signal("orientation");
  std::vector<double> signals(q.value()->n_signals(), 0.0);
  std::vector<std::vector<FeatureIndex>> out;
  for (double v : orientations) {
    signals[o] = v;
    q.value()->compute_at(signals);
    for (const SparseView& p : q.value()->phi()) out.emplace_back(p.indices.begin(), p.indices.end());
  }
  return std::make_pair(std::move(out), q.value()->n_features());
}

// The returns from start `start` (an index into kStartHeadings) of the
// thesis' optimal policy ("when the orientation of the robot is in range
// [0, 1], it should turn right ... and turn left otherwise", 7.4), or of the
// behaviour (random = true), `repeats` episodes of up to kTestSteps steps.
Result<std::vector<double>> baseline_returns_from(bool random, std::size_t start,
                                                  std::uint64_t seed, std::size_t repeats) {
  const Result<HordeSpec>& spec = align_spec();
  if (!spec.ok()) return spec.status();
  const HordeSpec& s = spec.value();
  const std::size_t o = s.find_signal("orientation");
  const std::size_t left = s.find_action("turn_left"), right = s.find_action("turn_right");
  if (o == kNone || left == kNone || right == kNone)
    return Status::NotFound("the horde file needs the orientation signal and both turns");
  auto robot = make_robot("kobuki", kobuki_options(seed));
  if (!robot.ok()) return robot.status();
  auto made = AlignQuestion::create(s, &robot.value()->info(), nullptr);
  if (!made.ok()) return made.status();
  AlignQuestion& q = *made.value();
  std::vector<double> sensors(robot.value()->info().sensors.size());
  std::vector<double> returns;
  for (std::size_t r = 0; r < repeats; ++r) {
    const std::uint64_t episode = mix(seed ^ 0xBA5EULL, start * repeats + r);
    Uniform u(episode);
    if (Status st = start_at(*robot.value(), kStartHeadings[start], episode, q, sensors); !st.ok())
      return st;
    ForwardReturn g;
    int previous = -1;
    for (std::size_t k = 0; k < kTestSteps && g.open(); ++k) {
      const std::size_t a = random ? behaviour_action(previous, q.n_actions(), u)
                                   : (q.signal(o) > 0.0 ? right : left);
      previous = static_cast<int>(a);
      if (Status st = step(*robot.value(), a, q, sensors); !st.ok()) return st;
      g.add(q.cumulant(), q.terminal(), q.gamma());
    }
    returns.push_back(g.g);
  }
  return returns;
}

// The same from every start, start-major.
Result<std::vector<double>> baseline_returns(bool random, std::uint64_t seed, std::size_t repeats) {
  std::vector<double> all;
  for (std::size_t i = 0; i < kStartHeadings.size(); ++i) {
    auto r = baseline_returns_from(random, i, seed, repeats);
    if (!r.ok()) return r.status();
    all.insert(all.end(), r.value().begin(), r.value().end());
  }
  return all;
}

}  // namespace time_to_align

namespace {
namespace tta = time_to_align;

// "return_from_90", "return_from_m150": the metric of each start.
std::vector<std::string> metric_names() {
  std::vector<std::string> m = {"return"};
  for (double h : tta::kStartHeadings)
    m.push_back(fmt::format("return_from_{}{}", h < 0 ? "m" : "", std::abs(h)));
  return m;
}

}  // namespace

SweepTask time_to_align_task() {
  SweepTask task;
  task.name = std::string(tta::kName);
  task.description =
      "Kobuki turns to face its dock: greedy-policy return from 4 starts after offline learning "
      "(Rafiee 2018, ch. 7)";
  task.x_name = "step";
  task.metrics = metric_names();
  task.lower_is_better = false;
  task.prepare = [](std::size_t, std::uint64_t seed, bool quick) {
    return tta::prepare(seed, quick);
  };
  task.evaluate = [](const SweepCell& cell, const SweepRunData& data,
                     bool quick) -> Result<std::vector<SweepRow>> {
    const auto* run = dynamic_cast<const tta::RunData*>(&data);
    if (run == nullptr) return Status::InvalidArgument("thesis-time-to-align: foreign run data");
    return tta::learn_and_test(cell, *run, quick, nullptr);
  };
  return task;
}

}  // namespace horde::experiments


// ---- The experiment -------------------------------------------------------------

namespace horde::experiments {
namespace {

using Clock = std::chrono::steady_clock;

// What one cell of the sweep produced, kept for the report.
struct CellOutput {
  std::vector<SweepRow> rows;
  tta::ActionValueCurve curve;
};

// The cells' outputs and the runs' recordings, gathered from the sweep's
// threads: the sweep writes only the metrics, figure 7.2 needs the weights.
class Collector {
 public:
  void keep(std::uint64_t seed, std::shared_ptr<const SweepRunData> data) {
    std::lock_guard<std::mutex> lock(mu_);
    data_[seed] = std::move(data);
  }
  void put(const std::string& id, CellOutput out) {
    std::lock_guard<std::mutex> lock(mu_);
    cells_[id] = std::move(out);
  }
  std::shared_ptr<const SweepRunData> data(std::uint64_t seed) const {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = data_.find(seed);
    return it == data_.end() ? nullptr : it->second;
  }
  const CellOutput* cell(const std::string& id) const {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = cells_.find(id);
    return it == cells_.end() ? nullptr : &it->second;
  }

 private:
  mutable std::mutex mu_;
  std::map<std::uint64_t, std::shared_ptr<const SweepRunData>> data_;
  std::map<std::string, CellOutput> cells_;
};

Result<CellOutput> run_cell(const SweepCell& cell, const SweepRunData& data, bool quick) {
  const auto* run = dynamic_cast<const tta::RunData*>(&data);
  if (run == nullptr) return Status::InvalidArgument("thesis-time-to-align: foreign run data");
  CellOutput out;
  auto rows = tta::learn_and_test(cell, *run, quick, &out.curve);
  if (!rows.ok()) return rows.status();
  out.rows = std::move(rows).value();
  return out;
}

// Runs the sweep with a task that also keeps every cell's output, then
// computes the cells the sweep found on disk (an earlier, interrupted run of
// the experiment), so that every cell has its output.
Result<SweepResult> run_cells(const SweepSpec& spec, const ExperimentOptions& options,
                              std::size_t runs, Collector* collector) {
  SweepTask task = time_to_align_task();
  task.prepare = [collector](std::size_t, std::uint64_t seed,
                             bool quick) -> Result<std::shared_ptr<const SweepRunData>> {
    auto data = tta::prepare(seed, quick);
    if (data.ok()) collector->keep(seed, data.value());
    return data;
  };
  task.evaluate = [collector](const SweepCell& cell, const SweepRunData& data,
                              bool quick) -> Result<std::vector<SweepRow>> {
    auto out = run_cell(cell, data, quick);
    if (!out.ok()) return out.status();
    std::vector<SweepRow> rows = out.value().rows;
    collector->put(cell.id(), std::move(out).value());
    return rows;
  };
  const SweepOptions so{.out_dir = (std::filesystem::path(options.out_dir) / "sweep").string(),
                        .threads = worker_threads(options),
                        .quick = options.quick,
                        .max_runs = runs,
                        .progress = options.progress,
                        .plots = options.plots};
  auto result = run_sweep(spec, task, so);
  if (!result.ok()) return result.status();
  for (const SweepCell& cell : spec.cells()) {
    if (cell.run >= runs || collector->cell(cell.id()) != nullptr) continue;
    std::shared_ptr<const SweepRunData> data = collector->data(cell.seed);
    if (data == nullptr) {
      auto d = tta::prepare(cell.seed, options.quick);
      if (!d.ok()) return d.status();
      data = d.value();
      collector->keep(cell.seed, data);
    }
    auto out = run_cell(cell, *data, options.quick);
    if (!out.ok()) return out.status();
    collector->put(cell.id(), std::move(out).value());
  }
  return result;
}

// The baselines' returns per start: [start][episode].
struct Baselines {
  std::vector<std::vector<double>> random, optimal;
  double mean(bool of_random) const {
    std::vector<double> all;
    for (const auto& v : of_random ? random : optimal) all.insert(all.end(), v.begin(), v.end());
    return experiments::mean(all);
  }
  // The mean return of the optimal policy from start i.
  double optimal_from(std::size_t i) const { return experiments::mean(optimal[i]); }
};

Result<Baselines> run_baselines(const ExperimentOptions& options) {
  const std::size_t n = tta::kStartHeadings.size();
  const std::size_t repeats = options.quick ? tta::kQuickRandomRepeats : tta::kRandomRepeats;
  Baselines b;
  b.random.assign(n, std::vector<double>{});
  b.optimal.assign(n, std::vector<double>{});
  Status s = parallel_for(2 * n, worker_threads(options), [&](std::size_t k) -> Status {
    const bool random = k < n;
    const std::size_t start = k % n;
    // The optimal policy barely depends on the noise: a few episodes do.
    auto r = tta::baseline_returns_from(random, start, options.seed,
                                        random ? repeats : tta::kQuickRandomRepeats);
    if (!r.ok()) return r.status();
    (random ? b.random : b.optimal)[start] = std::move(r).value();
    return Status::Ok();
  });
  if (!s.ok()) return s;
  return b;
}

std::string learner_title(std::string_view learner) {
  if (learner == "q") return "Q-learning";
  if (learner == "greedy-gq") return "Greedy-GQ(lambda)";
  if (learner == "greedy-abq") return "Greedy-ABQ(zeta)";
  return std::string(learner);
}

// One learner's results over the runs: rows[run][point].
struct LearnerResult {
  std::string learner;
  std::string setting;
  std::vector<const CellOutput*> runs;
  std::size_t points() const { return runs.empty() ? 0 : runs.front()->rows.size(); }
  std::vector<double> at(std::size_t p, std::size_t metric = 0) const {
    std::vector<double> v;
    for (const CellOutput* c : runs) v.push_back(c->rows[p].metrics[metric]);
    return v;
  }
};

double stddev(std::span<const double> v) {
  return standard_error(v) * std::sqrt(static_cast<double>(v.size()));
}

// The fraction of a learner's tests at its last point that turned the short
// way: a return no more than 10 steps short of the optimal policy's from the
// same start (the long way round takes 19 to 50 steps more from these starts).
double short_way_fraction(const LearnerResult& r, const Baselines& b) {
  const std::size_t last = r.points() - 1;
  double n = 0.0, good = 0.0;
  for (std::size_t i = 0; i < tta::kStartHeadings.size(); ++i)
    for (double g : r.at(last, i + 1)) {
      n += 1.0;
      if (g >= b.optimal_from(i) - 10.0) good += 1.0;
    }
  return n > 0.0 ? good / n : tta::kNaN;
}

// Greedy-GQ's second step size: its selected setting with eta replaced by
// each of these, on every run (the thesis' eta = 4 is the grid's largest;
// eta = 0 leaves h at 0, which makes Greedy-GQ(0) Q-learning exactly).
constexpr std::array<double, 5> kEtaStudy = {0.0, 0.0625, 0.25, 1.0, 4.0};

double q_max(const tta::ActionValueCurve& c) {
  double m = -std::numeric_limits<double>::infinity();
  for (const auto& q : c.q)
    for (double v : q) m = std::max(m, v);
  return m;
}

// Rows eta, run, return (at the last point), q_max: one per eta and run.
Result<Table> run_eta_study(const SweepSpec& spec, std::size_t runs, const Collector& collector,
                            const ExperimentOptions& options) {
  std::vector<SweepCell> cells;
  for (const SweepCell& c : spec.cells())
    if (c.learner == "greedy-gq" && c.run < runs) cells.push_back(c);
  const std::size_t n = kEtaStudy.size() * cells.size();
  std::vector<double> returns(n, tta::kNaN), maxima(n, tta::kNaN);
  Status s = parallel_for(n, worker_threads(options), [&](std::size_t k) -> Status {
    SweepCell cell = cells[k % cells.size()];
    const double eta = kEtaStudy[k / cells.size()];
    bool found = false;
    for (auto& [name, value] : cell.params) {
      if (name != "eta") continue;
      value = eta;
      found = true;
    }
    if (!found) cell.params.emplace_back("eta", eta);
    std::shared_ptr<const SweepRunData> data = collector.data(cell.seed);
    if (data == nullptr) return Status::NotFound("eta study: no recording of run " +
                                                 std::to_string(cell.run));
    auto out = run_cell(cell, *data, options.quick);
    if (!out.ok()) return out.status();
    returns[k] = out.value().rows.back().metrics[0];
    maxima[k] = q_max(out.value().curve);
    return Status::Ok();
  });
  if (!s.ok()) return s;
  Table t({"eta", "run", "return", "q_max"});
  for (std::size_t k = 0; k < n; ++k)
    t.add({kEtaStudy[k / cells.size()], static_cast<std::int64_t>(cells[k % cells.size()].run),
           returns[k], maxima[k]});
  return t;
}

// The learners whose number `prefix + learner`, times `sign`, is within
// `tolerance` of the best: "Q-learning" or "Q-learning and Greedy-ABQ(zeta)
// (within 0.5)".
std::string leaders(const std::vector<LearnerResult>& results, const ExperimentResult& numbers,
                    const std::string& prefix, double sign, double tolerance) {
  double best = -std::numeric_limits<double>::infinity();
  for (const LearnerResult& r : results) best = std::max(best, sign * numbers.number(prefix + r.learner));
  std::vector<std::string> names;
  for (const LearnerResult& r : results)
    if (sign * numbers.number(prefix + r.learner) >= best - tolerance)
      names.push_back(learner_title(r.learner));
  if (names.size() == 1) return names.front();
  return fmt::format("{} (within {})", fmt::join(names, " and "), tolerance);
}

}  // namespace

Result<ExperimentResult> run_thesis_time_to_align(const ExperimentOptions& options) {
  const auto t0 = Clock::now();
  auto loaded = shipped_sweep(tta::kSweepFile);
  if (!loaded.ok()) return loaded.status();
  SweepSpec spec = std::move(loaded).value();
  spec.seed = options.seed;
  for (const SweepLearner& l : spec.learners)
    for (const auto& [name, values] : l.grid)
      if (values.size() != 1)
        return Status::InvalidArgument(fmt::format(
            "{}: the experiment runs one setting per learner ({} has {} values of {}); run a grid "
            "with `horde sweep`",
            tta::kSweepFile, l.algorithm, values.size(), name));
  const std::size_t runs = options.quick ? std::min<std::size_t>(2, spec.runs) : spec.runs;
  const Result<HordeSpec>& horde_spec = tta::align_spec();
  if (!horde_spec.ok()) return horde_spec.status();
  const std::vector<std::string>& actions = horde_spec.value().actions;

  progress(options, tta::kName,
           fmt::format("{} runs of {} batches x {} steps, {} learners", runs,
                       options.quick ? tta::kQuickBatches : tta::kBatchesPerRun, tta::kBatchSteps,
                       spec.learners.size()));
  Collector collector;
  auto sweep = run_cells(spec, options, runs, &collector);
  if (!sweep.ok()) return sweep.status();
  const double sweep_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  progress(options, tta::kName, "baselines: the behaviour and the optimal policy from the starts");
  auto baselines = run_baselines(options);
  if (!baselines.ok()) return baselines.status();
  const Baselines& base = baselines.value();

  // Each learner's cells, run by run.
  std::vector<LearnerResult> results;
  for (const SweepLearner& l : spec.learners) results.push_back({.learner = l.algorithm});
  for (const SweepCell& cell : spec.cells()) {
    if (cell.run >= runs) continue;
    for (LearnerResult& r : results)
      if (r.learner == cell.learner) {
        r.setting = cell.setting();
        r.runs.push_back(collector.cell(cell.id()));
      }
  }

  auto report_r = Report::create(options.out_dir, "Time to align: Q-learning, Greedy-GQ and "
                                                   "Greedy-ABQ on the Kobuki");
  if (!report_r.ok()) return report_r.status();
  Report& report = report_r.value();
  ExperimentResult result;

  // returns.csv: every test; returns_mean.csv: over runs; reference.csv: the baselines.
  std::vector<std::string> cols = {"learner", "run", "step"};
  for (const std::string& m : metric_names()) cols.push_back(m);
  Table returns(cols);
  Table means({"learner", "step", "return", "stderr", "stddev", "min", "max"});
  Table reference({"policy", "step", "return"});
  Table summary({"learner", "setting", "step", "mean return", "stderr", "sd over runs"});
  std::vector<double> steps;
  for (const LearnerResult& r : results) {
    for (std::size_t run = 0; run < r.runs.size(); ++run)
      for (const SweepRow& row : r.runs[run]->rows) {
        std::vector<Table::Cell> cells = {r.learner, static_cast<std::int64_t>(run),
                                          static_cast<std::int64_t>(row.x)};
        for (double m : row.metrics) cells.emplace_back(m);
        returns.add(std::move(cells));
      }
    for (std::size_t p = 0; p < r.points(); ++p) {
      const std::vector<double> v = r.at(p);
      const double step = r.runs.front()->rows[p].x;
      const double m = mean(v), se = standard_error(v), sd = stddev(v);
      means.add({r.learner, static_cast<std::int64_t>(step), m, se, sd,
                 *std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end())});
      summary.add({learner_title(r.learner), r.setting, static_cast<std::int64_t>(step), m, se, sd});
      result.set(fmt::format("return_{}_{}", static_cast<std::int64_t>(step), r.learner), m);
      result.set(fmt::format("stddev_{}_{}", static_cast<std::int64_t>(step), r.learner), sd);
      if (p + 1 == r.points()) {
        result.set("return_final_" + r.learner, m);
        result.set("stddev_final_" + r.learner, sd);
        result.set("short_way_final_" + r.learner, short_way_fraction(r, base));
      }
      if (&r == &results.front()) steps.push_back(step);
    }
  }
  const double random_return = base.mean(true), optimal_return = base.mean(false);
  result.set("return_random", random_return);
  result.set("return_optimal", optimal_return);
  for (double step : steps) {
    reference.add({std::string("random behaviour"), static_cast<std::int64_t>(step), random_return});
    reference.add({std::string("optimal policy"), static_cast<std::int64_t>(step), optimal_return});
  }
  Table baseline_table({"policy", "start_heading", "episode", "return"});
  for (std::size_t i = 0; i < tta::kStartHeadings.size(); ++i) {
    for (std::size_t e = 0; e < base.random[i].size(); ++e)
      baseline_table.add({std::string("random"), tta::kStartHeadings[i],
                          static_cast<std::int64_t>(e), base.random[i][e]});
    for (std::size_t e = 0; e < base.optimal[i].size(); ++e)
      baseline_table.add({std::string("optimal"), tta::kStartHeadings[i],
                          static_cast<std::int64_t>(e), base.optimal[i][e]});
  }

  // Figure 7.2: q(o, a) after the last step, per run and averaged over runs.
  std::vector<std::string> qcols = {"learner", "orientation"};
  for (const std::string& a : actions) qcols.push_back(a);
  Table curves(qcols);
  std::vector<std::string> qrun_cols = {"learner", "run", "orientation"};
  for (const std::string& a : actions) qrun_cols.push_back(a);
  Table curves_runs(qrun_cols);
  for (const LearnerResult& r : results) {
    const tta::ActionValueCurve& first = r.runs.front()->curve;
    double largest = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < first.orientation.size(); ++k) {
      std::vector<Table::Cell> row = {r.learner, first.orientation[k]};
      for (std::size_t a = 0; a < actions.size(); ++a) {
        std::vector<double> v;
        for (std::size_t run = 0; run < r.runs.size(); ++run) v.push_back(r.runs[run]->curve.q[a][k]);
        row.emplace_back(mean(v));
        largest = std::max(largest, mean(v));
      }
      curves.add(std::move(row));
      for (std::size_t run = 0; run < r.runs.size(); ++run) {
        std::vector<Table::Cell> rr = {r.learner, static_cast<std::int64_t>(run), first.orientation[k]};
        for (std::size_t a = 0; a < actions.size(); ++a) rr.emplace_back(r.runs[run]->curve.q[a][k]);
        curves_runs.add(std::move(rr));
      }
    }
    // Every return is at most 0, so a positive action value is learned wrong.
    result.set("q_max_final_" + r.learner, largest);
  }
  for (const auto& [name, table] : {std::pair<const char*, const Table*>{"returns.csv", &returns},
                                    {"returns_mean.csv", &means},
                                    {"reference.csv", &reference},
                                    {"baselines.csv", &baseline_table},
                                    {"action_values.csv", &curves},
                                    {"action_values_runs.csv", &curves_runs}})
    if (Status s = report.write_csv(name, *table); !s.ok()) return s;

  // The recordings: how often the behaviour saw the station.
  double aligned_states = 0.0, states = 0.0;
  for (std::size_t run = 0; run < runs; ++run) {
    auto data = collector.data(spec.seed + run);
    const auto* d = data ? dynamic_cast<const tta::RunData*>(data.get()) : nullptr;
    if (d == nullptr) continue;
    for (const tta::Batch& b : d->batches) {
      aligned_states += static_cast<double>(b.aligned_states);
      states += static_cast<double>(b.gamma.size());
    }
  }
  result.set("behaviour_aligned_fraction", states > 0 ? aligned_states / states : tta::kNaN);

  // ---- Findings, ours beside the thesis'.
  std::string rank_text, faster_text, short_text;
  for (const LearnerResult& r : results) {
    const double m = result.number("return_final_" + r.learner);
    const double sd = result.number("stddev_final_" + r.learner);
    rank_text += fmt::format("{}{} {:.1f} (sd {:.1f})", rank_text.empty() ? "" : ", ",
                             learner_title(r.learner), m, sd);
    short_text += fmt::format("{}{} {:.0f}%", short_text.empty() ? "" : ", ",
                              learner_title(r.learner),
                              100.0 * result.number("short_way_final_" + r.learner));
    // The first evaluation point whose mean is within 5 steps of optimal.
    std::string first = "never";
    for (std::size_t p = 0; p < r.points(); ++p)
      if (mean(r.at(p)) >= optimal_return - 5.0) {
        first = fmt::format("{} steps", r.runs.front()->rows[p].x);
        break;
      }
    faster_text += fmt::format("{}{}: {}", faster_text.empty() ? "" : "; ",
                               learner_title(r.learner), first);
  }
  const std::string final_step =
      steps.empty() ? std::string("?") : fmt::format("{}", static_cast<std::int64_t>(steps.back()));

  report.heading("What the thesis did");
  report.text(
      "Rafiee (2018, MSc thesis, chapter 7) and Rafiee, Ghiassian, White & Sutton (2019, AAMAS, "
      "section 6): a Kobuki learns to \"align with the charging station as fast as possible\" by "
      "turning left and right in place. One GVF: the target policy is greedy in the action "
      "values over {turn left, turn right}; \"the continuation function returns 0 whenever the "
      "Kobuki is aligned with the charging station, otherwise, it returns 1\"; \"the cumulant "
      "function always returns -1\" (7.2). Features: the gyro's orientation, \"a real value "
      "between -1 and 1 that wraps around 1\", fed to \"a wrap tile-coder with 16 tilings each "
      "with 4 tiles\" with a hash table of 4096 (7.3). The behaviour \"selected between turning "
      "left and right randomly at each time step with a 90 percent bias toward repeating the "
      "previous action\", at 0.1 s per step. 80 batches of 1,000 steps were recorded, \"for half "
      "of the batches, the Kobuki started from the orientation at which it was aligned ... and "
      "for the other half, it started from roughly the opposite orientation\"; 4 runs of 20 "
      "batches (20,000 steps) were learned from offline by Q-learning, Greedy-GQ(lambda) and "
      "Greedy-ABQ(zeta) over a grid (alpha = 0.1 x 2^x / 16 for x = -4..1; lambda, zeta in {0, "
      "0.5, 0.9}; eta in {0.0625, 0.25, 1, 4}). One setting per learner was picked by eye from "
      "action-value plots (figure 7.2): Q-learning alpha = 0.05; Greedy-GQ alpha = 0.05, "
      "alpha_w = 4 x 0.05, lambda = 0.5; Greedy-ABQ alpha = 0.0125, zeta = 0.5 (each / 16). "
      "Each greedy policy was tested on the robot after 1,000, 5,000, 10,000 and 20,000 steps "
      "from 4 starting orientations (figure 7.3) for 250 steps; \"for an optimal policy, the "
      "average return from the 4 different starting orientations should be around -30\" (7.4). "
      "Finding (figure 7.4 / AAMAS figure 13): \"all of the algorithms learned to turn in the "
      "direction that would achieve the goal fastest within 20,000 time steps. Greedy-GQ(lambda) "
      "outperformed the other algorithms in the mean\" (AAMAS: \"and learned the optimal policy "
      "faster\").");

  report.heading("What we did");
  report.text(fmt::format(
      "The simulated Kobuki (docs/robots/kobuki.md), camera off, starts at the pen's centre, "
      "1.355 m from the station; facing it (heading 0) its front receiver sees the station's "
      "centre region. The question and features are the control demon `align` of "
      "`examples/experiments/thesis_time_to_align.toml` (quoted below): orientation = heading / "
      "pi, in (-1, 1], 0 facing the station, turning left increases it (the gyro is zeroed at each "
      "reset, as the thesis offset each batch's readings by the aligned reading); gamma = "
      "`dock_centre == 0` (aligned: the front IR receiver sees the station); cumulant -1; 16 wrap "
      "tilings of 4 tiles over the orientation in a 4,096-entry IHT, copied per action: 8,192 "
      "features, 16 active. The robot's gyro drifts (2-4 degrees a minute) and it slides "
      "sideways about 2 cm per revolution, the two non-stationarities the thesis reports; each "
      "batch resets the pose and re-zeroes the gyro, as the thesis readjusted the robot by hand. "
      "Per run, {} batches of {} steps of the behaviour (90% repeat), alternating between an "
      "aligned start (heading 0 +- {} degrees) and a roughly opposite one (180 +- {} degrees); "
      "traces are reset at each batch. Run r uses seed {} + r (its batches, gyro biases, slide "
      "directions and noise). The learners are the thesis' selected settings "
      "(`examples/sweeps/thesis-time-to-align.toml`), run as a sweep into `sweep/`. Greedy-ABQ's "
      "psi0 = 1 and psi_max = 1 / min b = 10 (a greedy target; docs/learners.md). At each "
      "evaluation point the greedy policy is run on a fresh simulated Kobuki, learning off, from "
      "headings {} degrees, for up to {} steps; the return is the number of steps to alignment, "
      "negated (-{} if it never aligns). The same test seeds serve every learner of a run. The "
      "baselines: the behaviour policy itself ({} episodes per start) and the thesis' optimal "
      "policy (turn right when the orientation is in (0, 1], left otherwise). The behaviour saw "
      "the station in {:.1f}% of the recorded states.{}",
      options.quick ? tta::kQuickBatches : tta::kBatchesPerRun, tta::kBatchSteps,
      tta::kAlignedJitter, tta::kOppositeJitter, spec.seed,
      fmt::join(tta::kStartHeadings, ", "), tta::kTestSteps, tta::kTestSteps,
      options.quick ? tta::kQuickRandomRepeats : tta::kRandomRepeats,
      100.0 * result.number("behaviour_aligned_fraction"),
      options.quick ? fmt::format(" **Quick mode**: {} runs of {} batches, tested once, at the end; "
                                  "the random baseline from {} episodes per start.",
                                  runs, tta::kQuickBatches, tta::kQuickRandomRepeats)
                    : std::string()));

  report.heading("Figure 7.4: return of the greedy policy against the evaluation point");
  {
    PlotSpec p{.file = "figure-7-4.png",
               .title = "Time to align: mean return over runs",
               .xlabel = "evaluation point (steps of behaviour data)",
               .ylabel = "return (steps to alignment, negated)",
               .caption = "Mean over runs of the mean return from the 4 starts, with the "
                          "standard error over runs; dashed: the random behaviour and the "
                          "optimal policy (returns_mean.csv, reference.csv)."};
    for (const LearnerResult& r : results)
      p.series.push_back({.csv = "returns_mean.csv", .x = "step", .y = "return",
                          .label = learner_title(r.learner), .yerr = "stderr",
                          .where = {"learner=" + r.learner}});
    p.series.push_back({.csv = "reference.csv", .x = "step", .y = "return",
                        .where = {"policy=random behaviour"}, .split_by = "policy",
                        .style = "dashed"});
    p.series.push_back({.csv = "reference.csv", .x = "step", .y = "return",
                        .where = {"policy=optimal policy"}, .split_by = "policy",
                        .style = "dashed"});
    report.plot(std::move(p));
  }
  for (const LearnerResult& r : results)
    report.plot({.file = fmt::format("figure-7-4-{}.png", r.learner),
                 .title = learner_title(r.learner),
                 .xlabel = "evaluation point (steps)",
                 .ylabel = "return",
                 .series = {{.csv = "returns.csv", .x = "step", .y = "return", .label = "run",
                             .where = {"learner=" + r.learner}, .split_by = "run",
                             .style = "dashed"},
                            {.csv = "returns_mean.csv", .x = "step", .y = "return",
                             .label = "mean over runs", .where = {"learner=" + r.learner}}},
                 .caption = fmt::format("As AAMAS figure 13: {} ({}), each run dashed, the mean "
                                        "solid (returns.csv).",
                                        learner_title(r.learner), r.setting)});
  report.table(summary);

  report.heading("Figure 7.2: action values against orientation");
  for (const LearnerResult& r : results) {
    PlotSpec p{.file = fmt::format("figure-7-2-{}.png", r.learner),
               .title = fmt::format("{} after {} steps", learner_title(r.learner), final_step),
               .xlabel = "orientation",
               .ylabel = "q(orientation, a)",
               .vlines = {0.0},
               .caption = fmt::format("Action values after the last step, mean over runs "
                                      "(action_values.csv; each run in action_values_runs.csv). "
                                      "The optimal policy turns right for orientations in (0, 1] "
                                      "and left below 0."),};
    for (const std::string& a : actions)
      p.series.push_back({.csv = "action_values.csv", .x = "orientation", .y = a, .label = a,
                          .where = {"learner=" + r.learner}});
    report.plot(std::move(p));
  }

  report.heading("Findings, ours beside the thesis'");
  Table findings({"", "thesis (figure 7.4, AAMAS figure 13)", "ours"});
  findings.add({std::string("optimal policy, mean return from the 4 starts"),
                std::string("about -30"), fmt::format("{:.1f}", optimal_return)});
  findings.add({std::string("random behaviour from the same starts"), std::string("not reported"),
                fmt::format("{:.1f}", random_return)});
  findings.add({std::string("every learner turns the short way by 20,000 steps"),
                std::string("yes, all three"),
                fmt::format("tests within 10 steps of optimal after {} steps: {}", final_step,
                            short_text)});
  findings.add({fmt::format("mean return after {} steps (sd over runs)", final_step),
                std::string("Greedy-GQ best in the mean (values only in the figure)"), rank_text});
  findings.add({std::string("best in the mean"), std::string("Greedy-GQ(lambda)"),
                leaders(results, result, "return_final_", +1.0, 0.5)});
  findings.add({std::string("smallest spread over runs"), std::string("Greedy-GQ (figure 13)"),
                leaders(results, result, "stddev_final_", -1.0, 0.5)});
  findings.add({std::string("first evaluation point within 5 steps of optimal"),
                std::string("Greedy-GQ first (AAMAS: \"learned the optimal policy faster\")"),
                faster_text});
  report.table(findings);

  if (!options.quick) {
    progress(options, tta::kName, "Greedy-GQ with other second step sizes");
    auto study = run_eta_study(spec, runs, collector, options);
    if (!study.ok()) return study.status();
    if (Status s = report.write_csv("gq_eta.csv", study.value()); !s.ok()) return s;
    Table eta_means({"eta", "mean return", "stderr", "runs within 5 steps of optimal",
                     "mean max q"});
    for (double eta : kEtaStudy) {
      std::vector<double> g, m;
      for (const auto& row : study.value().rows())
        if (std::get<double>(row[0]) == eta) {
          g.push_back(std::get<double>(row[2]));
          m.push_back(std::get<double>(row[3]));
        }
      const auto good = std::count_if(g.begin(), g.end(),
                                      [&](double v) { return v >= optimal_return - 5.0; });
      eta_means.add({eta, mean(g), standard_error(g), static_cast<std::int64_t>(good), mean(m)});
      result.set(fmt::format("gq_eta_{}_return", eta), mean(g));
    }
    report.heading("Greedy-GQ's second step size");
    report.text(fmt::format(
        "Greedy-GQ(lambda) at the thesis' alpha and lambda with eta = alpha_h / alpha replaced, on "
        "the same {} runs, after the last step (gq_eta.csv). eta = 0 keeps h at 0 and drops the "
        "gradient correction (at lambda = 0 that is Q-learning exactly). The last column is the "
        "largest learned action value: every return here is at most 0, so a positive value is "
        "wrong. With 16 tilings of 90-degree tiles and 3.6-degree steps, phi(S_t+1, A*) nearly "
        "equals phi(S_t, A_t) on most steps, and once h tracks the expected TD error the "
        "correction term cancels most of the TD update: the larger eta, the slower the values "
        "grow, and with lambda = 0.5 and importance ratios of up to 1 / 0.1 = 10 in the trace "
        "they can drift upward instead. The correction term is (h . e) phibar', as in GQ(lambda) "
        "and the project's contract (docs/learners.md); the thesis' eq. 5.10 prints (x_t . h) "
        "there, which agrees only at lambda = 0: with rho up to 10 in the trace, e is much "
        "larger than x_t and so is our correction. If the thesis ran its printed equation, "
        "that may be why its Greedy-GQ did best.",
        runs));
    report.table(eta_means);
  }

  report.heading("Simplifications and where the simulation differs");
  report.text(
      "- Figure 7.3 shows the four starting orientations only as a picture; we chose 90, 150, "
      "-150 and -90 degrees, which give an optimal return near the thesis' -30.\n"
      "- The thesis picked its settings by eye from action-value plots of the whole grid; we run "
      "its picks. `examples/sweeps/thesis-time-to-align-full.toml` is the whole grid (6 + 72 + "
      "18 settings x 4 runs), for `horde sweep`, whose best settings by final return can be set "
      "beside the picks.\n"
      "- The order of the batches is not given; ours alternate aligned and opposite starts.\n"
      "- The robot's drift, slide and IR jitter are models (docs/robots/kobuki.md); the real "
      "Kobuki's readings were re-zeroed and the robot moved back by hand between batches, which "
      "a reset does here exactly.\n"
      "- The thesis tested each policy once per start on the robot; we do the same on the "
      "simulator (one test per start, run and evaluation point), so returns carry the noise of "
      "one test.");

  report.heading("The horde file");
  if (auto text = shipped_text(tta::kHordeFile); text.ok())
    report.text("```toml\n" + text.value() + "```");

  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  report.heading("Wall time");
  report.text(fmt::format(
      "{:.1f} s with {} threads ({:.1f} s for the sweep: recording {} runs and learning and "
      "testing {} cells; the rest for the baselines). The full grid's timing is in "
      "docs/experiments/thesis-time-to-align.md. Reproduce: `horde experiment {}{}`.",
      wall, worker_threads(options), sweep_seconds, runs, sweep.value().cells, tta::kName,
      options.quick ? " --quick" : ""));
  if (Status s = report.finish(options.plots); !s.ok()) return s;
  result.wall_seconds = wall;
  return result;
}

}  // namespace horde::experiments
