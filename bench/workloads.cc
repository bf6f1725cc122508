#include "bench/workloads.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "horde/learners/registry.h"

namespace horde {
namespace {

// A sensor channel and the signal that reads it.
SignalSpec sensor_signal(std::size_t i) {
  SignalSpec s;
  s.name = fmt::format("s{}", i);
  s.sensor = s.name;
  return s;
}

Expression signal_expression(const HordeSpec& spec, std::size_t i) {
  Expression e;
  e.kind = Expression::Kind::kSignal;
  e.index = i;
  e.text = spec.signals[i].name;
  return e;
}

PolicySpec fixed_policy(std::string name, std::vector<double> probabilities) {
  PolicySpec p;
  p.name = std::move(name);
  p.kind = PolicySpec::Kind::kFixed;
  p.probabilities = std::move(probabilities);
  return p;
}

// Every demon in file order; none reads another.
void finish(HordeSpec* spec, bool online_returns) {
  spec->demon_order.resize(spec->demons.size());
  for (std::size_t k = 0; k < spec->demons.size(); ++k) spec->demon_order[k] = k;
  spec->engine.online_returns = online_returns;
}

}  // namespace

HordeSpec nexting_spec(const NextingOptions& o) {
  assert(o.cumulants >= 1 && !o.gammas.empty());
  HordeSpec spec;
  const std::size_t n_sensors = std::max(kNextingCodedSensors, o.cumulants);
  for (std::size_t i = 0; i < n_sensors; ++i) spec.signals.push_back(sensor_signal(i));
  spec.actions = {"turn_slow", "turn", "turn_fast"};

  // 57 sensors x 8 tilings: 17 sensors with 13 tiles (14 reachable per
  // tiling), 40 with 12 (13 reachable): 8 x (17 x 14 + 40 x 13) = 6,064
  // features, 456 active, plus the bias: 6,065 and 457. Each coder has its
  // own exact IHT over its own index range, so active tiles never merge.
  FeatureSetSpec fs;
  fs.name = "nexting";
  fs.config.name = "nexting";
  fs.config.num_inputs = spec.signals.size();
  for (std::size_t i = 0; i < kNextingCodedSensors; ++i) {
    TileCoderConfig c;
    c.name = spec.signals[i].name;
    c.inputs = {TileInput{.index = i, .min = 0.0, .max = 1.0, .tiles = i < 17 ? 13 : 12}};
    c.num_tilings = 8;
    c.layout = TilingLayout::kJoint;
    c.backend = TileBackend::kIHT;
    c.memory_size = 0;  // exactly the reachable tiles
    fs.config.components.emplace_back(std::move(c));
  }
  fs.config.components.emplace_back(BiasConfig{.name = "bias"});
  fs.shared.assign(fs.config.components.size(), false);
  spec.feature_sets.push_back(std::move(fs));

  // Turning slowly half the time: every demon is on-policy.
  spec.policies.push_back(fixed_policy("behaviour", {0.25, 0.5, 0.25}));
  spec.behaviour = 0;

  LearnerSpec td;
  td.algorithm = "td";
  td.params.alpha = o.alpha / static_cast<double>(kNextingActive);
  for (std::size_t g = 0; g < o.gammas.size(); ++g) {
    for (std::size_t c = 0; c < o.cumulants; ++c) {
      DemonSpec d;
      d.name = fmt::format("t{}_s{}", g, c);
      d.policy = 0;
      d.feature_set = 0;
      d.cumulant = signal_expression(spec, c);
      d.gamma = Expression::constant(o.gammas[g]);
      d.lambda = Expression::constant(o.lambda);
      d.learner = td;
      d.returns = OffPolicyReturn::kOnPolicy;
      spec.demons.push_back(std::move(d));
    }
  }
  finish(&spec, o.online_returns);
  return spec;
}

HordeSpec scaling_spec(const ScalingOptions& o) {
  assert(o.policies >= 1 && o.policies <= o.demons && o.actions >= 2 && o.sensors >= 2);
  assert(o.active >= 1 && o.active <= o.features && !o.gammas.empty());
  HordeSpec spec;
  for (std::size_t i = 0; i < o.sensors; ++i) spec.signals.push_back(sensor_signal(i));
  for (std::size_t a = 0; a < o.actions; ++a) spec.actions.push_back(fmt::format("a{}", a));

  // `active` hashed components, each one tiling over two sensors jointly and
  // its own block of features (the first features % active blocks one
  // larger), so exactly `active` features are on in every state.
  FeatureSetSpec fs;
  fs.name = "hashed";
  fs.config.name = "hashed";
  fs.config.num_inputs = spec.signals.size();
  const std::size_t block = o.features / o.active, larger = o.features % o.active;
  for (std::size_t c = 0; c < o.active; ++c) {
    const std::size_t i = c % o.sensors;
    std::size_t j = (7 * c + 3) % o.sensors;
    if (j == i) j = (i + 1) % o.sensors;
    TileCoderConfig t;
    t.name = fmt::format("h{}", c);
    t.inputs = {TileInput{.index = i, .min = 0.0, .max = 1.0, .tiles = 8},
                TileInput{.index = j, .min = 0.0, .max = 1.0, .tiles = 8}};
    t.num_tilings = 1;
    t.layout = TilingLayout::kJoint;
    t.backend = TileBackend::kHashed;
    t.memory_size = block + (c < larger ? 1 : 0);
    t.hash_seed = c;
    fs.config.components.emplace_back(std::move(t));
  }
  fs.shared.assign(fs.config.components.size(), false);
  spec.feature_sets.push_back(std::move(fs));

  // Policy j always takes action j mod actions; the behaviour, last, is
  // uniform.
  for (std::size_t j = 0; j < o.policies; ++j) {
    std::vector<double> p(o.actions, 0.0);
    p[j % o.actions] = 1.0;
    spec.policies.push_back(fixed_policy(fmt::format("p{}", j), std::move(p)));
  }
  spec.policies.push_back(fixed_policy(
      "behaviour", std::vector<double>(o.actions, 1.0 / static_cast<double>(o.actions))));
  spec.behaviour = o.policies;

  LearnerSpec gtd;
  gtd.algorithm = "gtd";
  gtd.params.alpha = o.alpha / static_cast<double>(o.active);
  gtd.params.alpha_h = o.eta * gtd.params.alpha;
  const std::size_t per = o.demons / o.policies, more = o.demons % o.policies;
  for (std::size_t j = 0; j < o.policies; ++j) {
    const std::size_t n = per + (j < more ? 1 : 0);
    for (std::size_t m = 0; m < n; ++m) {
      DemonSpec d;
      d.name = fmt::format("p{}_d{}", j, m);
      d.policy = j;
      d.feature_set = 0;
      d.cumulant = signal_expression(spec, (27 * j + m) % o.sensors);
      d.gamma = Expression::constant(o.gammas[j % o.gammas.size()]);
      d.lambda = Expression::constant(o.lambda);
      d.learner = gtd;
      d.returns = OffPolicyReturn::kMatchedOnly;
      spec.demons.push_back(std::move(d));
    }
  }
  finish(&spec, o.online_returns);
  return spec;
}

// ---- SyntheticStream ---------------------------------------------------------

SyntheticStream::SyntheticStream(std::size_t n_sensors, std::size_t n_actions, std::uint64_t seed)
    : rng_(seed),
      n_actions_(n_actions),
      frequency_(n_sensors),
      phase_(n_sensors),
      noise_(n_sensors, 0.0),
      sensors_(n_sensors) {
  assert(n_actions >= 1);
  for (std::size_t i = 0; i < n_sensors; ++i) {
    frequency_[i] = 1.0 + std::floor(uniform() * 4.0);  // 1-4 bumps per turn
    phase_[i] = 2.0 * std::numbers::pi * uniform();
    noise_[i] = 2.0 * uniform() - 1.0;
  }
  heading_ = 2.0 * std::numbers::pi * uniform();
  for (std::size_t i = 0; i < n_sensors; ++i)
    sensors_[i] = 0.5 + 0.4 * std::sin(frequency_[i] * heading_ + phase_[i]) + 0.1 * noise_[i];
}

SyntheticStream::SyntheticStream(const HordeSpec& spec, std::uint64_t seed)
    : SyntheticStream(spec.sensor_signals().size(), spec.actions.size(), seed) {}

double SyntheticStream::uniform() {
  // splitmix64 (Steele, Lea & Flood 2014): exactly specified, so the stream
  // is the same with every standard library.
  std::uint64_t z = (rng_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

std::size_t SyntheticStream::act(std::span<const double> probs) {
  assert(probs.size() == n_actions_);
  const double u = uniform();
  double sum = 0.0;
  std::size_t a = n_actions_ - 1;
  for (std::size_t k = 0; k < n_actions_; ++k) {
    sum += probs[k];
    if (u < sum && probs[k] > 0.0) {
      a = k;
      break;
    }
  }
  while (probs[a] <= 0.0 && a > 0) --a;  // rounding left u past the last action
  step(a);
  return a;
}

void SyntheticStream::step(std::size_t action) {
  assert(action < n_actions_);
  // The action sets the turning speed, 0.05 to 0.15 radians per step; the
  // robot's inertia smooths it.
  const double target = n_actions_ == 1 ? 0.1
                                        : 0.05 + 0.1 * static_cast<double>(action) /
                                                     static_cast<double>(n_actions_ - 1);
  speed_ = 0.8 * speed_ + 0.2 * target;
  heading_ = std::fmod(heading_ + speed_, 2.0 * std::numbers::pi);
  for (std::size_t i = 0; i < sensors_.size(); ++i) {
    // AR(1) noise that stays in [-1, 1].
    noise_[i] = 0.9 * noise_[i] + 0.1 * (2.0 * uniform() - 1.0);
    sensors_[i] = 0.5 + 0.4 * std::sin(frequency_[i] * heading_ + phase_[i]) + 0.1 * noise_[i];
  }
}

// ---- PerDemonLearners --------------------------------------------------------

PerDemonLearners::~PerDemonLearners() = default;

Result<std::unique_ptr<PerDemonLearners>> PerDemonLearners::create(const HordeSpec& spec) {
  std::unique_ptr<PerDemonLearners> p(new PerDemonLearners());
  const std::vector<std::size_t> sensors = spec.sensor_signals();
  if (sensors.size() != spec.signals.size())
    return Status::InvalidArgument("per-demon learners: every signal must be a sensor");
  if (spec.behaviour >= spec.policies.size() ||
      spec.policies[spec.behaviour].kind != PolicySpec::Kind::kFixed)
    return Status::InvalidArgument("per-demon learners: the behaviour must be a fixed policy");
  for (const FeatureSetSpec& fs : spec.feature_sets) {
    Result<FeatureSet> made = FeatureSet::create(fs.config);
    if (!made.ok()) return made.status();
    p->feature_sets_.push_back(std::move(made).value());
    p->x_t_.push_back(p->feature_sets_.back().make_vector());
    p->x_tp1_.push_back(p->feature_sets_.back().make_vector());
  }
  const std::size_t n_actions = spec.actions.size();
  for (const DemonSpec& d : spec.demons) {
    auto bad = [&](const char* what) {
      return Status::InvalidArgument(
          fmt::format("per-demon learners: demon \"{}\": {}", d.name, what));
    };
    if (d.kind != DemonSpec::Kind::kPrediction || d.values != DemonSpec::Values::kState)
      return bad("must be a state-value prediction demon");
    if (d.policy >= spec.policies.size() ||
        spec.policies[d.policy].kind != PolicySpec::Kind::kFixed ||
        spec.policies[d.policy].probabilities.size() != n_actions)
      return bad("its target policy must be a fixed distribution over the actions");
    if (d.gamma.kind != Expression::Kind::kConstant || d.lambda.kind != Expression::Kind::kConstant)
      return bad("gamma and lambda must be constants");
    if (d.cumulant.kind != Expression::Kind::kSignal || d.cumulant.index >= spec.signals.size())
      return bad("its cumulant must be a sensor");
    if (d.terminal.kind != Expression::Kind::kConstant || d.terminal.value != 0.0)
      return bad("its terminal pseudo-reward must be 0");
    if (d.feature_set >= spec.feature_sets.size()) return bad("feature set out of range");
    const std::size_t n = p->feature_sets_[d.feature_set].size();
    Result<std::unique_ptr<PredictionLearner<float>>> made =
        make_prediction_learner<float>(d.learner, n, 1);
    if (!made.ok()) return made.status();
    const bool has_h = made.value()->has_h();
    p->learners_.push_back(std::move(made).value());
    // w (and h) in float, and the trace's slot table of one int32 per feature.
    p->memory_bytes_ += n * (sizeof(float) * (has_h ? 2 : 1) + sizeof(std::int32_t));
    const std::size_t pos = static_cast<std::size_t>(
        std::find(sensors.begin(), sensors.end(), d.cumulant.index) - sensors.begin());
    p->demons_.push_back(Demon{.feature_set = d.feature_set,
                               .cumulant = pos,
                               .gamma = d.gamma.value,
                               .lambda = d.lambda.value,
                               .pi = spec.policies[d.policy].probabilities});
  }
  p->values_.assign(spec.demons.size(), 0.0);
  return p;
}

void PerDemonLearners::observe(std::span<const double> sensors) {
  for (std::size_t f = 0; f < feature_sets_.size(); ++f) {
    std::swap(x_t_[f], x_tp1_[f]);
    feature_sets_[f].compute(sensors, &x_tp1_[f]);
  }
  const bool learn = has_state_ && acted_;
  for (std::size_t k = 0; k < learners_.size(); ++k) {
    const Demon& d = demons_[k];
    PredictionLearner<float>& learner = *learners_[k];
    const SparseView x_tp1 = x_tp1_[d.feature_set];
    if (learn) {
      const Transition t{.x_t = x_t_[d.feature_set],
                         .x_tp1 = x_tp1,
                         .gamma_t = d.gamma,
                         .gamma_tp1 = d.gamma,
                         .lambda = d.lambda,
                         .rho_t = d.pi[action_] / b_,
                         .pi_t = d.pi[action_],
                         .mu_t = b_};
      learner.update(t, sensors[d.cumulant], 0.0);
    }
    values_[k] = learner.value(x_tp1);
  }
  has_state_ = true;
  acted_ = false;
}

void PerDemonLearners::act(std::size_t action, double b) {
  assert(b > 0.0 && b <= 1.0);
  action_ = action;
  b_ = b;
  acted_ = true;
}

}  // namespace horde
