// The engine's state, shared by the engine (horde.cc) and its probe
// (probe.cc): private to the engine layer.
#ifndef HORDE_SRC_ENGINE_HORDE_IMPL_H_
#define HORDE_SRC_ENGINE_HORDE_IMPL_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "engine/stage_pool.h"
#include "engine/units.h"
#include "horde/engine/horde.h"
#include "horde/features/feature_set.h"
#include "horde/features/state_action_features.h"
#include "horde/questions/compiled_expression.h"
#include "horde/questions/question_frame.h"

namespace horde {

class StateVisitor;

// One feature set of the spec, computed once per step, double-buffered
// (S_{t-1} and S_t), with the stacked phi(s, a) when action-value demons use
// it.
struct FeatureSlot {
  FeatureSet set;
  SparseVector x[2];
  std::vector<StateActionFeatures> phi;  // 2 when action-value demons use the set

  explicit FeatureSlot(FeatureSet s) : set(std::move(s)) {}
  bool stacked() const { return !phi.empty(); }
};

struct Horde::Impl {
  HordeSpec spec;
  HordeOptions options;
  std::size_t n_actions = 0;
  std::unique_ptr<SignalFrame> signals;  // the signals at S_t
  std::vector<FeatureSlot> features;
  int cur = 0;                // which buffer of each slot holds S_t
  std::vector<double> pi[2];  // (n_policies x n_actions), double-buffered like features
  std::vector<std::vector<CompiledExpression>> policy_weights;  // kFormula policies
  std::vector<PolicyChecks> policy_checks;                      // (n_policies)
  std::vector<double> values, predictions;                      // (n_demons)
  std::vector<std::unique_ptr<Unit>> units;
  std::vector<std::size_t> action_units;                        // units of action-value demons
  std::vector<std::pair<std::size_t, std::size_t>> demon_unit;  // demon -> (unit, k)
  std::vector<std::vector<std::vector<std::size_t>>> plans;     // [stage][thread] -> units
  std::unique_ptr<StagePool> pool;
  StepFrame frame;
  HordeCounters counters;
  std::uint64_t has_state = 0, has_action = 0;
  std::uint64_t action = 0;
  double b = 1.0;
  ReturnStats empty_stats;

  // check_memory: refuse (before allocating the units) a horde whose learning
  // state would exceed options.memory_limit.
  Status build(bool check_memory = false);
  void compute_features();
  void restack_current() {
    for (FeatureSlot& s : features)
      if (s.stacked()) s.phi[static_cast<std::size_t>(cur)].stack(s.x[cur].view());
  }
  void compute_policies();
  void gap();
  // The counters the units keep, summed into `counters`.
  // O(units + policies) per step.
  void sum_unit_counters() {
    HordeCounters& c = counters;
    c.frozen = c.nonfinite = c.clamped = 0;
    c.nonfinite_cumulant = c.nonfinite_terminal = c.nonfinite_gamma = c.nonfinite_lambda = 0;
    c.clamped_gamma = c.clamped_lambda = c.invalid_policy = 0;
    for (const auto& u : units) {
      c.frozen += u->n_frozen();
      c.nonfinite += u->counters().nonfinite;
      c.clamped += u->counters().clamped;
      const UnitChecks& k = u->checks();
      const std::uint64_t n = u->demons().size();
      c.nonfinite_cumulant += k.total_cumulant;
      c.nonfinite_terminal += k.total_terminal;
      c.nonfinite_gamma += n * k.nonfinite_gamma;
      c.nonfinite_lambda += n * k.nonfinite_lambda;
      c.clamped_gamma += n * k.clamped_gamma;
      c.clamped_lambda += n * k.clamped_lambda;
    }
    for (const PolicyChecks& p : policy_checks) c.invalid_policy += p.invalid();
  }
  void refresh_frame();
  // Visits all learning state; when loading, a malformed x(S_t) is reported
  // in load_error.
  void visit(StateVisitor& v, bool loading);
  // Visits the run-time checks (units' and policies'), apart from visit() so
  // that a checkpoint written before they were kept still loads.
  void visit_checks(StateVisitor& v);
  // Corruption naming the first learner section (w, h, a trace) that holds a
  // value not finite.
  Status check_finite();
  Status load_error;
  std::string layout() const;
};

// A formula policy's distribution at the current signals: its preferences
// normalised, or uniform when they are not usable (not finite, negative, all
// zero), counted in `checks` (nullptr: not counted).
void formula_policy(std::span<const CompiledExpression> weights, std::span<double> row,
                    PolicyChecks* checks);

}  // namespace horde

#endif  // HORDE_SRC_ENGINE_HORDE_IMPL_H_
