// The questions a horde asks, as plain immutable data: what a horde file
// (docs/horde-file.md) says once it has been parsed, checked and its
// generators expanded. The engine (horde/engine/horde.h) is built from a HordeSpec;
// learning state lives there, never here.
//
// Every reference between parts is already resolved to an index, checked when
// the file was loaded: a signal's inputs, a feature set's inputs, a demon's
// feature set and policy, the demons an expression reads. `demon_order` is a
// topological order of the demons' dependencies (a cycle is an error at load
// time), so the engine can evaluate them in order each step.
//
//   horde::Result<horde::HordeSpec> spec = horde::load_horde_file("nexting.toml");
//   if (!spec.ok()) { std::cerr << spec.status().message(); }  // "nexting.toml:12:5: ..."
//   auto engine = horde::Horde::create(spec.value(), {.threads = 2});
#ifndef HORDE_QUESTIONS_HORDE_SPEC_H_
#define HORDE_QUESTIONS_HORDE_SPEC_H_

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "horde/features/feature_set.h"
#include "horde/learners/registry.h"
#include "horde/util/status.h"

namespace horde {

inline constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

// Where something was written: "file:line:column" in messages.
struct SourceLocation {
  std::string file = {};
  int line = 0;    // 1-based; 0 when unknown (built in code)
  int column = 0;  // 1-based; 0 when unknown
  // "file:line:column", "file:line", "file" or "" (whatever is known).
  std::string str() const;
};

// A scalar written as text in the file: a number, a signal's or a demon's
// name, or a muParser expression over them. `kind` says which, so the engine
// reads constants and plain signals without running the parser. The loader
// folds a formula that reads no variable ("1 - 1/8") into a kConstant (its
// `text` stays as written). In a kFormula, a variable is a signal's or a
// demon's name (the two never clash).
struct Expression {
  enum class Kind {
    kConstant,  // `value`
    kSignal,    // the signal at index `index`
    kDemon,     // the value of demon `index` (see DemonSpec)
    kFormula,   // `text`, evaluated by muParser over `signals` and `demons`
  };
  Kind kind = Kind::kConstant;
  double value = 0.0;     // kConstant
  std::size_t index = 0;  // kSignal, kDemon
  // As written (for every kind), a generator's {variables} substituted.
  std::string text = {};
  // kFormula: the signals and the demons it reads, each once, in the order
  // they first appear in `text`.
  std::vector<std::size_t> signals = {};
  std::vector<std::size_t> demons = {};
  SourceLocation where = {};

  static Expression constant(double v) {
    Expression e;
    e.value = v;
    // std::to_string's text, without its printf for the default 0 of every
    // DemonSpec (four per demon: 14% of loading a generator of 10^6 demons).
    e.text = v == 0.0 && !std::signbit(v) ? std::string("0.000000") : std::to_string(v);
    return e;
  }
};

// What happens to a step when a signal's reading is missing or not finite.
enum class MissingPolicy {
  kSkip,  // the observation is not learned from; the skip is counted
  kHold,  // the signal keeps its last finite value (skip if it never had one)
};

// A named scalar computed once per step: a sensor read from the observation,
// or a formula over earlier signals (in `signals` order). `name` is a muParser
// identifier ([A-Za-z_][A-Za-z0-9_]*), unique among signals and demons.
struct SignalSpec {
  std::string name;
  // Sensors: the observation channel it reads (a log column; the file's
  // default is the signal's name); empty for a derived signal. Channels are
  // unique.
  std::string sensor = {};
  // Derived signals: the formula; only earlier signals appear in it.
  Expression formula = {};
  MissingPolicy missing = MissingPolicy::kSkip;
  SourceLocation where = {};
  bool derived() const { return sensor.empty(); }
};

// A feature set over signals: the FeatureSetConfig's input indices are
// indices into HordeSpec::signals (num_inputs = signals.size()).
//
// For action-value demons phi(s, a) stacks the feature set once per action
// (features/action_features.h); the components whose `shared` flag is set
// (the previous action, a bias) follow the blocks, the same in every
// phi(s, a). State-value demons see all components concatenated in order.
// `shared` defaults to false for every component (the file's `shared` key):
// the spinning demons' 6148 = 3 x 2048 + 3 + 1 features share the previous
// action and the bias; the light seeker's 27 x (1024 + 1) stack the bias.
// A last_action component has config num_actions = HordeSpec::actions.size().
struct FeatureSetSpec {
  std::string name;
  FeatureSetConfig config;
  std::vector<bool> shared = {};  // (config.components.size())
  SourceLocation where = {};
};

// The sizes of a feature set as the engine lays it out.
struct FeatureSetLayout {
  std::size_t size = 0;  // x(s): every component, in order (state values)
  std::size_t max_active = 0;
  std::size_t stacked_size = 0;  // the components with shared = false
  std::size_t stacked_max_active = 0;
  std::size_t shared_size = 0;  // the components with shared = true
  std::size_t shared_max_active = 0;
  // The length of phi(s, a) (action values): a copy of the stacked
  // components per action, then the shared ones.
  std::size_t phi_size(std::size_t n_actions) const {
    return n_actions * stacked_size + shared_size;
  }
};

// Builds the set's components (FeatureSet::create) to measure them;
// InvalidArgument if the config is invalid or `shared` has the wrong length.
Result<FeatureSetLayout> feature_set_layout(const FeatureSetSpec& feature_set);

// A policy over HordeSpec::actions. The file's `action = "x"` and
// `uniform = true` are kFixed policies too.
struct PolicySpec {
  enum class Kind {
    kFixed,          // `probabilities`
    kFormula,        // preferences `weights[a]` (>= 0), normalised each step
    kGreedy,         // greedy in demon `demon`'s action values
    kEpsilonGreedy,  // epsilon-greedy in them
    kSoftmax,        // softmax of them at `temperature`
  };
  std::string name;
  Kind kind = Kind::kFixed;
  std::vector<double> probabilities = {};  // kFixed: (n_actions), sum 1
  std::vector<Expression> weights = {};    // kFormula: (n_actions), signals only
  // kGreedy, kEpsilonGreedy, kSoftmax: a demon with values = kAction (a
  // control demon or a gq prediction demon).
  std::size_t demon = kNone;
  double epsilon = 0.0;
  double temperature = 1.0;
  SourceLocation where = {};
};

// How the online check of an off-policy demon holds its returns against its
// predictions (docs/online-returns.md).
enum class OffPolicyReturn {
  kOnPolicy,           // rho is ignored: the behaviour is the target
  kMatchedOnly,        // only returns along which every rho > 0 count
  kImportanceSampled,  // every return counts, times min(prod rho, weight_cap)
};

// One demon: a question (target policy, continuation, cumulant, terminal
// pseudo-reward) and how its answer is learned (features, learner, lambda).
//
// Expressions are evaluated at each new state S_{t+1} (cumulant C_{t+1},
// terminal Z_{t+1}, continuation gamma(S_{t+1})) and lambda at S_t. A demon
// named in an expression stands for its value at that state: v(s) for a
// state-value demon; for an action-value demon, sum_a pi(a|s) q(s, a) under
// its target policy (max_a q(s, a) for a control demon).
struct DemonSpec {
  enum class Kind {
    kPrediction,  // fixed target policy `policy`
    kControl,     // target policy: greedy in its own action values
  };
  enum class Values {
    kState,   // v(s) = w.x(s): a prediction learner (td, gtd, ...)
    kAction,  // q(s, a) = w.phi(s, a): a control learner (gq, greedy-gq, ...)
  };
  std::string name;  // a muParser identifier, unique among signals and demons
  Kind kind = Kind::kPrediction;
  // kControl: always kAction. kPrediction: kState needs a prediction learner;
  // kAction needs "gq" (the only control learner that takes a given target).
  Values values = Values::kState;
  // The target policy (an index into HordeSpec::policies): required for
  // prediction demons; kNone for control demons. The behaviour policy itself
  // is allowed: the demon is then on-policy (rho = 1).
  std::size_t policy = kNone;
  std::size_t feature_set = 0;  // an index into HordeSpec::feature_sets
  Expression cumulant = Expression::constant(0.0);
  Expression terminal = Expression::constant(0.0);  // z
  Expression gamma = Expression::constant(0.0);
  Expression lambda = Expression::constant(0.0);
  // algorithm is the canonical name (LearnerInfo::name). kControl: a control
  // learner other than "gq" (greedy-gq, q, watkins-q, greedy-abq,
  // expected-sarsa). "sarsa" is never a horde demon's learner (it learns from
  // A_{t+1}, unknown when the horde learns).
  LearnerSpec learner = {};
  // How the online check treats the returns of an off-policy demon.
  OffPolicyReturn returns = OffPolicyReturn::kMatchedOnly;
  double return_weight_cap = 1.0;  // kImportanceSampled
  // Whether `horde run --out` writes its predictions by default.
  bool output = true;
  // The demons this one reads (expressions, and the demon its policy is
  // greedy in), sorted, without repeats, never itself: all earlier in
  // HordeSpec::demon_order.
  std::vector<std::size_t> depends_on = {};
  SourceLocation where = {};
};

// Engine-wide settings ([engine] in the file).
struct EngineSpec {
  bool double_precision = false;      // weights as double; float by default
  double divergence_threshold = 1e6;  // |w| above this (or not finite) freezes a demon
  double return_epsilon = 1e-3;       // a return closes once the gamma product < this
  // The longest window of an online return when gamma is not a constant < 1;
  // 0 turns the online check off for such demons. It also caps the horizon a
  // constant gamma close to 1 needs (docs/online-returns.md).
  std::size_t return_horizon = 10000;
  bool online_returns = true;  // compute and report returns at all
};

struct HordeSpec {
  std::string file = {};   // the path it was read from ("" when built in code)
  double time_step = 0.1;  // seconds per step ([clock] step)
  std::vector<SignalSpec> signals = {};
  std::vector<std::string> actions = {};
  std::vector<FeatureSetSpec> feature_sets = {};
  std::vector<PolicySpec> policies = {};
  // An index into policies, or kNone when the file has no [behaviour]: the
  // stream then says what was done (a log's action and b columns). It may be
  // a greedy policy of a demon (the Horde handing control to a control demon).
  std::size_t behaviour = kNone;
  std::vector<DemonSpec> demons = {};  // generators expanded, in file order
  // A topological order of the demons' depends_on; file order where the
  // dependencies allow (the smallest ready index first).
  std::vector<std::size_t> demon_order = {};
  EngineSpec engine = {};

  // The index of the signal, policy, feature set or demon of this name, or
  // kNone.
  std::size_t find_signal(std::string_view name) const;
  std::size_t find_policy(std::string_view name) const;
  std::size_t find_feature_set(std::string_view name) const;
  std::size_t find_demon(std::string_view name) const;
  std::size_t find_action(std::string_view name) const;
  // The sensors (signals with a sensor channel), in signal order: the
  // observation a Horde reads is one value per entry.
  std::vector<std::size_t> sensor_signals() const;
};

// For a spec built in code: fills every DemonSpec::depends_on from its
// expressions and policy, and demon_order (as the loader does).
// InvalidArgument names a self-dependency or a cycle.
Status fill_dependencies(HordeSpec* spec);

// Checks a spec built in code (the file loader already guarantees all of
// this): names valid and unique, indices in range, sizes consistent, formulas
// parse and read only what their Expression lists (signal formulas: earlier
// signals; policy weights: signals), depends_on complete, demon_order a
// topological order, each learner valid for its demon's kind. The message
// names the part ("demon \"x\": ...").
Status validate(const HordeSpec& spec);

}  // namespace horde

#endif  // HORDE_QUESTIONS_HORDE_SPEC_H_
