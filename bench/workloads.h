// The benchmark hordes of `horde bench` (docs/performance.md, "Horde
// benchmarks"), built in code as HordeSpecs, a seeded synthetic sensorimotor
// stream to feed them, and the design they are measured against: one
// independent learner object per demon, each with its own trace (RLPark's).
//
//   horde::HordeSpec spec = horde::nexting_spec({.cumulants = 10});  // 60 demons
//   horde::SyntheticStream stream(spec, /*seed=*/1);
//   auto engine = horde::Horde::create(spec).value();
//   std::vector<double> probs(spec.actions.size());
//   for (int t = 0; t < 100; ++t) {
//     engine->observe(stream.sensors());
//     engine->behaviour(probs);
//     const std::size_t a = stream.act(probs);   // draws A_t, moves the robot
//     engine->act(a, probs[a]);
//   }
//
// Both workloads are plain tile-coded, constant-gamma hordes, so every count
// below is exact by construction (tested):
//  - nexting (Modayil, White & Sutton 2014): TD(lambda) demons, one per
//    (timescale, cumulant), all on-policy (target = behaviour), over 6,065
//    binary features with 457 active: 57 sensors, each tile-coded by its own
//    TileCoder component (8 tilings, 12 or 13 tiles, an exact IHT, so no two
//    tiles ever share an index) over its own index range, plus a bias.
//  - scaling: GTD(lambda) demons spread over single-action target policies
//    (policy j always takes action j mod n_actions) under a uniformly random
//    behaviour, over 2^16 hashed binary features with exactly 500 active:
//    500 hashed one-tiling components, each over its own index range (one
//    tile per tiling, so hashing never merges two active tiles).
#ifndef HORDE_BENCH_WORKLOADS_H_
#define HORDE_BENCH_WORKLOADS_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "horde/features/feature_set.h"
#include "horde/features/sparse_vector.h"
#include "horde/learners/prediction_learner.h"
#include "horde/questions/horde_spec.h"
#include "horde/util/status.h"

namespace horde {

// The nexting workload's feature set: fixed, whatever the demon count.
inline constexpr std::size_t kNextingCodedSensors = 57;  // sensors 0..56 are tile coded
inline constexpr std::size_t kNextingFeatures = 6065;    // 57 coders (6,064) + bias
inline constexpr std::size_t kNextingActive = 457;       // 57 x 8 tilings + bias

struct NextingOptions {
  // Demons = gammas.size() x cumulants; the full workload is 6 x 1,000.
  // Cumulant c is sensor c, so the stream has max(57, cumulants) sensors.
  std::size_t cumulants = 1000;
  std::vector<double> gammas = {0.0, 0.8, 0.9, 0.95, 0.975, 0.9875};
  double lambda = 0.9;
  double alpha = 0.1;           // TD's step size is alpha / 457 (the active features)
  bool online_returns = false;  // the benchmark measures learning alone
};

// 6 x 1,000 TD(lambda) demons by default; demon (g, c) is index g * cumulants
// + c, named "t{g}_s{c}". One behaviour policy over 3 actions, which every
// demon also takes as its target.
// REQUIRES: cumulants >= 1, !gammas.empty().
HordeSpec nexting_spec(const NextingOptions& options = {});

struct ScalingOptions {
  std::size_t demons = 8000;
  std::size_t policies = 300;  // demons are dealt out as evenly as possible
  std::size_t actions = 5;     // the behaviour is uniform over them
  std::size_t sensors = 100;   // cumulant m of policy j is sensor (27 j + m) mod sensors
  std::size_t active = 500;    // hashed one-tiling components
  std::size_t features = std::size_t{1} << 16;
  // Policy j's demons all have gamma = gammas[j mod gammas.size()] and the
  // same lambda and learner, so the engine gives each policy one trace.
  std::vector<double> gammas = {0.8, 0.9, 0.95};
  double lambda = 0.9;
  double alpha = 0.1;  // GTD's alpha is alpha / active
  double eta = 0.1;    // alpha_h = eta * alpha / active
  bool online_returns = false;
};

// 8,000 GTD(lambda) demons about 300 single-action policies by default,
// policy-major: the demons of policy j are contiguous, named "p{j}_d{m}".
// REQUIRES: 1 <= policies <= demons, actions >= 2, sensors >= 2,
// 1 <= active <= features.
HordeSpec scaling_spec(const ScalingOptions& options = {});

// A seeded synthetic robot, deterministic for a seed on a given machine: a
// heading and a speed driven by the actions, and sensors that are smooth
// functions of the heading (light and distance sensors seen while turning)
// plus slowly varying noise, every reading in [0, 1]. Built from a spec it
// has one reading per sensor of spec.sensor_signals(), in that order (the
// order Horde::observe reads).
class SyntheticStream {
 public:
  SyntheticStream(std::size_t n_sensors, std::size_t n_actions, std::uint64_t seed);
  SyntheticStream(const HordeSpec& spec, std::uint64_t seed);

  std::size_t n_sensors() const { return sensors_.size(); }
  std::size_t n_actions() const { return n_actions_; }
  // The readings of the current state S_t.
  std::span<const double> sensors() const { return sensors_; }

  // Draws A_t from `probs` (b(.|S_t), summing to 1), then moves to S_{t+1}:
  // sensors() changes. Returns A_t. Allocates nothing.
  // REQUIRES: probs.size() == n_actions().
  std::size_t act(std::span<const double> probs);
  // Moves to S_{t+1} with action `action`, without drawing one.
  // REQUIRES: action < n_actions().
  void step(std::size_t action);

 private:
  double uniform();  // [0, 1), splitmix64

  std::uint64_t rng_;
  std::size_t n_actions_;
  double heading_ = 0.0;           // radians
  double speed_ = 0.0;             // of the heading, radians per step
  std::vector<double> frequency_;  // (n_sensors): cycles per turn
  std::vector<double> phase_;      // (n_sensors)
  std::vector<double> noise_;      // (n_sensors): AR(1) noise, in [-1, 1]
  std::vector<double> sensors_;    // (n_sensors)
};

// The design the engine is measured against (RLPark's): one independent
// learner object per demon, make_prediction_learner<float>(spec, n, 1), each
// with its own trace and updated with its own Transition (its own gamma,
// lambda and rho). Feature vectors are computed once per step and shared.
// It reads the spec the way the engine does: observe() learns S_{t-1},
// A_{t-1} -> S_t once act() has been called, and values() are every demon's
// w.x(S_t) after that update.
class PerDemonLearners {
 public:
  // Accepts the specs of this file's form: every signal a sensor, every demon
  // a state-value prediction demon with a fixed target policy, a constant
  // gamma and lambda, a sensor as cumulant and terminal 0, and a fixed
  // behaviour. InvalidArgument names the demon that does not fit.
  static Result<std::unique_ptr<PerDemonLearners>> create(const HordeSpec& spec);
  ~PerDemonLearners();

  std::size_t n_demons() const { return learners_.size(); }
  // REQUIRES: sensors.size() == the spec's sensor count. Allocates nothing
  // once the tile coders' tables have seen their tiles.
  void observe(std::span<const double> sensors);
  // REQUIRES: action < the spec's action count; 0 < b <= 1.
  void act(std::size_t action, double b);
  std::span<const double> values() const { return values_; }
  // Weights (w, and h where the learner has it) and each trace's slot table:
  // what the learners hold that scales with the features.
  std::size_t memory_bytes() const { return memory_bytes_; }

 private:
  struct Demon {
    std::size_t feature_set;
    std::size_t cumulant;  // position in the observation
    double gamma;
    double lambda;
    std::vector<double> pi;  // (n_actions): the target policy
  };
  PerDemonLearners() = default;

  std::vector<std::unique_ptr<PredictionLearner<float>>> learners_;
  std::vector<Demon> demons_;
  std::vector<FeatureSet> feature_sets_;
  std::vector<SparseVector> x_t_, x_tp1_;  // (feature sets)
  std::vector<double> values_;             // (n_demons)
  std::size_t memory_bytes_ = 0;
  bool has_state_ = false;
  bool acted_ = false;
  std::size_t action_ = 0;  // A_{t-1}
  double b_ = 1.0;          // b(A_{t-1}|S_{t-1})
};

}  // namespace horde

#endif  // HORDE_BENCH_WORKLOADS_H_
