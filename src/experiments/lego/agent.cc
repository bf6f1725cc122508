// lego-light-seeker: the agent of the paper, built from the shipped horde
// file, and Table 1's hand-coded weights.
#include <fmt/format.h>

#include <algorithm>
#include <utility>
#include <variant>

#include "experiments/common.h"
#include "experiments/lego/lego.h"
#include "horde/learners/control_registry.h"
#include "horde/util/argmax.h"

namespace horde::experiments::lego {
namespace {

// Table 1: the hand-coded weights, one row per action (Forward,
// Left/forward, Right/forward, Left, Right), one column per reading (Left,
// Middle, Right).
constexpr double kHandCoded[kActions][kReadings] = {
    {0.1, 0.8, 0.1}, {0.6, 0.3, 0.1}, {0.1, 0.3, 0.6}, {0.6, 0.2, 0.2}, {0.2, 0.2, 0.6}};

// For each of the agent's state features j (the horde file's order), the
// column of Table 1 (0 Left, 1 Middle, 2 Right) of its reading.
std::vector<std::size_t> table1_columns(const Question& q) {
  const auto& cfg = std::get<SignalFeaturesConfig>(
      q.spec.feature_sets[q.demon().feature_set].config.components[0]);
  std::vector<std::size_t> column(cfg.indices.size(), 0);
  for (std::size_t j = 0; j < cfg.indices.size(); ++j)
    for (std::size_t c = 0; c < kReadings; ++c)
      if (cfg.indices[j] == q.readings[c]) column[j] = c;
  return column;
}

}  // namespace

Result<Question> read_question(const RobotInfo& robot) {
  Result<HordeSpec> spec = shipped_horde(kHordeFile);
  if (!spec.ok()) return spec.status();
  Question q;
  q.spec = std::move(spec).value();
  const HordeSpec& s = q.spec;
  auto bad = [](std::string_view what) {
    return Status::InvalidArgument(fmt::format("{}: {}", kHordeFile, what));
  };
  if (s.demons.size() != 1 || s.demons[0].kind != DemonSpec::Kind::kControl)
    return bad("expected one [[control]] demon");
  if (s.actions.size() != kActions) return bad("expected the five actions of the seek set");
  if (s.behaviour == kNone || s.policies[s.behaviour].kind != PolicySpec::Kind::kEpsilonGreedy)
    return bad("the behaviour must be an epsilon-greedy policy of the demon");
  q.epsilon = s.policies[s.behaviour].epsilon;
  const DemonSpec& d = q.demon();
  if (d.gamma.kind != Expression::Kind::kConstant) return bad("gamma must be a constant");
  q.gamma = d.gamma.value;
  if (d.cumulant.kind != Expression::Kind::kSignal)
    return bad("the cumulant must be a light reading");
  for (const SignalSpec& sig : s.signals) {
    if (sig.derived()) return bad("derived signals are not read by this experiment");
    if (std::none_of(robot.sensors.begin(), robot.sensors.end(),
                     [&](const SensorInfo& i) { return i.name == sig.sensor; }))
      return bad(fmt::format("the lego robot has no sensor \"{}\"", sig.sensor));
  }
  const char* names[] = {"light_left", "light_forward", "light_right", "at_goal", "manual_reset"};
  std::array<std::size_t, 5> idx{};
  for (std::size_t k = 0; k < 5; ++k) {
    idx[k] = s.find_signal(names[k]);
    if (idx[k] == kNone) return bad(fmt::format("no signal \"{}\"", names[k]));
  }
  q.readings = {idx[0], idx[1], idx[2]};
  q.at_goal = idx[3];
  q.manual_reset = idx[4];
  return q;
}

Result<LinearAgent> LinearAgent::create(const Question& q) {
  const FeatureSetSpec& fs_spec = q.spec.feature_sets[q.demon().feature_set];
  Result<FeatureSet> fs = FeatureSet::create(fs_spec.config);
  if (!fs.ok()) return fs.status();
  std::array<std::optional<StateActionFeatures>, 2> phi;
  for (std::optional<StateActionFeatures>& slot : phi) {
    Result<StateActionFeatures> made =
        StateActionFeatures::create(fs.value(), fs_spec.shared, q.spec.actions.size());
    if (!made.ok()) return made.status();
    slot.emplace(std::move(made).value());
  }
  auto learner =
      make_control_learner<double>(q.demon().learner, phi[0]->size(), q.spec.actions.size());
  if (!learner.ok()) return learner.status();
  return LinearAgent(std::move(fs).value(), std::move(phi), std::move(learner).value());
}

LinearAgent::LinearAgent(FeatureSet fs, std::array<std::optional<StateActionFeatures>, 2> phi,
                         std::unique_ptr<ControlLearner<double>> learner)
    : fs_(std::move(fs)),
      phi_(std::move(phi)),
      learner_(std::move(learner)),
      x_(fs_.make_vector()) {}

std::vector<double> LinearAgent::weights() const {
  std::vector<double> w(n_weights());
  learner_->w().copy_demon(0, std::span<double>(w));
  return w;
}

void LinearAgent::set_weights(std::span<const double> w) { learner_->w().set_demon<double>(0, w); }

std::span<const SparseView> LinearAgent::features(std::span<const double> signals,
                                                  std::size_t slot) {
  fs_.compute(signals, &x_);
  phi_[slot]->stack(x_.view());
  return phi_[slot]->phis();
}

void LinearAgent::learn(std::span<const SparseView> phi_t, std::size_t a_t, double r_tp1,
                        std::span<const SparseView> phi_tp1, double gamma_tp1) {
  const ActionTransition t{
      .phi_t = phi_t, .a_t = a_t, .phi_tp1 = phi_tp1, .gamma_t = 1.0, .gamma_tp1 = gamma_tp1};
  learner_->update(t, r_tp1);
}

std::vector<double> from_table1(const Question& q, std::span<const double> t) {
  const std::vector<std::size_t> column = table1_columns(q);
  std::vector<double> w(kActions * column.size());
  for (std::size_t a = 0; a < kActions; ++a)
    for (std::size_t j = 0; j < column.size(); ++j)
      w[a * column.size() + j] = t[a * kReadings + column[j]];
  return w;
}

std::vector<double> to_table1(const Question& q, std::span<const double> w) {
  const std::vector<std::size_t> column = table1_columns(q);
  std::vector<double> t(kActions * kReadings, 0.0);
  for (std::size_t a = 0; a < kActions; ++a)
    for (std::size_t j = 0; j < column.size(); ++j)
      t[a * kReadings + column[j]] = w[a * column.size() + j];
  return t;
}

std::vector<double> hand_coded_weights(const Question& q) {
  std::vector<double> t;
  for (const auto& row : kHandCoded) t.insert(t.end(), std::begin(row), std::end(row));
  return from_table1(q, t);
}

std::size_t hand_coded_action(std::span<const double> left_middle_right) {
  std::array<double, kActions> q{};
  for (std::size_t a = 0; a < kActions; ++a)
    for (std::size_t c = 0; c < kReadings; ++c) q[a] += kHandCoded[a][c] * left_middle_right[c];
  return argmax(q);
}

Result<std::vector<double>> q_learning_step(std::span<const double> w, std::span<const double> s_t,
                                            std::size_t a_t, double r_tp1,
                                            std::span<const double> s_tp1, double gamma_tp1) {
  Result<std::unique_ptr<Robot>> robot = make_robot("lego", RobotOptions{});
  if (!robot.ok()) return robot.status();
  Result<Question> q = read_question(robot.value()->info());
  if (!q.ok()) return q.status();
  Result<LinearAgent> agent = LinearAgent::create(q.value());
  if (!agent.ok()) return agent.status();
  LinearAgent& ag = agent.value();
  ag.set_weights(from_table1(q.value(), w));
  auto signals = [&](std::span<const double> s) {
    std::vector<double> v(q.value().spec.signals.size(), 0.0);
    for (std::size_t c = 0; c < kReadings; ++c) v[q.value().readings[c]] = s[c];
    return v;
  };
  const std::span<const SparseView> phi_t = ag.features(signals(s_t), 0);
  const std::span<const SparseView> phi_tp1 = ag.features(signals(s_tp1), 1);
  ag.learn(phi_t, a_t, r_tp1, phi_tp1, gamma_tp1);
  return to_table1(q.value(), ag.weights());
}

}  // namespace horde::experiments::lego
