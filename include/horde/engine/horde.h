// The Horde: many demons learning in parallel from one stream of experience
// (Sutton et al. 2011), in constant time and memory per step.
//
// A Horde is built once from an immutable HordeSpec and then fed the stream,
// one state at a time:
//
//   auto horde = horde::Horde::create(spec, {.threads = 2}).value();
//   std::vector<double> obs(horde->sensors().size());
//   for (each time step t) {
//     ... fill obs with the readings of S_t, in horde->sensors() order ...
//     horde->observe(obs);              // learns S_{t-1}, A_{t-1} -> S_t
//     std::span<const double> v = horde->values();   // every demon at S_t
//     horde->act(a_t, b_t);             // A_t and b(A_t|S_t), from the log or
//   }                                   //   from horde->behaviour(probs)
//
// One step, in order (docs/architecture.md):
//   signals (sensors, then formulas) -> each feature set once ->
//   for each dependency stage, its units (a group of state-value demons that
//   share features, target policy, gamma, lambda and learner, with one trace;
//   or one action-value demon) in parallel over a fixed pool of threads ->
//   values and policies at S_t -> online returns.
// Each unit's arithmetic depends only on its own state and on what earlier
// stages wrote, so results are the same for any number of threads.
//
// Nothing in observe() or act() allocates, locks or does I/O once the tile
// coders' tables have seen their tiles.
#ifndef HORDE_ENGINE_HORDE_H_
#define HORDE_ENGINE_HORDE_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "horde/engine/online_return.h"
#include "horde/questions/horde_spec.h"
#include "horde/util/status.h"

namespace horde {

struct HordeOptions {
  std::size_t threads = 1;  // 1 = no pool: everything on the caller's thread
  // The most bytes the learning state (weights, traces at their bound, online
  // returns) may take; create() refuses a horde that needs more, before
  // allocating. 0: the memory available now (MemAvailable in /proc/meminfo;
  // no limit where it cannot be read). docs/robustness.md.
  std::size_t memory_limit = 0;
};

// One unit of work, as `horde check` describes it.
struct UnitInfo {
  std::string learner;              // canonical learner name
  std::vector<std::size_t> demons;  // indices into HordeSpec::demons
  std::size_t feature_set = 0;
  std::size_t n_features = 0;    // the weight vector's length per demon
  std::size_t stage = 0;         // dependency stage
  std::size_t weight_bytes = 0;  // w and h
  std::size_t trace_bytes = 0;   // traces at their bound
  std::size_t return_bytes = 0;  // online-return buffers
  bool action_values = false;
};

// Counters of the stream so far.
struct HordeCounters {
  std::uint64_t observations = 0;  // observe() calls
  std::uint64_t updates = 0;       // transitions learned from
  std::uint64_t skipped = 0;       // observations skipped for a missing signal
  std::uint64_t held = 0;          // readings replaced by a held value
  std::uint64_t frozen = 0;        // demons frozen for divergence
  // Summed over the units (docs/horde.md, "Robustness"):
  std::uint64_t nonfinite = 0;  // steps a unit did not learn: C, Z, gamma or lambda not finite
  std::uint64_t clamped = 0;    // gamma or lambda values outside [0, 1], clamped
  // The run-time checks (DemonChecks, PolicyChecks), summed over the demons
  // and the policies: a unit's gamma or lambda counts once per demon of it.
  std::uint64_t nonfinite_cumulant = 0, nonfinite_terminal = 0;
  std::uint64_t nonfinite_gamma = 0, nonfinite_lambda = 0;
  std::uint64_t clamped_gamma = 0, clamped_lambda = 0;
  std::uint64_t invalid_policy = 0;  // states a formula policy's weights were unusable
};

// The run-time checks of one demon's question (docs/horde.md, "Values at run
// time"), counted over the states its question was evaluated at: every
// observation that was not skipped for a missing signal. A demon shares gamma
// and lambda with the demons of its unit, and a unit learns nothing across a
// state where any of its demons' quantities is not finite, so `valid_steps`
// is the unit's. A frozen demon's cumulant and terminal are not evaluated.
struct DemonChecks {
  std::uint64_t states = 0;       // states its question was evaluated at
  std::uint64_t valid_steps = 0;  // of them, every quantity of its unit finite
  std::uint64_t nonfinite_cumulant = 0, nonfinite_terminal = 0;
  std::uint64_t nonfinite_gamma = 0, nonfinite_lambda = 0;
  std::uint64_t clamped_gamma = 0, clamped_lambda = 0;  // outside [0, 1], clamped
};

// The run-time checks of one policy. A formula policy whose weights at a
// state are not usable (a weight negative or not finite, or all zero) is the
// uniform policy at that state, and the state is counted here, once, under
// the first reason in this order: not finite, negative, all zero. Fixed and
// demon policies are valid by construction and count nothing.
struct PolicyChecks {
  std::uint64_t states = 0;     // states its weights were evaluated at
  std::uint64_t nonfinite = 0;  // a weight NaN or infinite
  std::uint64_t negative = 0;   // a weight below 0 (all finite)
  std::uint64_t all_zero = 0;   // every weight 0
  std::uint64_t invalid() const { return nonfinite + negative + all_zero; }
};

class Horde {
 public:
  // Builds the engine: validates the spec, forms the units, allocates every
  // array. InvalidArgument names the part of the spec that is wrong, or the
  // demon (file:line) whose unit needs the most memory when the whole needs
  // more than options.memory_limit, with the figures.
  static Result<std::unique_ptr<Horde>> create(const HordeSpec& spec,
                                               const HordeOptions& options = {});
  ~Horde();
  Horde(const Horde&) = delete;
  Horde& operator=(const Horde&) = delete;

  const HordeSpec& spec() const;
  // The sensor channels an observation holds, in order.
  const std::vector<std::string>& sensors() const;
  std::size_t n_demons() const;

  // Takes the observation of the next state S_t (one value per sensor; NaN
  // for a missing reading) and learns from S_{t-1}, A_{t-1} -> S_t when
  // there was a previous state and act() was called on it. A missing reading
  // is handled by its signal's MissingPolicy: a skipped observation is not
  // learned from, leaves no current state and ends every open return.
  // `sink`, when given, receives the online returns that closed.
  // REQUIRES: sensors.size() == this->sensors().size().
  void observe(std::span<const double> sensors, ReturnSink* sink = nullptr);

  // Records the action A_t taken in the current state and b(A_t|S_t). Ignored
  // when there is no current state (after a skipped observation).
  // REQUIRES: action < spec().actions.size(); 0 < b <= 1.
  void act(std::size_t action, double b);

  // Whether the last observation gave a current state (it was not skipped).
  bool has_state() const;

  // Ends the current trajectory: the next observe() starts a new one, as
  // after a skipped observation — nothing is learned across the break and
  // every open return is abandoned. For a stream that restarts (a resumed
  // simulation, a live robot that reconnected).
  void break_trajectory();

  // Writes the behaviour policy's distribution at the current state; false
  // (probs untouched) when the spec names no behaviour policy.
  // REQUIRES: probs.size() == spec().actions.size(); has_state().
  bool behaviour(std::span<double> probs) const;
  // Writes policy p's distribution at the current state (a fixed, formula or
  // demon policy of spec().policies), for a run that behaves by another
  // policy than [behaviour].
  // REQUIRES: p < spec().policies.size(); probs.size() == spec().actions.size();
  // has_state().
  void policy(std::size_t p, std::span<double> probs) const;

  // Every demon's value at the current state S_t (see DemonSpec: v(S_t), or
  // the policy-weighted q for action-value demons); NaN for frozen demons.
  std::span<const double> values() const;
  // Every demon's prediction on the current step: v(S_t), or q(S_t, A_t) for
  // action-value demons once act() has been called (before: their value).
  // This is what the online check holds against the return from t.
  std::span<const double> predictions() const;

  // The online check of demon k (docs/online-returns.md): count, MSE, ...
  // All zero when the check is off for it. REQUIRES: k < n_demons().
  const ReturnStats& return_stats(std::size_t k) const;
  // One line on demon k's returns, saying how off-policy returns count.
  std::string return_summary(std::size_t k) const;
  // Whether demon k was frozen for divergence, and the step it happened.
  bool frozen(std::size_t k) const;
  std::uint64_t frozen_at(std::size_t k) const;

  const HordeCounters& counters() const;
  // The run-time checks of demon k and of policy p (spec().policies).
  // REQUIRES: k < n_demons(); p < spec().policies.size().
  DemonChecks checks(std::size_t k) const;
  const PolicyChecks& policy_checks(std::size_t p) const;
  // The units, for `horde check` and tests.
  std::vector<UnitInfo> units() const;
  // The bytes of weights and traces an update touches on average per step
  // (for the bandwidth fraction of `horde bench`); see horde.cc.
  double bytes_touched_per_step() const;
  // All memory the learning state holds: weights, traces, returns.
  std::size_t memory_bytes() const;

  // The weights w of demon k, as doubles (copied). REQUIRES: k < n_demons().
  std::vector<double> weights(std::size_t k) const;

  // Writes all learning state (weights, traces, feature tables, returns,
  // counters, the current state) to `path` atomically, with the horde file's
  // text for identification. IOError when it cannot be written.
  [[nodiscard]] Status save(const std::string& path) const;
  // Replaces all learning state with a checkpoint written by save() from an
  // engine of the same spec. Corruption / InvalidArgument name the file and
  // what is wrong (a learner's weight, h or trace that is not finite names
  // its section); on any error this engine is unchanged.
  [[nodiscard]] Status restore(const std::string& path);

 private:
  friend class HordeProbe;  // engine/probe.h: values at states the stream did not reach
  struct Impl;
  explicit Horde(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace horde

#endif  // HORDE_ENGINE_HORDE_H_
