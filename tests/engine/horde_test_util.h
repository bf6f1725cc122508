// Hordes built in code for the engine's tests, and a seeded random
// sensorimotor stream to feed them. Header-only.
#ifndef HORDE_TESTS_ENGINE_HORDE_TEST_UTIL_H_
#define HORDE_TESTS_ENGINE_HORDE_TEST_UTIL_H_

#include <cmath>
#include <cstddef>
#include <random>
#include <string>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/questions/horde_spec.h"

namespace horde::testing {

// A horde with n_sensors sensors s0.., n_actions actions a0.., a uniform
// behaviour "mu" (policy 0), a deterministic policy "always_a<k>" for each
// action (policies 1..n_actions), and one feature set "tiles": 4 independent
// tilings of 4 tiles per sensor (tiles3 IHT) and a bias. No demons yet.
inline HordeSpec BaseSpec(std::size_t n_sensors, std::size_t n_actions) {
  HordeSpec s;
  s.time_step = 0.1;
  for (std::size_t i = 0; i < n_sensors; ++i) {
    SignalSpec sig;
    sig.name = "s" + std::to_string(i);
    sig.sensor = sig.name;
    s.signals.push_back(sig);
  }
  for (std::size_t a = 0; a < n_actions; ++a) s.actions.push_back("a" + std::to_string(a));
  PolicySpec mu;
  mu.name = "mu";
  mu.kind = PolicySpec::Kind::kFixed;
  mu.probabilities.assign(n_actions, 1.0 / static_cast<double>(n_actions));
  s.policies.push_back(mu);
  for (std::size_t a = 0; a < n_actions; ++a) {
    PolicySpec p;
    p.name = "always_a" + std::to_string(a);
    p.kind = PolicySpec::Kind::kFixed;
    p.probabilities.assign(n_actions, 0.0);
    p.probabilities[a] = 1.0;
    s.policies.push_back(p);
  }
  s.behaviour = 0;
  FeatureSetSpec fs;
  fs.name = "tiles";
  fs.config.num_inputs = n_sensors;
  TileCoderConfig tc;
  tc.name = "sensors";
  for (std::size_t i = 0; i < n_sensors; ++i)
    tc.inputs.push_back({.index = i, .min = 0.0, .max = 1.0, .tiles = 4});
  tc.num_tilings = 4;
  tc.layout = TilingLayout::kIndependent;
  fs.config.components.push_back(tc);
  fs.config.components.push_back(BiasConfig{});
  fs.shared = {false, true};
  s.feature_sets.push_back(fs);
  return s;
}

inline Expression Signal(const HordeSpec& s, std::size_t i) {
  Expression e;
  e.kind = Expression::Kind::kSignal;
  e.index = i;
  e.text = s.signals[i].name;
  return e;
}

inline Expression Formula(const HordeSpec& s, const std::string& text,
                          std::vector<std::size_t> signals) {
  Expression e;
  e.kind = Expression::Kind::kFormula;
  e.text = text;
  e.signals = std::move(signals);
  (void)s;
  return e;
}

// Appends a state-value demon predicting sensor `cumulant` under `policy`.
inline std::size_t AddDemon(HordeSpec* s, const std::string& name, const std::string& algorithm,
                            std::size_t cumulant, double gamma, double lambda, std::size_t policy,
                            LearnerParams params) {
  DemonSpec d;
  d.name = name;
  d.kind = DemonSpec::Kind::kPrediction;
  d.values = DemonSpec::Values::kState;
  d.policy = policy;
  d.feature_set = 0;
  d.cumulant = Signal(*s, cumulant);
  d.gamma = Expression::constant(gamma);
  d.lambda = Expression::constant(lambda);
  d.learner.algorithm = algorithm;
  d.learner.params = params;
  s->demons.push_back(d);
  s->demon_order.push_back(s->demons.size() - 1);
  return s->demons.size() - 1;
}

// A seeded stream: sensors random-walk in [0, 1]; actions uniform.
class RandomStream {
 public:
  RandomStream(std::size_t n_sensors, std::size_t n_actions, unsigned seed)
      : rng_(seed), x_(n_sensors, 0.5), n_actions_(n_actions) {}
  const std::vector<double>& next() {
    std::normal_distribution<double> step(0.0, 0.08);
    for (double& v : x_) v = std::clamp(v + step(rng_), 0.0, 1.0);
    return x_;
  }
  std::size_t action() {
    return std::uniform_int_distribution<std::size_t>(0, n_actions_ - 1)(rng_);
  }
  double b() const { return 1.0 / static_cast<double>(n_actions_); }

 private:
  std::mt19937 rng_;
  std::vector<double> x_;
  std::size_t n_actions_;
};

// Feeds `steps` observations and actions of the stream to a horde.
inline void Feed(Horde* h, RandomStream* s, std::size_t steps, ReturnSink* sink = nullptr) {
  for (std::size_t t = 0; t < steps; ++t) {
    h->observe(s->next(), sink);
    h->act(s->action(), s->b());
  }
}

}  // namespace horde::testing

#endif  // HORDE_TESTS_ENGINE_HORDE_TEST_UTIL_H_
