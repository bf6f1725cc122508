// A look at states the stream did not reach: the signals, features, values
// and policies a horde's current weights give at any observation, without
// learning and without touching the horde. Rollout evaluation
// (run/evaluation.h) follows a control demon's greedy policy with it, and
// evaluates questions that read other demons' values.
//
//   auto probe = horde::HordeProbe::create(horde).value();
//   probe->reset(horde);                 // the horde's state now: held signals, tile tables
//   probe->observe(obs, last_action);    // S' from the robot
//   probe->values()[k], probe->policy(p, probs), probe->action_values(k)
//
// The probe owns copies of what computing a state changes in the engine (the
// held readings of `missing = "hold"` signals and the tile coders' index
// tables), refreshed by reset(), so a new tile seen in a rollout never
// reaches the horde. Nothing is allocated by observe() once the tables have
// seen their tiles.
#ifndef HORDE_ENGINE_PROBE_H_
#define HORDE_ENGINE_PROBE_H_

#include <cstddef>
#include <memory>
#include <span>

#include "horde/engine/horde.h"
#include "horde/util/status.h"

namespace horde {

class HordeProbe {
 public:
  static Result<std::unique_ptr<HordeProbe>> create(const Horde& horde);
  ~HordeProbe();
  HordeProbe(const HordeProbe&) = delete;
  HordeProbe& operator=(const HordeProbe&) = delete;

  // Copies the horde's held readings and feature tables as they are now and
  // takes its current state S_t: values(), policy() and action_values() are
  // then those of S_t. REQUIRES: the horde this probe was created from.
  void reset(const Horde& horde);

  // Computes the signals, every feature set, each policy and, when
  // `with_values`, every demon's value at the state of `sensors` (in
  // horde.sensors() order), reached by `last_action` (kNoAction: none).
  // False when a signal is missing (see SignalFrame::compute): the state is
  // then unusable. Reads the horde's weights: the horde must not learn
  // between reset() and the last observe().
  bool observe(std::span<const double> sensors, int last_action, bool with_values = true);

  // Stable for the probe's lifetime (questions may be compiled against them).
  std::span<double> signals();
  std::span<double> values();  // (n_demons) as Horde::values(): NaN for frozen demons
  // pi(.|S) of policy p. REQUIRES: p < spec().policies.size().
  void policy(std::size_t p, std::span<double> probs) const;
  // q(S, .) of action-value demon k; empty for a state-value demon.
  std::span<const double> action_values(std::size_t k) const;

 private:
  struct Impl;
  explicit HordeProbe(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace horde

#endif  // HORDE_ENGINE_PROBE_H_
