// The units of work of the engine: a group of state-value demons that share
// one prediction learner (and so one trace), or one action-value demon with
// its control learner. Each unit reads the engine's per-step arrays
// (features, signals, policies) through a StepFrame and writes only its own
// demons' entries of the value arrays, so units of one stage can run on any
// threads in any order with identical results.
#ifndef HORDE_SRC_ENGINE_UNITS_H_
#define HORDE_SRC_ENGINE_UNITS_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/engine/online_return.h"
#include "horde/features/sparse_vector.h"
#include "horde/questions/horde_spec.h"
#include "horde/questions/question_frame.h"
#include "horde/state/state_visitor.h"

namespace horde {

// What the engine hands every unit for one step: the transition
// S_{t-1}, A_{t-1} -> S_t (when `learn`), and where to find the shared arrays.
// Everything here is written before a stage starts and only read during it,
// except the value and policy arrays, of which each unit writes its own rows.
struct StepFrame {
  bool learn = false;      // a transition is learned this step
  std::size_t action = 0;  // A_{t-1}
  double b = 1.0;          // b(A_{t-1}|S_{t-1})
  std::uint64_t step = 0;  // the number of transitions learned before this one
  std::uint64_t obs = 0;   // the index of S_t among the observations (0-based)
  std::size_t n_actions = 0;
  bool parallel_returns = true;  // units step their online returns themselves
  // Per feature set f: x(S_{t-1}) and x(S_t); phi(S_{t-1}, .) and phi(S_t, .)
  // for the sets action-value demons use (n_actions views each).
  std::vector<SparseView> x_prev, x_cur;
  std::vector<std::span<const SparseView>> phi_prev, phi_cur;
  // (n_policies x n_actions): pi(.|S_{t-1}) and pi(.|S_t).
  std::span<const double> pi_prev;
  std::span<double> pi_cur;
  std::span<double> values;       // (n_demons)
  std::span<double> predictions;  // (n_demons)
  double divergence_threshold = 1e6;
};

// Per-unit counters, summed into HordeCounters.
struct UnitCounters {
  std::uint64_t nonfinite = 0;  // steps not learned: a quantity was not finite
  std::uint64_t clamped = 0;    // gamma or lambda outside [0, 1], clamped
};

// The unit's part of its demons' DemonChecks: what its shared gamma and lambda
// did, and each demon's cumulant and terminal. u64 throughout, checkpointed as
// is. The totals are the unit's share of HordeCounters, kept as it counts so
// that summing them is O(units) per step.
struct UnitChecks {
  std::uint64_t states = 0, valid = 0;
  std::uint64_t nonfinite_gamma = 0, nonfinite_lambda = 0;
  std::uint64_t clamped_gamma = 0, clamped_lambda = 0;
  std::vector<std::uint64_t> nonfinite_cumulant, nonfinite_terminal;  // (K)
  std::uint64_t total_cumulant = 0, total_terminal = 0;               // summed over K
};

class Unit {
 public:
  virtual ~Unit() = default;
  // Learns the frame's transition (if any), then computes the values at S_t.
  virtual void step(const StepFrame& f) = 0;
  // The online-return step of this step, for the serial path (a ReturnSink
  // is not thread-safe). Called after every unit's step(), in unit order.
  virtual void returns_step(const StepFrame& f, ReturnSink* sink) = 0;
  // The values at a state the stream did not reach (engine/probe.h), from
  // f.x_cur and f.phi_cur: writes the unit's demons' entries of f.values and
  // its own policies' rows of f.pi_cur, and q(S, .) into `q` (n_actions, for
  // an action-value unit; K scratch values for a prediction unit). Changes
  // nothing of the unit.
  virtual void probe(const StepFrame& f, std::span<double> q) const = 0;
  // The length `q` must have for probe().
  virtual std::size_t probe_size() const = 0;
  // A_t is known: action-value demons' predictions become q(S_t, A_t).
  virtual void act(std::size_t /*action*/, std::span<double> /*predictions*/) {}
  // The stream broke: traces restart and open returns are given up.
  virtual void gap() = 0;
  virtual void visit_state(StateVisitor& v) = 0;
  virtual UnitInfo info() const = 0;
  // The weights of the unit's k-th demon. REQUIRES: k < demons().size().
  virtual std::vector<double> weights(std::size_t k) const = 0;
  // Bytes of weights and traces one update touches now (reads + writes).
  virtual double bytes_touched(const StepFrame& f) = 0;
  virtual const ReturnStats* return_stats(std::size_t k) const = 0;
  virtual std::string return_summary(std::size_t k) const = 0;

  const std::vector<std::size_t>& demons() const { return demons_; }
  bool frozen(std::size_t k) const { return frozen_[k] != 0; }
  std::uint64_t frozen_at(std::size_t k) const { return frozen_at_[k]; }
  std::uint64_t n_frozen() const { return n_frozen_; }
  const UnitCounters& counters() const { return counters_; }
  const UnitChecks& checks() const { return checks_; }
  // Demon k's checks. REQUIRES: k < demons().size().
  DemonChecks demon_checks(std::size_t k) const;
  // The checks' arrays ("checks/..."), a section apart from visit_state() so
  // that a checkpoint written before they were kept still loads.
  void visit_checks(StateVisitor& v);

 protected:
  std::vector<std::size_t> demons_;       // indices into HordeSpec::demons
  std::vector<std::uint64_t> frozen_;     // (K) 1 once frozen (u64: checkpointed as is)
  std::vector<std::uint64_t> frozen_at_;  // (K) the step it was frozen at
  std::uint64_t n_frozen_ = 0;
  UnitCounters counters_;
  UnitChecks checks_;
};

// Everything a unit needs to be built.
struct UnitBuild {
  const HordeSpec* spec = nullptr;
  std::vector<std::size_t> demons;  // same feature set, policy, gamma, lambda, learner
  std::size_t stage = 0;
  std::size_t n_features = 0;      // x size, or the stacked phi size
  std::span<double> signals;       // the engine's signal array (stable)
  std::span<double> demon_values;  // the engine's values array (stable)
  // Control demons: the policies (indices) that are greedy / epsilon-greedy /
  // softmax of this demon, which the unit fills in at every state.
  std::vector<std::size_t> own_policies;
  bool double_precision = false;
};

// Builds the unit for b.demons: a prediction group (values = state) or a
// single action-value demon.
Result<std::unique_ptr<Unit>> make_unit(const UnitBuild& b);

// The online-return spec of a unit's demons (n_demons = K), or nullopt-like
// {n_demons = 0} when the check is off for them.
OnlineReturnSpec return_spec_for(const HordeSpec& spec, const DemonSpec& d, std::size_t k);

}  // namespace horde

#endif  // HORDE_SRC_ENGINE_UNITS_H_
