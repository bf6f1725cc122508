// The Collision case study (Rafiee 2018, chapter 8; Rafiee et al. 2019,
// section 5): a Kobuki wanders its pen and predicts "if I go forward, how
// close am I to bumping into something?" from 50 random camera pixels, and
// the ten off-policy prediction learners are compared by the thesis'
// excursion method (section 8.4).
//
// The question and the features are the shipped horde file
// examples/experiments/thesis_collision.toml; the grids are the sweep files
// examples/sweeps/thesis-collision.toml (the reduced default) and
// thesis-collision-full.toml (the paper's grid). docs/experiments/
// thesis-collision.md says what we do, what the thesis did and found, and
// where they differ.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "experiments/common.h"
#include "experiments/experiments.h"
#include "horde/questions/compiled_expression.h"
#include "horde/report/report.h"
#include "horde/features/feature_set.h"
#include "horde/learners/registry.h"
#include "horde/robots/robot.h"

namespace horde::experiments {
namespace collision {

// ---- the method's constants (thesis section 8.4) ----------------------------

constexpr std::string_view kHordeFile = "thesis_collision.toml";
constexpr std::string_view kSweepFile = "thesis-collision.toml";
constexpr std::string_view kName = "thesis-collision";
// "The probability of starting an excursion at each time step of the
// learning-data collection phase was 0.01 and the target policy was followed
// for 100 time steps at the excursion phase."
constexpr double kExcursionProbability = 0.01;
constexpr int kExcursionSteps = 100;
// "the behavior policy was followed for a random number of time steps coming
// from the uniform distribution U(100, 200)."
constexpr int kRecoveryMin = 100;
constexpr int kRecoveryMax = 200;
// "Each run contained 150 excursions." Quick mode: 10, so that two runs of
// data cost a few seconds (the camera is most of it).
constexpr std::size_t kExcursions = 150;
constexpr std::size_t kQuickExcursions = 10;
// Ours, not the thesis': pushing forward into a wall keeps the bumper
// pressed, and with only 10 % left turns the simulated Kobuki spends 97 % of
// its time against a wall. After a bump the robot turns left in place for
// U(25, 50) steps (90 to 180 degrees), as a bump-and-turn reflex; those steps
// are not behaviour-policy steps and are never learned from (the learning
// stream ends at the bump, where gamma = 0, and restarts after the turn).
constexpr int kReflexMin = 25;
constexpr int kReflexMax = 50;
// The cheapest camera that keeps the thesis' idea: 50 random pixels of an
// image (300 here, 307,200 on the Orbbec). The image is ray cast every step,
// so its size sets the cost of the whole simulation (docs: 2,030 steps/s at
// 20 x 15 against 834 at 40 x 30).
constexpr std::string_view kCamera = "20x15";
constexpr int kCameraWidth = 20;
constexpr int kCameraHeight = 15;
// A cell whose MSRE passes this has diverged: its later rows are +inf and it
// stops learning (returns are in [0, 1], so a sane MSRE is below 1).
constexpr double kDivergedMsre = 1e10;

// ---- small pure pieces (tested) -----------------------------------------------

// The return of an excursion's start state S_t from what followed it:
// signal[k] = C_{t+k+1} + (1 - gamma_{t+k+1}) Z_{t+k+1} and gamma[k] =
// gamma_{t+k+1}, so G_t = sum_k (prod_{j<k} gamma[j]) signal[k]: the thesis'
// return (section 8.4, eq. 2.x) truncated at the excursion's end.
double excursion_return(std::span<const double> signal, std::span<const double> gamma) {
  double g = 0.0, discount = 1.0;
  for (std::size_t k = 0; k < signal.size() && discount != 0.0; ++k) {
    g += discount * signal[k];
    discount *= gamma[k];
  }
  return g;
}

// n distinct pixels (row, column) of a width x height image, chosen at random
// from `seed` by a partial Fisher-Yates shuffle over mt19937_64 (whose
// output the standard fixes), sorted row-major. This is how the horde file's
// 50 pixels were drawn (seed 2018, the thesis' year).
std::vector<std::pair<int, int>> random_pixels(std::uint64_t seed, int width, int height,
                                               std::size_t n) {
  std::vector<int> cells(static_cast<std::size_t>(width * height));
  for (std::size_t i = 0; i < cells.size(); ++i) cells[i] = static_cast<int>(i);
  std::mt19937_64 rng(seed);
  n = std::min(n, cells.size());
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = i + static_cast<std::size_t>(rng() % (cells.size() - i));
    std::swap(cells[i], cells[j]);
  }
  std::vector<int> chosen(cells.begin(), cells.begin() + static_cast<std::ptrdiff_t>(n));
  std::sort(chosen.begin(), chosen.end());
  std::vector<std::pair<int, int>> out;
  for (int c : chosen) out.emplace_back(c / width, c % width);
  return out;
}

// psi0 = 1 / max_{s,a} max(pi, mu) and psi_max = 1 / min_{s,a} max(pi, mu)
// (docs/learners.md, after Mahmood et al. 2017) over the actions either policy
// takes; both policies are the same in every state here.
std::pair<double, double> abtd_psi(std::span<const double> pi, std::span<const double> b) {
  double hi = 0.0, lo = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < pi.size(); ++a) {
    const double m = std::max(pi[a], b[a]);
    if (m <= 0.0) continue;
    hi = std::max(hi, m);
    lo = std::min(lo, m);
  }
  return {1.0 / hi, 1.0 / lo};
}


namespace {

// A uniform number in [0, 1) from 53 bits of the generator (the same on every
// standard library, unlike std::uniform_real_distribution).
double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// An integer uniform in [lo, hi].
int uniform_int(std::mt19937_64& rng, int lo, int hi) {
  return lo + static_cast<int>(rng() % static_cast<std::uint64_t>(hi - lo + 1));
}

// An action index drawn from fixed probabilities.
std::size_t draw(std::mt19937_64& rng, std::span<const double> p) {
  const double u = uniform01(rng);
  double acc = 0.0;
  for (std::size_t a = 0; a < p.size(); ++a) {
    acc += p[a];
    if (u < acc) return a;
  }
  // Rounding: the last action with any probability.
  for (std::size_t a = p.size(); a-- > 0;)
    if (p[a] > 0.0) return a;
  return 0;
}

// ---- the question, from the horde file -----------------------------------------

// What the horde file asks, resolved against the Kobuki's sensors and actions.
struct Question {
  HordeSpec spec;
  std::size_t demon = 0;        // the one prediction demon
  std::size_t feature_set = 0;  // its feature set
  std::vector<std::size_t> robot_action;  // (spec actions): the Kobuki's index
  std::vector<double> b;                  // (spec actions): the behaviour policy
  std::vector<double> pi;                 // (spec actions): the target policy
  // Sensor signals: (signal index, index into the robot's readings).
  std::vector<std::pair<std::size_t, std::size_t>> sensors;
  double lambda = 0.0;  // the demon's lambda, for cells that give none
  // The reflex reads the bumpers and turns left (robot indices).
  std::size_t bump_left = 0;
  std::size_t bump_right = 0;
  std::size_t turn_left = 0;
};

Result<std::size_t> robot_sensor(const RobotInfo& info, std::string_view name) {
  for (std::size_t i = 0; i < info.sensors.size(); ++i)
    if (info.sensors[i].name == name) return i;
  return Status::InvalidArgument(fmt::format(
      "{}: the Kobuki (camera {}) has no sensor \"{}\"", kHordeFile, kCamera, name));
}

Result<std::size_t> robot_action(const ActionSet& actions, std::string_view name) {
  for (std::size_t i = 0; i < actions.actions.size(); ++i)
    if (actions.actions[i] == name) return i;
  return Status::InvalidArgument(
      fmt::format("{}: the Kobuki has no action \"{}\"", kHordeFile, name));
}

Result<std::vector<double>> fixed_policy(const HordeSpec& spec, std::size_t p) {
  if (p == kNone || spec.policies[p].kind != PolicySpec::Kind::kFixed)
    return Status::InvalidArgument(fmt::format(
        "{}: the collision task needs fixed behaviour and target policies", kHordeFile));
  return spec.policies[p].probabilities;
}

// Reads the shipped horde file and checks it is a question this task can ask:
// one state-value prediction demon with fixed policies, whose expressions
// read signals only.
Result<Question> load_question(const RobotInfo& info, const ActionSet& actions) {
  Result<HordeSpec> spec = shipped_horde(kHordeFile);
  if (!spec.ok()) return spec.status();
  Question q;
  q.spec = std::move(spec).value();
  const HordeSpec& s = q.spec;
  if (s.demons.size() != 1 || s.demons[0].kind != DemonSpec::Kind::kPrediction ||
      s.demons[0].values != DemonSpec::Values::kState)
    return Status::InvalidArgument(
        fmt::format("{}: expected exactly one state-value prediction demon", kHordeFile));
  const DemonSpec& d = s.demons[0];
  q.feature_set = d.feature_set;
  for (const Expression* e : {&d.cumulant, &d.gamma, &d.terminal, &d.lambda})
    if (!e->demons.empty() || e->kind == Expression::Kind::kDemon)
      return Status::InvalidArgument(
          fmt::format("{}: the collision demon's expressions must read signals only", kHordeFile));
  if (d.lambda.kind != Expression::Kind::kConstant)
    return Status::InvalidArgument(fmt::format("{}: lambda must be a constant", kHordeFile));
  q.lambda = d.lambda.value;
  Result<std::vector<double>> b = fixed_policy(s, s.behaviour);
  if (!b.ok()) return b.status();
  Result<std::vector<double>> pi = fixed_policy(s, d.policy);
  if (!pi.ok()) return pi.status();
  q.b = std::move(b).value();
  q.pi = std::move(pi).value();
  for (const std::string& a : s.actions) {
    Result<std::size_t> i = robot_action(actions, a);
    if (!i.ok()) return i.status();
    q.robot_action.push_back(i.value());
  }
  for (std::size_t i : s.sensor_signals()) {
    Result<std::size_t> r = robot_sensor(info, s.signals[i].sensor);
    if (!r.ok()) return r.status();
    q.sensors.emplace_back(i, r.value());
  }
  Result<std::size_t> bl = robot_sensor(info, "bump_left");
  Result<std::size_t> br = robot_sensor(info, "bump_right");
  Result<std::size_t> tl = robot_action(actions, "turn_left");
  if (!bl.ok()) return bl.status();
  if (!br.ok()) return br.status();
  if (!tl.ok()) return tl.status();
  q.bump_left = bl.value();
  q.bump_right = br.value();
  q.turn_left = tl.value();
  return q;
}

// The signals of one state and the demon's cumulant, gamma and terminal
// pseudo-reward there, evaluated as the horde file writes them. Not movable:
// the compiled expressions hold the signal array's address.
class Frame {
 public:
  static Result<std::unique_ptr<Frame>> create(const Question& q) {
    std::unique_ptr<Frame> f(new Frame(q));
    const HordeSpec& s = q.spec;
    for (std::size_t i = 0; i < s.signals.size(); ++i) {
      if (!s.signals[i].derived()) continue;
      Result<CompiledExpression> e =
          CompiledExpression::compile(s.signals[i].formula, s, f->signals_, f->demons_);
      if (!e.ok()) return e.status();
      f->derived_.emplace_back(i, std::move(e).value());
    }
    const DemonSpec& d = s.demons[q.demon];
    Result<CompiledExpression> c = CompiledExpression::compile(d.cumulant, s, f->signals_, f->demons_);
    Result<CompiledExpression> g = CompiledExpression::compile(d.gamma, s, f->signals_, f->demons_);
    Result<CompiledExpression> z = CompiledExpression::compile(d.terminal, s, f->signals_, f->demons_);
    if (!c.ok()) return c.status();
    if (!g.ok()) return g.status();
    if (!z.ok()) return z.status();
    f->cumulant_ = std::move(c).value();
    f->gamma_ = std::move(g).value();
    f->terminal_ = std::move(z).value();
    return f;
  }
  Frame(const Frame&) = delete;
  Frame& operator=(const Frame&) = delete;

  // The signals of the state whose readings these are.
  void read(std::span<const double> readings) {
    for (const auto& [signal, reading] : q_.sensors) signals_[signal] = readings[reading];
    for (const auto& [signal, e] : derived_) signals_[signal] = e.eval();
  }
  std::span<const double> signals() const { return signals_; }
  double cumulant() const { return cumulant_.eval(); }
  double terminal() const { return terminal_.eval(); }
  // gamma clamped to [0, 1], as the engine clamps it.
  double gamma() const { return std::clamp(gamma_.eval(), 0.0, 1.0); }

 private:
  explicit Frame(const Question& q)
      : q_(q), signals_(q.spec.signals.size(), 0.0), demons_(q.spec.demons.size(), 0.0) {}
  const Question& q_;
  std::vector<double> signals_;  // (n_signals), never resized
  std::vector<double> demons_;   // (n_demons), unused: the demon reads no demon
  std::vector<std::pair<std::size_t, CompiledExpression>> derived_;
  CompiledExpression cumulant_, gamma_, terminal_;
};

}  // namespace

// ---- one run of data (thesis figure 8.2) ----------------------------------------

// Everything the cells of one run share: the concatenated learning streams,
// the evaluation samples, and what the phases looked like.
struct RunData final : SweepRunData {
  std::size_t n_features = 0;
  std::size_t eval_every = 0;  // learning steps between evaluation points
  double lambda = 0.0;         // the horde file's lambda
  bool double_precision = false;  // the horde file's [engine] precision
  double psi0 = 1.0;           // ABTD's psi0 and psi_max (docs/learners.md)
  double psi_max = 1.0;
  std::vector<double> b, pi;  // (actions)
  // The recorded states: x of state k is indices[offsets[k] .. offsets[k + 1]).
  std::vector<FeatureIndex> indices;
  std::vector<std::size_t> offsets = {0};  // (states + 1)
  // A learning transition from `state` to state + 1.
  struct Step {
    std::uint32_t state = 0;
    std::uint32_t action = 0;
    bool first = false;  // the first of a stream: gamma_t = 0 resets the traces
    double cumulant = 0.0;
    double terminal = 0.0;
    double gamma_tp1 = 0.0;
  };
  std::vector<Step> steps;
  // An evaluation sample: the excursion's start state and its return.
  struct Sample {
    std::uint32_t state = 0;
    double ret = 0.0;
  };
  std::vector<Sample> samples;
  // Per excursion: the phases' lengths (behaviour steps of learning-data
  // collection, target steps of the excursion, behaviour steps of recovery),
  // the reflex steps and bumps of the whole cycle, and the excursion's first
  // bump (its step, 1-based; 0 when it did not bump).
  struct Cycle {
    std::size_t learning = 0;
    std::size_t excursion = 0;
    std::size_t recovery = 0;
    std::size_t reflex = 0;
    std::size_t bumps = 0;
    std::size_t first_bump = 0;
  };
  std::vector<Cycle> cycles;
  std::size_t simulated_steps = 0;

  SparseView x(std::size_t state) const {
    return SparseView{std::span<const FeatureIndex>(indices.data() + offsets[state],
                                                    offsets[state + 1] - offsets[state]),
                      {}};
  }
  std::size_t states() const { return offsets.size() - 1; }
};

namespace {

// Drives the Kobuki through the three phases and records what the learners
// and the evaluation need.
class Collector {
 public:
  Collector(const Question& q, Robot& robot, Frame& frame, FeatureSet& features,
            std::uint64_t seed, RunData& out)
      : q_(q),
        robot_(robot),
        frame_(frame),
        features_(features),
        rng_(seed ^ 0xc0111510ULL),
        out_(out),
        readings_(robot.info().sensors.size()),
        x_(features.make_vector()) {}

  void run(std::size_t excursions) {
    observe();
    reflex_if_bumped();
    for (std::size_t e = 0; e < excursions; ++e) {
      cycle_ = {};
      learning_phase();
      excursion_phase();
      recovery_phase();
      out_.cycles.push_back(cycle_);
    }
  }

 private:
  void observe() {
    robot_.observe(readings_);
    frame_.read(readings_);
  }
  bool bumped() const {
    return readings_[q_.bump_left] > 0.0 || readings_[q_.bump_right] > 0.0;
  }
  void step(std::size_t robot_action) {
    robot_.step(robot_action);
    ++out_.simulated_steps;
    observe();
  }
  // x of the current state, appended to the recorded states; its index.
  std::uint32_t record_state() {
    features_.compute(frame_.signals(), &x_);
    const std::span<const FeatureIndex> idx = x_.indices();
    out_.indices.insert(out_.indices.end(), idx.begin(), idx.end());
    out_.offsets.push_back(out_.indices.size());
    return static_cast<std::uint32_t>(out_.states() - 1);
  }
  // The bump-and-turn reflex (see kReflexMin): never learned from.
  void reflex_if_bumped() {
    while (bumped()) {
      ++cycle_.bumps;
      const int n = uniform_int(rng_, kReflexMin, kReflexMax);
      for (int k = 0; k < n; ++k) step(q_.turn_left);
      cycle_.reflex += static_cast<std::size_t>(n);
    }
  }

  // Learning-data collection: behaviour-policy transitions, recorded, until
  // an excursion starts (probability 0.01 at each step). A bump ends the
  // stream (gamma = 0); after the reflex a new stream starts.
  void learning_phase() {
    std::uint32_t s = record_state();
    bool first = true;
    while (uniform01(rng_) >= kExcursionProbability) {
      const std::size_t a = draw(rng_, q_.b);
      step(q_.robot_action[a]);
      RunData::Step st{.state = s,
                       .action = static_cast<std::uint32_t>(a),
                       .first = first,
                       .cumulant = frame_.cumulant(),
                       .terminal = frame_.terminal(),
                       .gamma_tp1 = frame_.gamma()};
      out_.steps.push_back(st);
      ++cycle_.learning;
      s = record_state();
      first = false;
      if (bumped()) {
        reflex_if_bumped();
        s = record_state();
        first = true;
      }
    }
    // The excursion starts from the last recorded state: its sample.
    out_.samples.push_back({.state = s, .ret = 0.0});
  }

  // The excursion: the target policy until the return is known (a bump,
  // gamma = 0) or for 100 steps; the return of its start state.
  void excursion_phase() {
    std::vector<double> signal, gamma;
    double discount = 1.0;
    for (int k = 1; k <= kExcursionSteps && discount != 0.0; ++k) {
      step(q_.robot_action[draw(rng_, q_.pi)]);
      const double g = frame_.gamma();
      signal.push_back(frame_.cumulant() + (1.0 - g) * frame_.terminal());
      gamma.push_back(g);
      discount *= g;
      ++cycle_.excursion;
      if (cycle_.first_bump == 0 && bumped()) cycle_.first_bump = static_cast<std::size_t>(k);
    }
    out_.samples.back().ret = excursion_return(signal, gamma);
    reflex_if_bumped();
  }

  // Recovery: the behaviour policy for U(100, 200) steps, not recorded, to
  // come back to the behaviour's distribution.
  void recovery_phase() {
    const int n = uniform_int(rng_, kRecoveryMin, kRecoveryMax);
    for (int k = 0; k < n; ++k) {
      step(q_.robot_action[draw(rng_, q_.b)]);
      reflex_if_bumped();
    }
    cycle_.recovery = static_cast<std::size_t>(n);
  }

  const Question& q_;
  Robot& robot_;
  Frame& frame_;
  FeatureSet& features_;
  std::mt19937_64 rng_;
  RunData& out_;
  std::vector<double> readings_;  // (robot sensors)
  SparseVector x_;
  RunData::Cycle cycle_;
};

}  // namespace

namespace {

Result<std::shared_ptr<const RunData>> prepare_data(std::uint64_t seed, std::size_t excursions) {
  RobotOptions ro{.seed = seed, .settings = {{"camera", std::string(kCamera)}}};
  Result<std::unique_ptr<Robot>> robot = make_robot("kobuki", ro);
  if (!robot.ok()) return robot.status();
  Robot& r = *robot.value();
  Result<Question> q = load_question(r.info(), r.action_set());
  if (!q.ok()) return q.status();
  Result<std::unique_ptr<Frame>> frame = Frame::create(q.value());
  if (!frame.ok()) return frame.status();
  Result<FeatureSet> fs = FeatureSet::create(q.value().spec.feature_sets[q.value().feature_set].config);
  if (!fs.ok()) return fs.status();
  auto data = std::make_shared<RunData>();
  data->n_features = fs.value().size();
  // About 100 evaluation points: the learning stream is about 100 steps per
  // excursion (the mean of the geometric learning phase).
  data->eval_every = excursions;
  data->lambda = q.value().lambda;
  data->double_precision = q.value().spec.engine.double_precision;
  data->b = q.value().b;
  data->pi = q.value().pi;
  std::tie(data->psi0, data->psi_max) = abtd_psi(data->pi, data->b);
  Collector(q.value(), r, *frame.value(), fs.value(), seed, *data).run(excursions);
  return std::shared_ptr<const RunData>(std::move(data));
}

}  // namespace

// The task's prepare: one run of the thesis' data (150 excursions; 10 quick).
Result<std::shared_ptr<const SweepRunData>> prepare_run(std::size_t /*run*/, std::uint64_t seed,
                                                        bool quick) {
  Result<std::shared_ptr<const RunData>> d =
      prepare_data(seed, quick ? kQuickExcursions : kExcursions);
  if (!d.ok()) return d.status();
  return std::shared_ptr<const SweepRunData>(d.value());
}

namespace {

template <typename Real>
double msre(const PredictionLearner<Real>& learner, const RunData& d) {
  double sum = 0.0;
  for (const RunData::Sample& s : d.samples) {
    const double e = learner.value(d.x(s.state)) - s.ret;
    sum += e * e;
  }
  return d.samples.empty() ? 0.0 : sum / static_cast<double>(d.samples.size());
}

// Learns the run's stream in order with `spec` and lambda, measuring the
// MSRE before learning and after every eval_every steps.
template <typename Real>
Result<std::vector<SweepRow>> learn(const LearnerSpec& spec, double lambda, const RunData& d) {
  Result<std::unique_ptr<PredictionLearner<Real>>> made =
      make_prediction_learner<Real>(spec, d.n_features, 1);
  if (!made.ok()) return made.status();
  PredictionLearner<Real>& learner = *made.value();
  std::vector<SweepRow> rows;
  rows.push_back({.x = 0.0, .metrics = {msre(learner, d)}});
  const std::size_t points = d.steps.size() / d.eval_every;
  double gamma_t = 0.0;
  for (std::size_t t = 0; t < points * d.eval_every; ++t) {
    const RunData::Step& s = d.steps[t];
    const double pi = d.pi[s.action], mu = d.b[s.action];
    const Transition tr{.x_t = d.x(s.state),
                        .x_tp1 = d.x(s.state + 1),
                        .gamma_t = s.first ? 0.0 : gamma_t,
                        .gamma_tp1 = s.gamma_tp1,
                        .lambda = lambda,
                        .rho_t = pi / mu,
                        .pi_t = pi,
                        .mu_t = mu,
                        .interest = 1.0};
    learner.update(tr, s.cumulant, s.terminal);
    gamma_t = s.gamma_tp1;
    if ((t + 1) % d.eval_every != 0) continue;
    const double m = msre(learner, d);
    if (!std::isfinite(m) || m > kDivergedMsre) {
      // Diverged: the rest of the rows are +inf, and learning stops.
      for (std::size_t k = (t + 1) / d.eval_every; k <= points; ++k)
        rows.push_back({.x = static_cast<double>(k * d.eval_every),
                        .metrics = {std::numeric_limits<double>::infinity()}});
      break;
    }
    rows.push_back({.x = static_cast<double>(t + 1), .metrics = {m}});
  }
  return rows;
}

}  // namespace

// One cell: the learner learns the concatenated learning streams of its run
// in order, and the MSRE over the run's evaluation samples is measured before
// learning and every eval_every steps (thesis section 8.4). The weights'
// precision is the horde file's ([engine] precision).
Result<std::vector<SweepRow>> evaluate_cell(const SweepCell& cell, const SweepRunData& data,
                                            bool /*quick*/) {
  const RunData* d = dynamic_cast<const RunData*>(&data);
  if (d == nullptr) return Status::InvalidArgument("thesis-collision: not this task's run data");
  LearnerSpec spec = to_learner_spec(cell);
  const LearnerInfo* info = find_learner(spec.algorithm);
  if (info == nullptr || info->control)
    return Status::InvalidArgument(
        fmt::format("thesis-collision: \"{}\" is not a prediction learner", cell.learner));
  const double lambda = cell.param("lambda", d->lambda);
  // ABTD has zeta where the others have lambda; a sweep may give either.
  if (std::isnan(cell.param("zeta"))) spec.params.zeta = lambda;
  spec.params.psi0 = d->psi0;
  spec.params.psi_max = d->psi_max;
  return d->double_precision ? learn<double>(spec, lambda, *d) : learn<float>(spec, lambda, *d);
}

// A run of `excursions` excursions: prepare_run's data with another count
// (the tests use a few).
Result<std::shared_ptr<const SweepRunData>> prepare_excursions(std::uint64_t seed,
                                                               std::size_t excursions) {
  Result<std::shared_ptr<const RunData>> d = prepare_data(seed, excursions);
  if (!d.ok()) return d.status();
  return std::shared_ptr<const SweepRunData>(d.value());
}

// ---- views for the tests ----------------------------------------------------------

// Per excursion: {learning, excursion, recovery, reflex, bumps, first_bump}.
std::vector<std::array<std::size_t, 6>> run_cycles(const SweepRunData& data) {
  std::vector<std::array<std::size_t, 6>> out;
  for (const RunData::Cycle& c : dynamic_cast<const RunData&>(data).cycles)
    out.push_back({c.learning, c.excursion, c.recovery, c.reflex, c.bumps, c.first_bump});
  return out;
}

// The evaluation samples' returns.
std::vector<double> sample_returns(const SweepRunData& data) {
  std::vector<double> out;
  for (const RunData::Sample& s : dynamic_cast<const RunData&>(data).samples) out.push_back(s.ret);
  return out;
}

// The number of features, and the active features of every recorded state.
std::size_t feature_count(const SweepRunData& data) {
  return dynamic_cast<const RunData&>(data).n_features;
}
std::vector<std::vector<FeatureIndex>> recorded_features(const SweepRunData& data) {
  const RunData& d = dynamic_cast<const RunData&>(data);
  std::vector<std::vector<FeatureIndex>> out;
  for (std::size_t k = 0; k < d.states(); ++k) {
    const SparseView x = d.x(k);
    out.emplace_back(x.indices.begin(), x.indices.end());
  }
  return out;
}

// The learning transitions recorded.
std::size_t learning_steps(const SweepRunData& data) {
  return dynamic_cast<const RunData&>(data).steps.size();
}


// ---- the experiment ----------------------------------------------------------------

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

// Quick mode: two runs and a handful of settings, taken from the default
// sweep so that it checks the same files: each learner's first [[learner]]
// entry at its smallest and largest lambda, its two middle step sizes and
// the middle value of every other list.
SweepSpec quick_spec(SweepSpec s) {
  s.runs = std::min<std::size_t>(s.runs, 2);
  std::vector<SweepLearner> kept;
  std::set<std::string> seen;
  for (SweepLearner l : s.learners) {
    if (!seen.insert(l.algorithm).second) continue;
    for (auto& [name, values] : l.grid) {
      const std::size_t mid = (values.size() - 1) / 2;
      if (name == "lambda")
        values = values.size() > 1 ? std::vector<double>{values.front(), values.back()}
                                   : values;
      else if (name == "alpha")
        values = values.size() > 1 ? std::vector<double>{values[mid], values[mid + 1]}
                                   : values;
      else
        values = {values[values.size() / 2]};
    }
    kept.push_back(std::move(l));
  }
  s.learners = std::move(kept);
  return s;
}

// One parameter setting over its runs, from the rows its cells returned.
struct Setting {
  std::string learner;
  std::vector<std::pair<std::string, double>> params;
  std::string text;                                // SweepCell::setting()
  std::vector<const std::vector<SweepRow>*> runs;  // in run order
  std::vector<double> per_run;                     // the last row's MSRE of each run
  double asymptotic = kNaN;
  double stderr_ = kNaN;
  bool diverged = false;  // a non-finite MSRE in some run: never the best

  double param(std::string_view name) const {
    for (const auto& [n, v] : params)
      if (n == name) return v;
    return kNaN;
  }
};

// The settings in the sweep's order, with the thesis' asymptotic measure:
// the MSRE of the last evaluation point (the last ~150 steps; the thesis:
// "the average of the error for the last 100 time steps"), averaged over
// runs, as the sweep runner computes it with tail_fraction.
Result<std::vector<Setting>> collect(const SweepSpec& spec,
                                     const std::map<std::string, std::vector<SweepRow>>& rows) {
  std::vector<Setting> out;
  std::map<std::string, std::size_t> index;
  for (const SweepCell& c : spec.cells()) {
    auto it = rows.find(c.id());
    if (it == rows.end() || it->second.empty())
      return Status::InvalidArgument(fmt::format("thesis-collision: cell \"{}\" has no rows", c.id()));
    auto [at, added] = index.emplace(c.setting(), out.size());
    if (added) out.push_back({.learner = c.learner, .params = c.params, .text = c.setting()});
    Setting& st = out[at->second];
    st.runs.push_back(&it->second);
    st.per_run.push_back(it->second.back().metrics[0]);
    for (const SweepRow& r : it->second)
      if (!std::isfinite(r.metrics[0])) st.diverged = true;
  }
  for (Setting& st : out) {
    st.asymptotic = mean(st.per_run);
    st.stderr_ = standard_error(st.per_run);
  }
  return out;
}

// Mean and standard error over runs at each evaluation point the runs share.
struct Curve {
  std::vector<double> x, mean, stderr_;
};
Curve mean_curve(const Setting& st) {
  Curve c;
  std::size_t n = st.runs.front()->size();
  for (const auto* r : st.runs) n = std::min(n, r->size());
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> v;
    for (const auto* r : st.runs) v.push_back((*r)[i].metrics[0]);
    c.x.push_back((*st.runs.front())[i].x);
    c.mean.push_back(mean(v));
    c.stderr_.push_back(standard_error(v));
  }
  return c;
}

std::string num(double v) { return fmt::format("{}", v); }

// "td lambda=0" -> the key part of a number's name: "td_lambda0".
std::string key(std::string_view learner, double lambda) {
  return fmt::format("{}_lambda{}", learner, lambda);
}

// Everything the report and the numbers are made of.
struct Study {
  std::vector<std::string> learners;  // in the sweep's order
  std::vector<double> lambdas;        // ascending
  std::vector<Setting> settings;
  double zero_msre = kNaN;  // the MSRE of w = 0 (mean over runs)
  // best[learner][lambda index]: the index of the best setting, or none.
  std::map<std::string, std::vector<std::optional<std::size_t>>> best;

  const Setting* best_at(const std::string& l, std::size_t k) const {
    const auto& b = best.at(l)[k];
    return b ? &settings[*b] : nullptr;
  }
  std::size_t lambda_index(double lambda) const {
    return static_cast<std::size_t>(std::find(lambdas.begin(), lambdas.end(), lambda) -
                                    lambdas.begin());
  }
};

Study make_study(std::vector<Setting> settings) {
  Study s;
  s.settings = std::move(settings);
  for (const Setting& st : s.settings) {
    if (std::find(s.learners.begin(), s.learners.end(), st.learner) == s.learners.end())
      s.learners.push_back(st.learner);
    const double l = st.param("lambda");
    if (std::find(s.lambdas.begin(), s.lambdas.end(), l) == s.lambdas.end()) s.lambdas.push_back(l);
  }
  std::sort(s.lambdas.begin(), s.lambdas.end());
  for (const std::string& l : s.learners) s.best[l].assign(s.lambdas.size(), std::nullopt);
  for (std::size_t i = 0; i < s.settings.size(); ++i) {
    const Setting& st = s.settings[i];
    if (st.diverged) continue;
    auto& b = s.best[st.learner][s.lambda_index(st.param("lambda"))];
    if (!b || st.asymptotic < s.settings[*b].asymptotic) b = i;
  }
  std::vector<double> zero;
  for (const auto* r : s.settings.front().runs) zero.push_back(r->front().metrics[0]);
  s.zero_msre = mean(zero);
  return s;
}

// A learner's best asymptotic MSRE at each step size (over its other
// parameters) at lambda index k, and those rows' settings.
std::vector<std::pair<double, const Setting*>> step_sizes(const Study& s, const std::string& l,
                                                          std::size_t k,
                                                          std::string_view fixed_name = {},
                                                          double fixed = kNaN) {
  std::map<double, const Setting*> by_alpha;
  for (const Setting& st : s.settings) {
    if (st.learner != l || s.lambda_index(st.param("lambda")) != k) continue;
    if (!fixed_name.empty() && st.param(fixed_name) != fixed) continue;
    auto [it, added] = by_alpha.emplace(st.param("alpha"), nullptr);
    if (st.diverged) continue;
    if (it->second == nullptr || st.asymptotic < it->second->asymptotic) it->second = &st;
  }
  return {by_alpha.begin(), by_alpha.end()};
}

// The step sizes at which the learner "converged": not diverged and better
// than predicting 0 everywhere (w = 0).
std::size_t converging(const std::vector<std::pair<double, const Setting*>>& alphas,
                       double zero_msre) {
  std::size_t n = 0;
  for (const auto& [a, st] : alphas) n += st != nullptr && st->asymptotic < zero_msre ? 1 : 0;
  return n;
}

// The values a parameter takes among a learner's settings.
std::vector<double> values_of(const Study& s, const std::string& l, std::string_view name) {
  std::vector<double> v;
  for (const Setting& st : s.settings) {
    const double x = st.param(name);
    if (st.learner == l && !std::isnan(x) && std::find(v.begin(), v.end(), x) == v.end())
      v.push_back(x);
  }
  std::sort(v.begin(), v.end());
  return v;
}

double plotted(double msre, double cap) { return std::isfinite(msre) && msre <= cap ? msre : kNaN; }

std::string title_of(const std::string& learner) {
  const LearnerInfo* info = find_learner(learner);
  return info ? std::string(info->title) : learner;
}

// ---- numbers --------------------------------------------------------------------------

void set_numbers(const Study& s, ExperimentResult* r) {
  r->set("zero_weight_msre", s.zero_msre);
  r->set("settings", static_cast<double>(s.settings.size()));
  std::size_t diverged = 0;
  for (const Setting& st : s.settings) diverged += st.diverged ? 1 : 0;
  r->set("diverged_settings", static_cast<double>(diverged));
  for (std::size_t k = 0; k < s.lambdas.size(); ++k) {
    const double lam = s.lambdas[k];
    // Rank the learners by their best asymptotic MSRE at this lambda.
    std::vector<std::pair<double, std::string>> ranked;
    for (const std::string& l : s.learners)
      if (const Setting* b = s.best_at(l, k)) ranked.emplace_back(b->asymptotic, l);
    std::sort(ranked.begin(), ranked.end());
    for (std::size_t i = 0; i < ranked.size(); ++i)
      r->set(key(ranked[i].second, lam) + "_rank", static_cast<double>(i + 1));
    if (!ranked.empty()) {
      r->set(fmt::format("lambda{}_best_msre", lam), ranked.front().first);
      r->set(fmt::format("lambda{}_spread", lam),
             (ranked.back().first - ranked.front().first) / ranked.front().first);
    }
    for (const std::string& l : s.learners) {
      const std::string p = key(l, lam);
      const auto alphas = step_sizes(s, l, k);
      if (alphas.empty()) continue;
      r->set(p + "_converging_alphas", static_cast<double>(converging(alphas, s.zero_msre)));
      const Setting* b = s.best_at(l, k);
      if (b == nullptr) continue;
      const Curve c = mean_curve(*b);
      r->set(p + "_asymptotic_msre", b->asymptotic);
      r->set(p + "_asymptotic_stderr", b->stderr_);
      r->set(p + "_initial_msre", c.mean.front());
      r->set(p + "_final_msre", c.mean.back());
      r->set(p + "_best_alpha", b->param("alpha"));
      // GTD, HTD, GTD2...: how much the second step size matters: the spread
      // of the best MSRE over eta at each eta's best step size.
      const std::vector<double> etas = values_of(s, l, "eta");
      if (etas.size() > 1) {
        std::vector<double> by_eta;
        for (double eta : etas) {
          double m = std::numeric_limits<double>::infinity();
          for (const auto& [a, st] : step_sizes(s, l, k, "eta", eta))
            if (st) m = std::min(m, st->asymptotic);
          by_eta.push_back(m);
        }
        const auto [lo, hi] = std::minmax_element(by_eta.begin(), by_eta.end());
        r->set(p + "_eta_spread", (*hi - *lo) / *lo);
      }
      for (double beta : values_of(s, l, "beta"))
        r->set(fmt::format("{}_beta{}_converging_alphas", p, beta),
               static_cast<double>(converging(step_sizes(s, l, k, "beta", beta), s.zero_msre)));
    }
  }
  // How much each learner's best MSRE changes with lambda.
  for (const std::string& l : s.learners) {
    std::vector<double> v;
    for (std::size_t k = 0; k < s.lambdas.size(); ++k)
      if (const Setting* b = s.best_at(l, k)) v.push_back(b->asymptotic);
    if (v.size() > 1) {
      const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
      r->set(l + "_lambda_range", *hi - *lo);
    }
  }
}

// ---- the report -----------------------------------------------------------------------

Status write_tables(const Study& s, const std::vector<RunSummary>& runs, Report& report) {
  const double cap = 1.5 * s.zero_msre;
  Table run_table({"run", "learning_steps", "evaluation_samples", "mean_return",
                   "no_bump_excursions", "bumps", "reflex_steps", "simulated_steps", "seconds"});
  for (std::size_t r = 0; r < runs.size(); ++r)
    run_table.add({static_cast<std::int64_t>(r), static_cast<std::int64_t>(runs[r].learning_steps),
                   static_cast<std::int64_t>(runs[r].samples), runs[r].mean_return,
                   static_cast<std::int64_t>(runs[r].zero_returns),
                   static_cast<std::int64_t>(runs[r].bumps), static_cast<std::int64_t>(runs[r].reflex),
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
  report.text(fmt::format(
      "One row per run (`runs.csv`): the learning transitions recorded, the evaluation samples "
      "(one per excursion), their mean return, the excursions that met nothing in 100 steps "
      "(return 0), the bumps and reflex steps of the whole run, and the simulated steps."));
  report.table(run_table);
  report.heading("Best setting per learner");
  report.text(
      "The setting with the lowest asymptotic MSRE at each lambda (`best_settings.csv`); "
      "asymptotic = the MSRE at the last evaluation point, mean and standard error over runs; "
      "initial = before learning (w = 0), final = the last point the runs share.");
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
                 .series = {{.csv = "learning_curves.csv", .x = "step", .y = "plotted",
                             .label = "", .yerr = "stderr", .where = {"lambda=" + lam},
                             .split_by = "learner"}},
                 .caption = "The best setting of each learner (lowest asymptotic MSRE); mean over "
                            "runs with a standard-error band; points above 1.5 times the MSRE of "
                            "w = 0 are left out (`learning_curves.csv`)."});
    report.plot({.file = fmt::format("step_size_lambda{}.png", lam),
                 .title = fmt::format("Step-size sensitivity, lambda = {} (thesis figure {})", lam,
                                      lam == lam0 ? "8.4" : "8.6"),
                 .xlabel = "alpha (per feature)",
                 .ylabel = "asymptotic MSRE",
                 .series = {{.csv = "step_size_sensitivity.csv", .x = "alpha", .y = "plotted",
                             .label = "", .yerr = "stderr", .where = {"lambda=" + lam},
                             .split_by = "learner", .style = "line"}},
                 .logx = true,
                 .caption = "Best over the other parameters at each step size; points above 1.5 "
                            "times the MSRE of w = 0, and diverged ones, are left out "
                            "(`step_size_sensitivity.csv`)."});
  }
  if (s.lambdas.size() > 1) {
    report.plot({.file = "lambda_sensitivity.png",
                 .title = "Best asymptotic MSRE against lambda (zeta for ABTD)",
                 .xlabel = "lambda",
                 .ylabel = "asymptotic MSRE",
                 .series = {{.csv = "lambda_sensitivity.csv", .x = "lambda",
                             .y = "asymptotic_msre", .label = "", .yerr = "stderr",
                             .split_by = "learner", .style = "line"}},
                 .caption = "Each learner's best setting at each lambda (`lambda_sensitivity.csv`)."});
    std::vector<PlotSeries> traces;
    for (const char* l : {"td", "etd", "abtd"})
      traces.push_back({.csv = "parameter_studies.csv", .x = "alpha", .y = "plotted", .label = "",
                        .where = {std::string("learner=") + l}, .split_by = "curve"});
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
               .series = {{.csv = "parameter_studies.csv", .x = "alpha", .y = "plotted",
                           .label = "", .where = {"learner=gtd"}, .split_by = "curve"}},
               .logx = true,
               .caption = "One line per (lambda, eta) (`parameter_studies.csv`)."});
  report.plot({.file = "figure_8_9.png",
               .title = "ETD(lambda, beta) over the step size, per beta (thesis figure 8.9)",
               .xlabel = "alpha (per feature)",
               .ylabel = "asymptotic MSRE",
               .series = {{.csv = "parameter_studies.csv", .x = "alpha", .y = "plotted",
                           .label = "", .where = {"learner=etdb", "lambda=" + lam0},
                           .split_by = "curve"},
                          {.csv = "parameter_studies.csv", .x = "alpha", .y = "plotted",
                           .label = "", .where = {"learner=td", "lambda=" + lam0},
                           .split_by = "curve", .style = "dashed"},
                          {.csv = "parameter_studies.csv", .x = "alpha", .y = "plotted",
                           .label = "", .where = {"learner=etd", "lambda=" + lam0},
                           .split_by = "curve", .style = "dashed"}},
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

void write_findings(const Study& s, const ExperimentResult& r, Report& report) {
  const double lam0 = s.lambdas.front(), lamx = s.lambdas.back();
  auto n = [&](const std::string& name) { return r.number(name); };
  auto rank = [&](const char* l, double lam) { return n(key(l, lam) + "_rank"); };
  report.heading("Findings, the thesis' and ours");
  Table t({"the thesis / the AAMAS paper", "ours"});
  t.add({"lambda = 0: GTD(0) converged to a lower asymptotic error and was faster (AAMAS 5); "
         "GTD, ETD(lambda, beta) and proximal GTD reached a lower error than the others "
         "(thesis 8.5)",
         fmt::format("ranks at lambda = {} (1 = lowest of {}): gtd {}, etdb {}, pgtd {}; "
                     "ranking: {}",
                     lam0, s.learners.size(), rank("gtd", lam0), rank("etdb", lam0),
                     rank("pgtd", lam0), ranking(s, 0))});
  t.add({"lambda = 0: all methods performed similarly in asymptotic error (AAMAS 5)",
         fmt::format("(worst - best) / best = {:.3f} at lambda = {}", n(fmt::format("lambda{}_spread", lam0)),
                     lam0)});
  if (s.lambdas.size() > 1) {
    t.add({"the methods performed more similarly as lambda got larger (AAMAS 5)",
           fmt::format("(worst - best) / best = {:.3f} at lambda = {}, {:.3f} at lambda = {}",
                       n(fmt::format("lambda{}_spread", lam0)), lam0,
                       n(fmt::format("lambda{}_spread", lamx)), lamx)});
    t.add({"lambda = 0.95: ABTD(zeta) and GTD(lambda) outperformed the others, ABTD faster "
           "(thesis 8.5)",
           fmt::format("ranks at lambda = {}: abtd {}, gtd {}; ranking: {}", lamx,
                       rank("abtd", lamx), rank("gtd", lamx), ranking(s, s.lambdas.size() - 1))});
    t.add({"ETD(lambda) reached the same error for all lambda; the other methods worked better "
           "with traces (AAMAS 5, figure 8)",
           fmt::format("best MSRE at lambda {} -> {}: etd {:.4f} -> {:.4f}, td {:.4f} -> {:.4f}, "
                       "gtd {:.4f} -> {:.4f}, abtd {:.4f} -> {:.4f}",
                       lam0, lamx, n(key("etd", lam0) + "_asymptotic_msre"),
                       n(key("etd", lamx) + "_asymptotic_msre"),
                       n(key("td", lam0) + "_asymptotic_msre"),
                       n(key("td", lamx) + "_asymptotic_msre"),
                       n(key("gtd", lam0) + "_asymptotic_msre"),
                       n(key("gtd", lamx) + "_asymptotic_msre"),
                       n(key("abtd", lam0) + "_asymptotic_msre"),
                       n(key("abtd", lamx) + "_asymptotic_msre"))});
    t.add({"GTD and HTD were robust to the second step size, more so as lambda grew; GTD2 was "
           "more sensitive (AAMAS 5, thesis figure 8.8)",
           fmt::format("spread of the best MSRE over eta, lambda {} / {}: gtd {:.3f} / {:.3f}, "
                       "htd {:.3f} / {:.3f}, gtd2 {:.3f} / {:.3f}",
                       lam0, lamx, n(key("gtd", lam0) + "_eta_spread"),
                       n(key("gtd", lamx) + "_eta_spread"), n(key("htd", lam0) + "_eta_spread"),
                       n(key("htd", lamx) + "_eta_spread"), n(key("gtd2", lam0) + "_eta_spread"),
                       n(key("gtd2", lamx) + "_eta_spread"))});
    t.add({"ABTD converged for a wider range of step sizes than TD at high lambda (AAMAS 5, "
           "thesis figure 8.7)",
           fmt::format("converging step sizes at lambda = {}: abtd {}, td {}", lamx,
                       n(key("abtd", lamx) + "_converging_alphas"),
                       n(key("td", lamx) + "_converging_alphas"))});
  }
  t.add({"ETD(0) converged only with much smaller step sizes, but still performed well; beta "
         "made ETD(0, beta) less sensitive to the step size (AAMAS 5)",
         fmt::format("best alpha at lambda = {}: etd {:.3g}, td {:.3g}, etdb {:.3g}; converging "
                     "step sizes: etd {}, etdb {}, td {}",
                     lam0, n(key("etd", lam0) + "_best_alpha"), n(key("td", lam0) + "_best_alpha"),
                     n(key("etdb", lam0) + "_best_alpha"),
                     n(key("etd", lam0) + "_converging_alphas"),
                     n(key("etdb", lam0) + "_converging_alphas"),
                     n(key("td", lam0) + "_converging_alphas"))});
  t.add({"TD(0), HTD(0) and ABTD(0) had the best sensitivity to the step size but a higher "
         "error (AAMAS 5)",
         fmt::format("converging step sizes at lambda = {}: td {}, htd {}, abtd {}, gtd {}, "
                     "gtd2 {}, pgtd {}, pgtd2 {}, etd {}, etdb {}, ptd {}",
                     lam0, n(key("td", lam0) + "_converging_alphas"),
                     n(key("htd", lam0) + "_converging_alphas"),
                     n(key("abtd", lam0) + "_converging_alphas"),
                     n(key("gtd", lam0) + "_converging_alphas"),
                     n(key("gtd2", lam0) + "_converging_alphas"),
                     n(key("pgtd", lam0) + "_converging_alphas"),
                     n(key("pgtd2", lam0) + "_converging_alphas"),
                     n(key("etd", lam0) + "_converging_alphas"),
                     n(key("etdb", lam0) + "_converging_alphas"),
                     n(key("ptd", lam0) + "_converging_alphas"))});
  std::string betas;
  for (double beta : values_of(s, "etdb", "beta"))
    betas += fmt::format("{}beta {}: {}", betas.empty() ? "" : ", ", beta,
                         n(fmt::format("{}_beta{}_converging_alphas", key("etdb", lam0), beta)));
  t.add({"ETD(lambda, beta): the bigger beta, the smaller the range of step sizes that "
         "converged (thesis figure 8.9)",
         fmt::format("converging step sizes at lambda = {}: {}", lam0, betas)});
  report.table(t, 100);
  report.text(
      "A step size \"converges\" when its best setting did not diverge in any run and ends below "
      "the MSRE of predicting 0 everywhere (w = 0). Every number is in `best_settings.csv`, "
      "`step_size_sensitivity.csv`, `lambda_sensitivity.csv` and `parameter_studies.csv`.");
}

void write_method(const ExperimentOptions& options, const SweepSpec& spec, Report& report) {
  report.text(
      "Rafiee's thesis, chapter 8 (and Rafiee, Ghiassian, White and Sutton 2019, section 5): a "
      "Kobuki wandering a wooden pen asks \"if I go forward, how close am I to bumping into "
      "something?\" and ten off-policy learners answer it from 50 random camera pixels. The "
      "question and features are `examples/experiments/thesis_collision.toml`; the grid is "
      "`examples/sweeps/thesis-collision.toml` (`sweep/sweep.toml` holds what ran). "
      "docs/experiments/thesis-collision.md describes it all.");
  report.heading("What the thesis did, and what we do");
  Table t({"", "thesis (section)", "here"});
  t.add({"question", "target forward; cumulant 1 when a bumper is on; gamma 0.97, 0 at a bump (8.2)",
         "the same, from the horde file"});
  t.add({"features", "50 random RGB pixels of the 640 x 480 camera, each of the 150 numbers tile "
         "coded with 8 tilings of 4 tiles, tiles3 IHT of 9,600 (8.3)",
         "50 random pixels (seed 2018) of a 20 x 15 ray-cast camera, the same tile coding: "
         "1,200 of 9,600 features active"});
  t.add({"behaviour", "forward 0.9, turn left 0.1 (8.3)",
         "the same; after a bump the robot turns left in place for U(25, 50) steps, not learned "
         "from (ours: the thesis does not say what the robot did at a wall)"});
  t.add({"phases", "learning data; excursion with probability 0.01 per step: 100 target steps; "
         "recovery U(100, 200) behaviour steps (8.4, figure 8.2)",
         "the same; an excursion stops at its first bump (its return is then known)"});
  t.add({"runs", "30 runs of 150 excursions (8.4)",
         fmt::format("{} runs of {} excursions{}", spec.runs,
                     options.quick ? kQuickExcursions : kExcursions,
                     options.quick ? " (quick mode)" : "")});
  t.add({"learning", "the 150 learning streams concatenated, learned offline (8.4)",
         "the same; traces reset at each stream's start (gamma_t = 0)"});
  t.add({"evaluation", "MSRE over the 150 (state, return) samples at every step; asymptotic = "
         "the mean over the last 100 steps, over 30 runs (8.4, 8.5)",
         "MSRE every 150 steps (every 10 in quick mode) and before learning; asymptotic = the "
         "last point (the last 150 steps), mean over runs"});
  t.add({"grid", "alpha = 0.1 * 2^x / 8, x = -13..3 (thesis) or -10..5 (AAMAS); eta = 2^-5..2^1; "
         "lambda, zeta in {0, .2, .4, .6, .8, .9, .95, 1}; beta in {0, .2, .4, .6, .8, .9, .97, 1}",
         "the default sweep's reduced grid (sweep/sweep.toml); "
         "examples/sweeps/thesis-collision-full.toml has the papers' whole grid"});
  report.table(t);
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

  Result<Report> made = Report::create(options.out_dir, "Collision prediction on the Kobuki "
                                                         "(thesis chapter 8)");
  if (!made.ok()) return made.status();
  Report& report = made.value();
  write_method(options, spec, report);
  if (Status s = write_tables(study, summaries, report); !s.ok()) return s;
  report.heading("Figures");
  declare_plots(study, report);
  result.wall_seconds = seconds_since(t0);
  write_findings(study, result, report);
  report.heading("Simplifications and cost");
  report.text(fmt::format(
      "The Kobuki, its pen and camera are a MuJoCo simulation (docs/robots/kobuki.md); the camera "
      "is ray cast at 20 x 15 because the image costs most of the simulation "
      "({:.0f} simulated steps per second per thread here, {:.0f} % of them the bump "
      "reflex's turns). Wall time: {:.0f} s ({:.0f} s simulating the runs' data, {:.0f} s for "
      "the {} cells of the sweep; threads: {}). The sweep's own report, tables and plots are "
      "in `sweep/`.",
      result.number("simulated_steps_per_second"), 100.0 * result.number("reflex_step_fraction"),
      result.wall_seconds, data_seconds, swept.value().wall_seconds, swept.value().cells,
      threads));
  if (Status s = report.finish(options.plots); !s.ok()) return s;
  result.wall_seconds = seconds_since(t0);
  return result;
}

}  // namespace collision

SweepTask collision_task() {
  SweepTask t;
  t.name = std::string(collision::kName);
  t.description =
      "Kobuki collision prediction from 50 camera pixels, MSRE over 150 excursions "
      "(Rafiee 2018, chapter 8)";
  t.x_name = "step";
  t.metrics = {"msre"};
  t.lower_is_better = true;
  // "we computed the average of the error for the last 100 time steps of
  // each run": about the last 1 % of ~15,000 steps, one evaluation point.
  t.tail_fraction = 0.01;
  t.prepare = collision::prepare_run;
  t.evaluate = collision::evaluate_cell;
  return t;
}

Result<ExperimentResult> run_thesis_collision(const ExperimentOptions& options) {
  return collision::run_experiment(options);
}

}  // namespace horde::experiments
