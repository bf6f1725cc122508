// thesis-collision: one run of data, recorded as the thesis did (figure 8.2):
// learning-data collection under the behaviour, an excursion under the
// target policy that measures one evaluation sample, and a recovery.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>

#include "experiments/collision/collision.h"
#include "experiments/common.h"
#include "experiments/robot_question.h"
#include "horde/features/feature_set.h"
#include "horde/robots/robot.h"
#include "horde/util/random.h"

namespace horde::experiments::collision {

double excursion_return(std::span<const double> signal, std::span<const double> gamma) {
  double g = 0.0, discount = 1.0;
  for (std::size_t k = 0; k < signal.size() && discount != 0.0; ++k) {
    g += discount * signal[k];
    discount *= gamma[k];
  }
  return g;
}

std::vector<std::pair<int, int>> random_pixels(std::uint64_t seed, int width, int height,
                                               std::size_t n) {
  std::vector<int> cells(static_cast<std::size_t>(width * height));
  for (std::size_t i = 0; i < cells.size(); ++i) cells[i] = static_cast<int>(i);
  Random rng(seed);
  n = std::min(n, cells.size());
  for (std::size_t i = 0; i < n; ++i) std::swap(cells[i], cells[rng.integer(i, cells.size() - 1)]);
  std::vector<int> chosen(cells.begin(), cells.begin() + static_cast<std::ptrdiff_t>(n));
  std::sort(chosen.begin(), chosen.end());
  std::vector<std::pair<int, int>> out;
  for (int c : chosen) out.emplace_back(c / width, c % width);
  return out;
}

namespace {

// ---- the question, from the horde file -----------------------------------------

// What the horde file asks, resolved against the Kobuki's sensors and actions.
struct Question {
  HordeSpec spec;
  std::size_t demon = 0;                  // the one prediction demon
  std::size_t feature_set = 0;            // its feature set
  std::vector<std::size_t> robot_action;  // (spec actions): the Kobuki's index
  std::vector<double> b;                  // (spec actions): the behaviour policy
  std::vector<double> pi;                 // (spec actions): the target policy
  double lambda = 0.0;                    // the demon's lambda, for cells that give none
  // The reflex reads the bumpers and turns left (robot indices).
  std::size_t bump_left = 0;
  std::size_t bump_right = 0;
  std::size_t turn_left = 0;
};

Result<std::size_t> robot_sensor(const RobotInfo& info, std::string_view name) {
  for (std::size_t i = 0; i < info.sensors.size(); ++i)
    if (info.sensors[i].name == name) return i;
  return Status::InvalidArgument(
      fmt::format("{}: the Kobuki (camera {}) has no sensor \"{}\"", kHordeFile, kCamera, name));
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
  Result<std::vector<std::size_t>> mapped = robot_actions(kHordeFile, s, actions);
  if (!mapped.ok()) return mapped.status();
  q.robot_action = std::move(mapped).value();
  Result<std::size_t> bl = robot_sensor(info, "bump_left");
  Result<std::size_t> br = robot_sensor(info, "bump_right");
  if (!bl.ok()) return bl.status();
  if (!br.ok()) return br.status();
  const auto tl = std::find(actions.actions.begin(), actions.actions.end(), "turn_left");
  if (tl == actions.actions.end())
    return Status::InvalidArgument(
        fmt::format("{}: the Kobuki has no action \"turn_left\"", kHordeFile));
  q.bump_left = bl.value();
  q.bump_right = br.value();
  q.turn_left = static_cast<std::size_t>(tl - actions.actions.begin());
  return q;
}

// Drives the Kobuki through the three phases and records what the learners
// and the evaluation need.
class Collector {
 public:
  Collector(const Question& q, Robot& robot, RobotQuestion& question, FeatureSet& features,
            std::uint64_t seed, RunData& out)
      : q_(q),
        robot_(robot),
        question_(question),
        features_(features),
        rng_(seed ^ 0xc0111510ULL),
        out_(out),
        readings_(robot.info().sensors.size()),
        x_(features.make_vector()) {}

  Status run(std::size_t excursions) {
    if (Status s = observe(); !s.ok()) return s;
    if (Status s = reflex_if_bumped(); !s.ok()) return s;
    for (std::size_t e = 0; e < excursions; ++e) {
      cycle_ = {};
      if (Status s = learning_phase(); !s.ok()) return s;
      if (Status s = excursion_phase(); !s.ok()) return s;
      if (Status s = recovery_phase(); !s.ok()) return s;
      out_.cycles.push_back(cycle_);
    }
    return Status::Ok();
  }

 private:
  Status observe() {
    robot_.observe(readings_);
    return question_.observe(readings_);
  }
  bool bumped() const { return readings_[q_.bump_left] > 0.0 || readings_[q_.bump_right] > 0.0; }
  Status step(std::size_t robot_action) {
    robot_.step(robot_action);
    ++out_.simulated_steps;
    return observe();
  }
  // x of the current state, appended to the recorded states; its index.
  std::uint32_t record_state() {
    features_.compute(question_.signals(), &x_);
    const std::span<const FeatureIndex> idx = x_.indices();
    out_.indices.insert(out_.indices.end(), idx.begin(), idx.end());
    out_.offsets.push_back(out_.indices.size());
    return static_cast<std::uint32_t>(out_.states() - 1);
  }
  // The bump-and-turn reflex (see kReflexMin): never learned from.
  Status reflex_if_bumped() {
    while (bumped()) {
      ++cycle_.bumps;
      const auto n = static_cast<int>(rng_.integer(kReflexMin, kReflexMax));
      for (int k = 0; k < n; ++k)
        if (Status s = step(q_.turn_left); !s.ok()) return s;
      cycle_.reflex += static_cast<std::size_t>(n);
    }
    return Status::Ok();
  }

  // Learning-data collection: behaviour-policy transitions, recorded, until
  // an excursion starts (probability 0.01 at each step). A bump ends the
  // stream (gamma = 0); after the reflex a new stream starts.
  Status learning_phase() {
    std::uint32_t s = record_state();
    bool first = true;
    while (rng_.uniform() >= kExcursionProbability) {
      const std::size_t a = rng_.pick(q_.b);
      if (Status st = step(q_.robot_action[a]); !st.ok()) return st;
      out_.steps.push_back({.state = s,
                            .action = static_cast<std::uint32_t>(a),
                            .first = first,
                            .cumulant = question_.cumulant(),
                            .terminal = question_.terminal(),
                            .gamma_tp1 = question_.gamma()});
      ++cycle_.learning;
      s = record_state();
      first = false;
      if (bumped()) {
        if (Status st = reflex_if_bumped(); !st.ok()) return st;
        s = record_state();
        first = true;
      }
    }
    // The excursion starts from the last recorded state: its sample.
    out_.samples.push_back({.state = s, .ret = 0.0});
    return Status::Ok();
  }

  // The excursion: the target policy until the return is known (a bump,
  // gamma = 0) or for 100 steps; the return of its start state.
  Status excursion_phase() {
    std::vector<double> signal, gamma;
    double discount = 1.0;
    for (int k = 1; k <= kExcursionSteps && discount != 0.0; ++k) {
      if (Status s = step(q_.robot_action[rng_.pick(q_.pi)]); !s.ok()) return s;
      const double g = question_.gamma();
      signal.push_back(question_.cumulant() + (1.0 - g) * question_.terminal());
      gamma.push_back(g);
      discount *= g;
      ++cycle_.excursion;
      if (cycle_.first_bump == 0 && bumped()) cycle_.first_bump = static_cast<std::size_t>(k);
    }
    out_.samples.back().ret = excursion_return(signal, gamma);
    return reflex_if_bumped();
  }

  // Recovery: the behaviour policy for U(100, 200) steps, not recorded, to
  // come back to the behaviour's distribution.
  Status recovery_phase() {
    const auto n = static_cast<int>(rng_.integer(kRecoveryMin, kRecoveryMax));
    for (int k = 0; k < n; ++k) {
      if (Status s = step(q_.robot_action[rng_.pick(q_.b)]); !s.ok()) return s;
      if (Status s = reflex_if_bumped(); !s.ok()) return s;
    }
    cycle_.recovery = static_cast<std::size_t>(n);
    return Status::Ok();
  }

  const Question& q_;
  Robot& robot_;
  RobotQuestion& question_;
  FeatureSet& features_;
  Random rng_;
  RunData& out_;
  std::vector<double> readings_;  // (robot sensors)
  SparseVector x_;
  RunData::Cycle cycle_;
};

}  // namespace

Result<std::shared_ptr<const RunData>> prepare_data(std::uint64_t seed, std::size_t excursions) {
  RobotOptions ro{.seed = seed, .settings = {{"camera", std::string(kCamera)}}};
  Result<std::unique_ptr<Robot>> robot = make_robot("kobuki", ro);
  if (!robot.ok()) return robot.status();
  Robot& r = *robot.value();
  Result<Question> q = load_question(r.info(), r.action_set());
  if (!q.ok()) return q.status();
  Result<std::unique_ptr<RobotQuestion>> question =
      RobotQuestion::create(kHordeFile, q.value().spec, q.value().demon, r.info());
  if (!question.ok()) return question.status();
  Result<FeatureSet> fs =
      FeatureSet::create(q.value().spec.feature_sets[q.value().feature_set].config);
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
  Collector collector(q.value(), r, *question.value(), fs.value(), seed, *data);
  if (Status s = collector.run(excursions); !s.ok()) return s;
  return std::shared_ptr<const RunData>(std::move(data));
}

Result<std::shared_ptr<const SweepRunData>> prepare_run(std::size_t /*run*/, std::uint64_t seed,
                                                        bool quick) {
  return prepare_excursions(seed, quick ? kQuickExcursions : kExcursions);
}

Result<std::shared_ptr<const SweepRunData>> prepare_excursions(std::uint64_t seed,
                                                               std::size_t excursions) {
  Result<std::shared_ptr<const RunData>> d = prepare_data(seed, excursions);
  if (!d.ok()) return d.status();
  return std::shared_ptr<const SweepRunData>(d.value());
}

// ---- views for the tests ----------------------------------------------------------

std::vector<std::array<std::size_t, 6>> run_cycles(const SweepRunData& data) {
  std::vector<std::array<std::size_t, 6>> out;
  for (const RunData::Cycle& c : dynamic_cast<const RunData&>(data).cycles)
    out.push_back({c.learning, c.excursion, c.recovery, c.reflex, c.bumps, c.first_bump});
  return out;
}

std::vector<double> sample_returns(const SweepRunData& data) {
  std::vector<double> out;
  for (const RunData::Sample& s : dynamic_cast<const RunData&>(data).samples) out.push_back(s.ret);
  return out;
}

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

std::size_t learning_steps(const SweepRunData& data) {
  return dynamic_cast<const RunData&>(data).steps.size();
}

}  // namespace horde::experiments::collision
