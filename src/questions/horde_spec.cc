// HordeSpec's look-ups, and the checks of a spec built in code (validate,
// fill_dependencies); the loader (horde_file.cc) guarantees the same.
#include "horde/questions/horde_spec.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string_view>
#include <unordered_map>
#include <unordered_set>

#include "horde/features/action_features.h"
#include "questions/loader.h"

namespace horde {

using questions_internal::analyze_formula;
using questions_internal::check_variable_name;
using questions_internal::demon_dependencies;
using questions_internal::FormulaInfo;
using questions_internal::topological_order;

std::string SourceLocation::str() const {
  std::string out = file;
  if (line > 0) {
    out += out.empty() ? fmt::format("{}", line) : fmt::format(":{}", line);
    if (column > 0) out += fmt::format(":{}", column);
  }
  return out;
}

namespace {

template <typename T>
std::size_t find_by_name(const std::vector<T>& v, std::string_view name) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (v[i].name == name) return i;
  return kNone;
}

Status invalid(const std::string& where, const std::string& message) {
  return Status::InvalidArgument(where.empty() ? message : where + ": " + message);
}

std::string named(std::string_view what, const std::string& name) {
  return fmt::format("{} \"{}\"", what, name);
}

// The first index of each signal and demon name (a horde may have thousands).
struct Lookup {
  std::unordered_map<std::string, std::size_t> signals, demons;
  explicit Lookup(const HordeSpec& spec) {
    for (std::size_t i = 0; i < spec.signals.size(); ++i) signals.emplace(spec.signals[i].name, i);
    for (std::size_t i = 0; i < spec.demons.size(); ++i) demons.emplace(spec.demons[i].name, i);
  }
  static std::size_t find(const std::unordered_map<std::string, std::size_t>& m,
                          const std::string& name) {
    const auto it = m.find(name);
    return it == m.end() ? kNone : it->second;
  }
};

// Checks one expression of a spec built in code.
Status check_expression(const HordeSpec& spec, const Lookup& names, const Expression& e,
                        const std::string& what, std::size_t visible_signals, bool demons,
                        std::size_t self) {
  const std::size_t n_demons = spec.demons.size();
  auto demon_ok = [&](std::size_t k) { return demons && k < n_demons && k != self; };
  switch (e.kind) {
    case Expression::Kind::kConstant:
      if (!std::isfinite(e.value))
        return Status::InvalidArgument(fmt::format("{}: constant {} is not finite", what, e.value));
      return Status::Ok();
    case Expression::Kind::kSignal:
      if (e.index >= visible_signals)
        return Status::InvalidArgument(
            fmt::format("{}: reads signal index {}, but only the first {} signals may be read",
                        what, e.index, visible_signals));
      return Status::Ok();
    case Expression::Kind::kDemon:
      if (!demon_ok(e.index))
        return Status::InvalidArgument(fmt::format(
            "{}: reads demon index {}, which it may not (demons here: {}, itself: {})", what,
            e.index, demons ? "allowed" : "not allowed", e.index == self ? "yes" : "no"));
      return Status::Ok();
    case Expression::Kind::kFormula:
      break;
  }
  for (std::size_t s : e.signals)
    if (s >= visible_signals)
      return Status::InvalidArgument(
          fmt::format("{}: signals lists index {}, but only the first {} signals may be read", what,
                      s, visible_signals));
  for (std::size_t k : e.demons)
    if (!demon_ok(k))
      return Status::InvalidArgument(
          fmt::format("{}: demons lists index {}, which it may not read", what, k));
  const FormulaInfo info = analyze_formula(e.text);
  if (!info.ok)
    return Status::InvalidArgument(
        fmt::format("{}: formula \"{}\": {}", what, e.text, info.message));
  for (const auto& [name, pos] : info.variables) {
    (void)pos;
    const std::size_t s = Lookup::find(names.signals, name);
    const std::size_t k = Lookup::find(names.demons, name);
    const bool listed =
        (s != kNone && std::find(e.signals.begin(), e.signals.end(), s) != e.signals.end()) ||
        (k != kNone && std::find(e.demons.begin(), e.demons.end(), k) != e.demons.end());
    if (!listed)
      return Status::InvalidArgument(fmt::format(
          "{}: formula \"{}\" reads \"{}\", which is not among the signals and demons its "
          "Expression lists",
          what, e.text, name));
  }
  return Status::Ok();
}

Status check_learner(const DemonSpec& d, const std::string& where) {
  if (Status s = validate(d.learner); !s.ok()) return invalid(where, "learner: " + s.message());
  const LearnerInfo* info = find_learner(d.learner.algorithm);
  if (info->name == "sarsa")
    return invalid(where,
                   "learner \"sarsa\" learns from A_{t+1}, which a horde does not know "
                   "when it learns; use expected-sarsa or greedy-gq");
  if (d.kind == DemonSpec::Kind::kControl) {
    if (!info->control || info->name == "gq")
      return invalid(where, fmt::format("learner \"{}\" cannot learn a control demon (a control "
                                        "learner other than gq is needed)",
                                        info->name));
  } else if (d.values == DemonSpec::Values::kState) {
    if (info->control)
      return invalid(where, fmt::format("learner \"{}\" learns action values; values = kState "
                                        "needs a prediction learner",
                                        info->name));
  } else if (info->name != "gq") {
    return invalid(where, fmt::format("learner \"{}\": values = kAction with a given target "
                                      "policy needs gq",
                                      info->name));
  }
  return Status::Ok();
}

Status check_policies(const HordeSpec& spec, const Lookup& names) {
  const std::size_t n_actions = spec.actions.size();
  for (std::size_t i = 0; i < spec.policies.size(); ++i) {
    const PolicySpec& p = spec.policies[i];
    const std::string where = named("policy", p.name);
    if (p.name.empty()) return invalid(fmt::format("policy {}", i), "has no name");
    if (find_by_name(spec.policies, p.name) != i) return invalid(where, "is defined twice");
    switch (p.kind) {
      case PolicySpec::Kind::kFixed: {
        if (p.probabilities.size() != n_actions)
          return invalid(where, fmt::format("has {} probabilities for {} actions",
                                            p.probabilities.size(), n_actions));
        double sum = 0.0;
        for (double x : p.probabilities) {
          if (!(x >= 0 && x <= 1))
            return invalid(where, fmt::format("probability {} is not in [0, 1]", x));
          sum += x;
        }
        if (std::abs(sum - 1.0) > 1e-9)
          return invalid(where, fmt::format("the probabilities sum to {}, not 1", sum));
        break;
      }
      case PolicySpec::Kind::kFormula:
        if (p.weights.size() != n_actions)
          return invalid(where,
                         fmt::format("has {} weights for {} actions", p.weights.size(), n_actions));
        for (std::size_t a = 0; a < n_actions; ++a)
          if (Status s = check_expression(spec, names, p.weights[a],
                                          fmt::format("weight of \"{}\"", spec.actions[a]),
                                          spec.signals.size(), false, kNone);
              !s.ok())
            return invalid(where, s.message());
        break;
      case PolicySpec::Kind::kGreedy:
      case PolicySpec::Kind::kEpsilonGreedy:
      case PolicySpec::Kind::kSoftmax:
        if (p.demon >= spec.demons.size())
          return invalid(where, fmt::format("demon index {} is out of range", p.demon));
        if (spec.demons[p.demon].values != DemonSpec::Values::kAction)
          return invalid(where, fmt::format("is greedy in demon \"{}\", which learns state values",
                                            spec.demons[p.demon].name));
        if (!(p.epsilon >= 0 && p.epsilon <= 1))
          return invalid(where, fmt::format("epsilon {} is not in [0, 1]", p.epsilon));
        if (!(p.temperature > 0))
          return invalid(where, fmt::format("temperature {} is not > 0", p.temperature));
        break;
    }
  }
  if (spec.behaviour != kNone && spec.behaviour >= spec.policies.size())
    return Status::InvalidArgument(
        fmt::format("behaviour: policy index {} is out of range", spec.behaviour));
  return Status::Ok();
}

Status check_demons(const HordeSpec& spec, const Lookup& names) {
  const std::size_t n = spec.demons.size();
  const Expression DemonSpec::*exprs[] = {&DemonSpec::cumulant, &DemonSpec::terminal,
                                          &DemonSpec::gamma, &DemonSpec::lambda};
  const char* expr_names[] = {"cumulant", "terminal", "gamma", "lambda"};
  for (std::size_t i = 0; i < n; ++i) {
    const DemonSpec& d = spec.demons[i];
    const std::string where = named("demon", d.name);
    if (std::string bad = check_variable_name(d.name); !bad.empty()) return invalid(where, bad);
    if (Lookup::find(names.demons, d.name) != i) return invalid(where, "is defined twice");
    if (Lookup::find(names.signals, d.name) != kNone)
      return invalid(where, "has the name of a signal");
    if (d.feature_set >= spec.feature_sets.size())
      return invalid(where, fmt::format("feature set index {} is out of range", d.feature_set));
    if (d.kind == DemonSpec::Kind::kControl) {
      if (d.policy != kNone) return invalid(where, "a control demon has no target policy (kNone)");
      if (d.values != DemonSpec::Values::kAction)
        return invalid(where, "a control demon learns action values");
    } else if (d.policy >= spec.policies.size()) {
      return invalid(where, fmt::format("policy index {} is out of range", d.policy));
    }
    for (std::size_t e = 0; e < 4; ++e) {
      const Expression& x = d.*exprs[e];
      if (Status s = check_expression(spec, names, x, expr_names[e], spec.signals.size(), true, i);
          !s.ok())
        return invalid(where, s.message());
      if ((e >= 2) && x.kind == Expression::Kind::kConstant && !(x.value >= 0 && x.value <= 1))
        return invalid(where, fmt::format("{} {} is not in [0, 1]", expr_names[e], x.value));
    }
    if (Status s = check_learner(d, where); !s.ok()) return s;
    if (d.returns == OffPolicyReturn::kImportanceSampled && !(d.return_weight_cap > 0))
      return invalid(where, "return_weight_cap must be > 0");
    for (std::size_t k : demon_dependencies(spec, d)) {
      if (k == i) return invalid(where, "depends on itself");
      if (std::find(d.depends_on.begin(), d.depends_on.end(), k) == d.depends_on.end())
        return invalid(where, fmt::format("reads demon \"{}\", which depends_on does not list "
                                          "(see fill_dependencies)",
                                          spec.demons[k].name));
    }
    for (std::size_t k : d.depends_on)
      if (k >= n || k == i)
        return invalid(where,
                       fmt::format("depends_on lists {}, which is out of range or itself", k));
  }
  if (spec.demon_order.size() != n)
    return Status::InvalidArgument(
        fmt::format("demon_order has {} entries for {} demons (see fill_dependencies)",
                    spec.demon_order.size(), n));
  std::vector<std::size_t> position(n, kNone);
  for (std::size_t p = 0; p < n; ++p) {
    const std::size_t k = spec.demon_order[p];
    if (k >= n || position[k] != kNone)
      return Status::InvalidArgument("demon_order is not a permutation of the demons");
    position[k] = p;
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k : spec.demons[i].depends_on)
      if (position[k] > position[i])
        return Status::InvalidArgument(
            fmt::format("demon_order puts demon \"{}\" before demon \"{}\", which it depends on",
                        spec.demons[i].name, spec.demons[k].name));
  return Status::Ok();
}

}  // namespace

std::size_t HordeSpec::find_signal(std::string_view name) const {
  return find_by_name(signals, name);
}
std::size_t HordeSpec::find_policy(std::string_view name) const {
  return find_by_name(policies, name);
}
std::size_t HordeSpec::find_feature_set(std::string_view name) const {
  return find_by_name(feature_sets, name);
}
std::size_t HordeSpec::find_demon(std::string_view name) const {
  return find_by_name(demons, name);
}
std::size_t HordeSpec::find_action(std::string_view name) const {
  for (std::size_t i = 0; i < actions.size(); ++i)
    if (actions[i] == name) return i;
  return kNone;
}

std::vector<std::size_t> HordeSpec::sensor_signals() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < signals.size(); ++i)
    if (!signals[i].derived()) out.push_back(i);
  return out;
}

Result<FeatureSetLayout> feature_set_layout(const FeatureSetSpec& feature_set) {
  if (feature_set.shared.size() != feature_set.config.components.size())
    return Status::InvalidArgument(
        fmt::format("feature set \"{}\": shared has {} entries for {} components", feature_set.name,
                    feature_set.shared.size(), feature_set.config.components.size()));
  Result<FeatureSet> set = FeatureSet::create(feature_set.config);
  if (!set.ok()) return set.status();
  const FeatureSet& fs = set.value();
  FeatureSetLayout out;
  out.size = fs.size();
  out.max_active = fs.max_active();
  for (std::size_t c = 0; c < fs.num_components(); ++c) {
    std::size_t active = 1;  // bias, last action
    if (const TileCoder* t = fs.tile_coder(c)) active = t->max_active();
    if (const auto* sf = std::get_if<SignalFeaturesConfig>(&feature_set.config.components[c]))
      active = sf->indices.size();
    if (feature_set.shared[c]) {
      out.shared_size += fs.component_size(c);
      out.shared_max_active += active;
    } else {
      out.stacked_size += fs.component_size(c);
      out.stacked_max_active += active;
    }
  }
  return out;
}

Status fill_dependencies(HordeSpec* spec) {
  for (std::size_t i = 0; i < spec->demons.size(); ++i) {
    DemonSpec& d = spec->demons[i];
    d.depends_on = demon_dependencies(*spec, d);
    if (std::find(d.depends_on.begin(), d.depends_on.end(), i) != d.depends_on.end())
      return invalid(d.where.str(), fmt::format("demon \"{}\" depends on itself", d.name));
  }
  std::vector<std::size_t> cycle;
  spec->demon_order = topological_order(spec->demons, &cycle);
  if (!cycle.empty()) {
    std::string msg = "dependency cycle: demon";
    for (std::size_t k : cycle) msg += fmt::format(" \"{}\" ->", spec->demons[k].name);
    msg += fmt::format(" \"{}\"", spec->demons[cycle.front()].name);
    return invalid(spec->demons[cycle.front()].where.str(), msg);
  }
  return Status::Ok();
}

Status validate(const HordeSpec& spec) {
  if (!(spec.time_step > 0) || !std::isfinite(spec.time_step))
    return Status::InvalidArgument(fmt::format("time_step {} is not > 0", spec.time_step));
  if (spec.actions.empty()) return Status::InvalidArgument("there are no actions");
  // A hash set, not find_action per action: O(n), not O(n^2), for 10^5 actions.
  std::unordered_set<std::string_view> action_names;
  for (std::size_t a = 0; a < spec.actions.size(); ++a) {
    if (spec.actions[a].empty())
      return Status::InvalidArgument(fmt::format("action {} has no name", a));
    if (!action_names.insert(spec.actions[a]).second)
      return Status::InvalidArgument(fmt::format("action \"{}\" is named twice", spec.actions[a]));
  }
  const Lookup names(spec);
  for (std::size_t i = 0; i < spec.signals.size(); ++i) {
    const SignalSpec& s = spec.signals[i];
    const std::string where = named("signal", s.name);
    if (std::string bad = check_variable_name(s.name); !bad.empty()) return invalid(where, bad);
    if (Lookup::find(names.signals, s.name) != i) return invalid(where, "is defined twice");
    if (s.derived()) {
      if (Status st = check_expression(spec, names, s.formula, "formula", i, false, kNone);
          !st.ok())
        return invalid(where, st.message());
    } else {
      for (std::size_t j = 0; j < i; ++j)
        if (spec.signals[j].sensor == s.sensor)
          return invalid(where, fmt::format("reads sensor channel \"{}\", as signal \"{}\" does",
                                            s.sensor, spec.signals[j].name));
    }
  }
  for (std::size_t f = 0; f < spec.feature_sets.size(); ++f) {
    const FeatureSetSpec& fs = spec.feature_sets[f];
    const std::string where = named("feature set", fs.name);
    if (fs.name.empty() || find_by_name(spec.feature_sets, fs.name) != f)
      return invalid(where, "needs a unique, non-empty name");
    if (fs.config.num_inputs != spec.signals.size())
      return invalid(where, fmt::format("config.num_inputs is {}, not the {} signals",
                                        fs.config.num_inputs, spec.signals.size()));
    for (const FeatureComponentConfig& c : fs.config.components)
      if (const auto* la = std::get_if<LastActionConfig>(&c);
          la != nullptr && la->num_actions != static_cast<int>(spec.actions.size()))
        return invalid(where, fmt::format("a last-action component has {} actions, not {}",
                                          la->num_actions, spec.actions.size()));
    if (Result<FeatureSetLayout> l = feature_set_layout(fs); !l.ok())
      return invalid(where, l.status().message());
  }
  if (Status s = check_policies(spec, names); !s.ok()) return s;
  return check_demons(spec, names);
}

}  // namespace horde
