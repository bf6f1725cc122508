// A horde's questions evaluated at one state: the signals (sensors, then
// formulas), and for a demon (or a group of demons that share gamma and
// lambda) the cumulant C, terminal pseudo-reward Z, continuation gamma and
// lambda. This is the one place these are computed: the engine evaluates its
// demons with it, and the experiments that test a learned policy on a robot
// evaluate the same question the same way.
//
//   auto signals = horde::SignalFrame::create(spec, demon_values).value();
//   auto q = horde::QuestionFrame::create(spec, {d}, signals->values(), demon_values).value();
//   if (signals->compute(observation, &counters)) {   // S_t
//     q.evaluate({}, &question_counters);            // gamma(S_t), C_t, ...
//     ... q.gamma(), q.cumulants()[0] ...
//   }
//
// The rules (docs/horde-file.md, docs/horde.md):
//  - a signal that is not finite (a missing reading, a formula that fails) is
//    replaced by its last finite value when its `missing` policy is "hold"
//    and it has had one; otherwise the state is missing (compute() is false);
//  - gamma and lambda must lie in [0, 1]: a value outside is clamped to the
//    nearest end and counted; a value that is not finite, or a cumulant or
//    terminal that is not finite, makes evaluate() false (the engine then
//    learns nothing across that state).
#ifndef HORDE_QUESTIONS_QUESTION_FRAME_H_
#define HORDE_QUESTIONS_QUESTION_FRAME_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "horde/questions/compiled_expression.h"
#include "horde/questions/horde_spec.h"
#include "horde/util/status.h"

namespace horde {

class StateVisitor;

struct SignalCounters {
  std::uint64_t skipped = 0;  // states missing for a signal that was not finite
  std::uint64_t held = 0;     // readings replaced by their last finite value
};

// The signals of a horde at the current state. Not movable: compiled
// formulas (its own and its callers') point into values().
class SignalFrame {
 public:
  // Compiles the spec's formulas against this frame's signals and
  // `demon_values` (the demons' values, which formulas may read; it must
  // outlive the frame and never move).
  static Result<std::unique_ptr<SignalFrame>> create(const HordeSpec& spec,
                                                     std::span<double> demon_values);
  SignalFrame(const SignalFrame&) = delete;
  SignalFrame& operator=(const SignalFrame&) = delete;

  // The sensor channels an observation holds, in order: the sensor signals'
  // sensors, in the order of the spec's signals.
  const std::vector<std::string>& sensors() const { return sensor_names_; }

  // Computes every signal at a new state from its observation (one reading
  // per sensor, NaN for a missing one), in the spec's order, so that a
  // formula reads the signals before it. False when the state is missing
  // (the rule above); the signals are then partly updated and must not be
  // used. REQUIRES: observation.size() == sensors().size().
  bool compute(std::span<const double> observation, SignalCounters* counters);

  // The signals (n_signals); stable for the frame's lifetime.
  std::span<double> values() { return values_; }
  std::span<const double> values() const { return values_; }

  // Takes the signals and held readings of `other`, a frame of the same
  // spec: a probe of states the stream did not reach starts from the
  // engine's (engine/probe.h).
  void copy_state_from(const SignalFrame& other) {
    values_ = other.values_;
    held_ = other.held_;
    has_held_ = other.has_held_;
  }

  // Visits the signals and the held readings ("engine/signals",
  // "engine/held_values", "engine/has_held") for checkpoints.
  void visit_state(StateVisitor& v);

 private:
  SignalFrame() = default;

  const HordeSpec* spec_ = nullptr;
  std::vector<std::string> sensor_names_;
  std::vector<std::size_t> sensor_of_signal_;  // (n_signals) observation index, or kNone
  std::vector<double> values_;                 // (n_signals) at S_t
  std::vector<double> held_;                   // (n_signals) last finite value
  std::vector<std::uint64_t> has_held_;        // (n_signals) 1 once one was seen
  std::vector<CompiledExpression> formula_;    // (n_signals); unused for sensors
};

struct QuestionCounters {
  std::uint64_t clamped = 0;         // gamma or lambda outside [0, 1], clamped
  std::uint64_t clamped_gamma = 0;   // of them, gamma
  std::uint64_t clamped_lambda = 0;  // of them, lambda
};

// The question of one demon, or of a group that shares gamma and lambda (and
// so a trace): gamma(s) and lambda(s) once, C and Z per demon.
class QuestionFrame {
 public:
  QuestionFrame() = default;
  // Compiles the first demon's gamma and lambda and every demon's cumulant
  // and terminal against `signals` (a SignalFrame's values) and
  // `demon_values`, which must outlive the frame and never move.
  // REQUIRES: demons is not empty; every demon shares the first one's gamma
  // and lambda.
  static Result<QuestionFrame> create(const HordeSpec& spec, std::span<const std::size_t> demons,
                                      std::span<double> signals, std::span<double> demon_values);

  std::size_t n_demons() const { return cumulant_.size(); }

  // Evaluates gamma and lambda (clamped into [0, 1], each clamp counted) and,
  // for every demon k with skip[k] == 0 (all when skip is empty), C_k and
  // Z_k; a skipped demon gets C = Z = 0. False when any of them is not
  // finite (gamma and lambda are then left unclamped and uncounted).
  bool evaluate(std::span<const std::uint64_t> skip, QuestionCounters* counters);

  double gamma() const { return gamma_; }
  double lambda() const { return lambda_; }
  std::span<const double> cumulants() const { return c_; }
  std::span<const double> terminals() const { return z_; }
  // The continuation's expression, when it is a constant (the online check
  // sizes its horizon from it).
  bool constant_gamma() const { return gamma_expr_.constant(); }

 private:
  CompiledExpression gamma_expr_, lambda_expr_;
  std::vector<CompiledExpression> cumulant_, terminal_;  // (K)
  std::vector<double> c_, z_;                            // (K) at the state
  double gamma_ = 0.0, lambda_ = 0.0;
};

}  // namespace horde

#endif  // HORDE_QUESTIONS_QUESTION_FRAME_H_
