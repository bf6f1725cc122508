// The engine: signals -> feature sets -> units (by dependency stage, over a
// fixed thread pool) -> values, policies and online returns. See horde.h for
// the contract and docs/architecture.md for the data path.
#include "horde/engine/horde.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <numeric>
#include <sstream>
#include <string>
#include <tuple>
#include <unordered_map>

#include "engine/horde_impl.h"
#include "engine/stage_pool.h"
#include "engine/units.h"
#include "horde/engine/finite_state.h"
#include "horde/features/action_features.h"
#include "horde/features/feature_set.h"
#include "horde/features/state_action_features.h"
#include "horde/questions/compiled_expression.h"
#include "horde/state/checkpoint.h"
#include "horde/state/state_visitor.h"
#include "horde/traces/sparse_trace.h"

namespace horde {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The key under which demons share a unit (and so a trace): everything the
// learner update depends on except the cumulant and terminal pseudo-reward.
// Compared by value, field by field, with the whole LearnerParams and
// TraceOptions in it: a field added to either is part of the key without a
// change here (tests/engine/unit_key_test.cc checks every field).
struct UnitKey {
  // A gamma or lambda: a constant by value (its text may be rounded),
  // anything else by its text.
  struct Expr {
    bool constant = false;
    double value = 0.0;
    std::string text;
    bool operator==(const Expr&) const = default;
  };
  std::size_t stage = 0;
  std::size_t feature_set = 0;
  std::size_t policy = 0;
  Expr gamma, lambda;
  std::string learner;  // the canonical name
  LearnerParams params;
  TraceOptions trace;
  OffPolicyReturn returns = OffPolicyReturn::kMatchedOnly;
  double return_weight_cap = 0.0;
  bool operator==(const UnitKey&) const = default;
};

UnitKey unit_key(const DemonSpec& d, std::size_t stage) {
  auto expr = [](const Expression& e) {
    if (e.kind == Expression::Kind::kConstant)
      return UnitKey::Expr{.constant = true, .value = e.value};
    return UnitKey::Expr{.text = e.text};
  };
  const LearnerInfo* info = find_learner(d.learner.algorithm);
  return UnitKey{.stage = stage,
                 .feature_set = d.feature_set,
                 .policy = d.policy,
                 .gamma = expr(d.gamma),
                 .lambda = expr(d.lambda),
                 .learner = std::string(info ? info->name : d.learner.algorithm),
                 .params = d.learner.params,
                 .trace = d.learner.trace,
                 .returns = d.returns,
                 .return_weight_cap = d.return_weight_cap};
}

// Hashes a few fields of the key; equal keys agree on them, and
// UnitKey::operator== decides. (std::hash<double> gives 0 and -0, which
// compare equal, the same hash.)
struct UnitKeyHash {
  std::size_t operator()(const UnitKey& k) const {
    std::size_t h = 0;
    auto mix = [&h](std::size_t v) { h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2); };
    mix(k.stage);
    mix(k.feature_set);
    mix(k.policy);
    mix(std::hash<std::string>{}(k.learner));
    for (const UnitKey::Expr* e : {&k.gamma, &k.lambda})
      mix(e->constant ? std::hash<double>{}(e->value) : std::hash<std::string>{}(e->text));
    mix(std::hash<double>{}(k.params.alpha));
    return h;
  }
};

}  // namespace

namespace {

// MemAvailable of /proc/meminfo in bytes; 0 when it cannot be read.
std::size_t available_memory() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::size_t kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb * 1024;
  return 0;
}

// As `horde check` prints sizes.
std::string gib(double bytes) {
  constexpr double kKiB = 1024.0, kMiB = kKiB * 1024, kGiB = kMiB * 1024;
  if (bytes >= kGiB) return fmt::format("{:.2f} GiB", bytes / kGiB);
  if (bytes >= kMiB) return fmt::format("{:.2f} MiB", bytes / kMiB);
  if (bytes >= kKiB) return fmt::format("{:.1f} KiB", bytes / kKiB);
  return fmt::format("{} B", bytes);
}

// What one unit will allocate, from its build alone (as UnitInfo counts it
// once built), in doubles to stay exact past 2^64 for absurd specs.
struct UnitBytes {
  double weights = 0, traces = 0, returns = 0;
  std::size_t horizon = 0;
  double total() const { return weights + traces + returns; }
};

UnitBytes unit_bytes(const HordeSpec& spec, const UnitBuild& b) {
  const DemonSpec& d = spec.demons[b.demons[0]];
  const double n = static_cast<double>(b.n_features);
  const double k = d.values == DemonSpec::Values::kState ? static_cast<double>(b.demons.size()) : 1;
  const LearnerInfo* info = find_learner(d.learner.algorithm);
  const double real = spec.engine.double_precision ? sizeof(double) : sizeof(float);
  UnitBytes u;
  u.weights = n * k * real * (info != nullptr && info->has_h ? 2.0 : 1.0);
  const TraceOptions& tr = d.learner.trace;
  u.traces = tr.kind == TraceOptions::Kind::kDense
                 ? n * sizeof(double)
                 : n * sizeof(std::int32_t) + std::min(static_cast<double>(tr.max_entries), n) *
                                                  sizeof(SparseTrace::Entry);
  const OnlineReturnSpec rs = return_spec_for(spec, d, b.demons.size());
  if (rs.n_demons > 0) {
    u.horizon = rs.horizon;
    // y, a, b, w per slot (online_return.cc), and a few per demon.
    u.returns = static_cast<double>(rs.n_demons) *
                (static_cast<double>(rs.horizon) * 4.0 * sizeof(double) + 256.0);
  }
  return u;
}

}  // namespace

Status Horde::Impl::build(bool check_memory) {
  const std::size_t n_demons = spec.demons.size();
  n_actions = spec.actions.size();
  values.assign(n_demons, kNaN);
  predictions.assign(n_demons, kNaN);
  auto sf = SignalFrame::create(spec, values);
  if (!sf.ok()) return sf.status();
  signals = std::move(sf).value();

  // Which feature sets action-value demons use: those are stacked per action.
  std::vector<bool> stack(spec.feature_sets.size(), false);
  for (const DemonSpec& d : spec.demons)
    if (d.values == DemonSpec::Values::kAction) stack[d.feature_set] = true;
  features.reserve(spec.feature_sets.size());
  for (std::size_t f = 0; f < spec.feature_sets.size(); ++f) {
    const FeatureSetSpec& fs = spec.feature_sets[f];
    auto set = FeatureSet::create(fs.config);
    if (!set.ok())
      return Status::InvalidArgument(fs.where.str() + ": feature set \"" + fs.name +
                                     "\": " + set.status().message());
    features.emplace_back(std::move(set).value());
    FeatureSlot& slot = features.back();
    slot.x[0] = slot.set.make_vector();
    slot.x[1] = slot.set.make_vector();
    if (!stack[f]) continue;
    for (int i = 0; i < 2; ++i) {
      auto sa = StateActionFeatures::create(slot.set, fs.shared, n_actions);
      if (!sa.ok())
        return Status::InvalidArgument(fs.where.str() + ": feature set \"" + fs.name +
                                       "\": " + sa.status().message());
      slot.phi.push_back(std::move(sa).value());
    }
  }

  // Policies.
  const std::size_t n_policies = spec.policies.size();
  pi[0].assign(n_policies * n_actions, 0.0);
  pi[1].assign(n_policies * n_actions, 0.0);
  policy_weights.resize(n_policies);
  policy_checks.assign(n_policies, PolicyChecks{});
  std::vector<std::vector<std::size_t>> policies_of_demon(n_demons);
  for (std::size_t p = 0; p < n_policies; ++p) {
    const PolicySpec& ps = spec.policies[p];
    switch (ps.kind) {
      case PolicySpec::Kind::kFixed:
        for (int i = 0; i < 2; ++i)
          std::copy(ps.probabilities.begin(), ps.probabilities.end(),
                    pi[i].begin() + static_cast<std::ptrdiff_t>(p * n_actions));
        break;
      case PolicySpec::Kind::kFormula:
        for (const Expression& e : ps.weights) {
          auto c = CompiledExpression::compile(e, spec, signals->values(), values);
          if (!c.ok()) return c.status();
          policy_weights[p].push_back(std::move(c).value());
        }
        break;
      default:
        policies_of_demon[ps.demon].push_back(p);
        break;
    }
  }

  // Stages: one more than the deepest dependency.
  std::vector<std::size_t> stage(n_demons, 0);
  std::size_t n_stages = 1;
  for (std::size_t d : spec.demon_order) {
    for (std::size_t dep : spec.demons[d].depends_on) stage[d] = std::max(stage[d], stage[dep] + 1);
    n_stages = std::max(n_stages, stage[d] + 1);
  }

  // Units: state-value demons grouped by key, in order of first appearance;
  // each action-value demon alone.
  std::unordered_map<UnitKey, std::size_t, UnitKeyHash> group_of_key;
  std::vector<UnitBuild> builds;
  for (std::size_t d = 0; d < n_demons; ++d) {
    const DemonSpec& ds = spec.demons[d];
    if (ds.values == DemonSpec::Values::kState) {
      UnitKey key = unit_key(ds, stage[d]);
      auto it = group_of_key.find(key);
      if (it != group_of_key.end()) {
        builds[it->second].demons.push_back(d);
        continue;
      }
      group_of_key.emplace(std::move(key), builds.size());
    }
    UnitBuild ub;
    ub.spec = &spec;
    ub.demons = {d};
    ub.stage = stage[d];
    const FeatureSlot& slot = features[ds.feature_set];
    ub.n_features = ds.values == DemonSpec::Values::kState ? slot.set.size() : slot.phi[0].size();
    ub.signals = signals->values();
    ub.demon_values = values;
    ub.own_policies = policies_of_demon[d];
    ub.double_precision = spec.engine.double_precision;
    builds.push_back(std::move(ub));
  }
  if (check_memory) {
    // Before any unit allocates: what they will take, against the limit.
    double total = 0.0, weights = 0.0, traces = 0.0, returns = 0.0;
    std::size_t worst = 0;
    double worst_bytes = -1.0;
    std::vector<UnitBytes> each;
    for (std::size_t u = 0; u < builds.size(); ++u) {
      each.push_back(unit_bytes(spec, builds[u]));
      const UnitBytes& ub = each.back();
      total += ub.total();
      weights += ub.weights;
      traces += ub.traces;
      returns += ub.returns;
      if (ub.total() > worst_bytes) {
        worst_bytes = ub.total();
        worst = u;
      }
    }
    const std::size_t available = options.memory_limit != 0 ? 0 : available_memory();
    const std::size_t limit = options.memory_limit != 0 ? options.memory_limit : available;
    if (limit != 0 && total > static_cast<double>(limit)) {
      const DemonSpec& d = spec.demons[builds[worst].demons[0]];
      const UnitBytes& w = each[worst];
      std::string why = fmt::format("{} demon(s) x {} features", builds[worst].demons.size(),
                                    builds[worst].n_features);
      if (w.returns > 0) why += fmt::format(", online returns over {} steps", w.horizon);
      return Status::InvalidArgument(fmt::format(
          "{}: demon \"{}\": the horde needs {} (weights {}, traces {}, online returns {}), more "
          "than {}; this demon's unit needs the most, {} ({}); lower [engine] return_horizon, "
          "the features or the demons{}",
          d.where.str(), d.name, gib(total), gib(weights), gib(traces), gib(returns),
          options.memory_limit != 0
              ? fmt::format("the limit of {}", gib(static_cast<double>(limit)))
              : fmt::format("the {} available (MemAvailable in /proc/meminfo)",
                            gib(static_cast<double>(available))),
          gib(w.total()), why, options.memory_limit != 0 ? ", or raise the limit" : ""));
    }
  }
  demon_unit.assign(n_demons, {0, 0});
  std::vector<std::vector<std::size_t>> units_of_stage(n_stages);
  std::vector<double> cost;
  for (std::size_t u = 0; u < builds.size(); ++u) {
    const std::string learner = spec.demons[builds[u].demons[0]].learner.algorithm;
    const LearnerInfo* info = find_learner(learner);
    if (info != nullptr && info->name == "sarsa")
      return Status::InvalidArgument(
          spec.demons[builds[u].demons[0]].where.str() + ": demon \"" +
          spec.demons[builds[u].demons[0]].name +
          "\": sarsa learns from the next action A_{t+1}, which a horde does not know when it "
          "learns; use expected-sarsa or greedy-gq");
    auto unit = make_unit(builds[u]);
    if (!unit.ok()) return unit.status();
    for (std::size_t k = 0; k < builds[u].demons.size(); ++k)
      demon_unit[builds[u].demons[k]] = {u, k};
    if (spec.demons[builds[u].demons[0]].values == DemonSpec::Values::kAction)
      action_units.push_back(u);
    units_of_stage[builds[u].stage].push_back(u);
    const FeatureSlot& slot = features[spec.demons[builds[u].demons[0]].feature_set];
    cost.push_back(static_cast<double>(builds[u].demons.size()) *
                   static_cast<double>(slot.set.max_active() + 16));
    units.push_back(std::move(unit).value());
  }

  // The plan: in each stage, units by decreasing cost to the least loaded
  // thread (a fixed assignment, so the same thread always runs a unit).
  const std::size_t threads = std::max<std::size_t>(1, options.threads);
  plans.assign(n_stages, std::vector<std::vector<std::size_t>>(threads));
  for (std::size_t s = 0; s < n_stages; ++s) {
    std::vector<std::size_t> order = units_of_stage[s];
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b2) { return cost[a] > cost[b2]; });
    std::vector<double> load(threads, 0.0);
    for (std::size_t u : order) {
      const std::size_t w =
          static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
      plans[s][w].push_back(u);
      load[w] += cost[u];
    }
    for (auto& p : plans[s]) std::sort(p.begin(), p.end());
  }
  pool = std::make_unique<StagePool>(threads);

  frame.n_actions = n_actions;
  frame.divergence_threshold = spec.engine.divergence_threshold;
  frame.x_prev.assign(features.size(), SparseView{});
  frame.x_cur.assign(features.size(), SparseView{});
  frame.phi_prev.assign(features.size(), {});
  frame.phi_cur.assign(features.size(), {});
  frame.values = values;
  frame.predictions = predictions;
  refresh_frame();
  return Status::Ok();
}

// Points the frame at the current buffers.
void Horde::Impl::refresh_frame() {
  const int prev = 1 - cur;
  for (std::size_t f = 0; f < features.size(); ++f) {
    FeatureSlot& s = features[f];
    frame.x_prev[f] = s.x[prev].view();
    frame.x_cur[f] = s.x[cur].view();
    if (s.stacked()) {
      frame.phi_prev[f] = s.phi[static_cast<std::size_t>(prev)].phis();
      frame.phi_cur[f] = s.phi[static_cast<std::size_t>(cur)].phis();
    }
  }
  frame.pi_prev = pi[prev];
  frame.pi_cur = pi[cur];
}

// Computes every feature set at S_t into the `cur` buffers, and phi(S_t, .)
// where action-value demons use the set.
void Horde::Impl::compute_features() {
  const int last = has_action ? static_cast<int>(action) : kNoAction;
  for (FeatureSlot& s : features) {
    SparseVector& x = s.x[cur];
    s.set.compute(signals->values(), last, &x);
    if (s.stacked()) s.phi[static_cast<std::size_t>(cur)].stack(x.view());
  }
}

// Fixed and formula policies at S_t (demon policies are filled by their
// demons' units during the stages).
void Horde::Impl::compute_policies() {
  std::vector<double>& p_cur = pi[cur];
  for (std::size_t p = 0; p < spec.policies.size(); ++p) {
    // Fixed policies sit in both buffers since build(); demon policies are
    // their units' to fill.
    if (spec.policies[p].kind != PolicySpec::Kind::kFormula) continue;
    formula_policy(policy_weights[p], std::span<double>(p_cur).subspan(p * n_actions, n_actions),
                   &policy_checks[p]);
  }
}

void formula_policy(std::span<const CompiledExpression> weights, std::span<double> row,
                    PolicyChecks* checks) {
  const std::size_t n_actions = row.size();
  double sum = 0.0;
  bool finite = true, nonnegative = true;
  for (std::size_t a = 0; a < n_actions; ++a) {
    const double w = weights[a].eval();
    finite = finite && std::isfinite(w);
    nonnegative = nonnegative && !(w < 0.0);
    row[a] = w;
    sum += w;
  }
  // Preferences that are not usable (not finite, negative, all zero) give
  // the uniform policy rather than a NaN ratio or a distribution that
  // hides the bad weight, and the state is counted for the policy
  // (PolicyChecks), so it is reported at the end of the run.
  const bool ok = finite && nonnegative && sum > 0.0;
  if (checks != nullptr) {
    ++checks->states;
    if (!finite)
      ++checks->nonfinite;
    else if (!nonnegative)
      ++checks->negative;
    else if (!ok)
      ++checks->all_zero;
  }
  if (!ok) {
    for (std::size_t a = 0; a < n_actions; ++a) row[a] = 1.0 / static_cast<double>(n_actions);
  } else {
    for (std::size_t a = 0; a < n_actions; ++a) row[a] /= sum;
  }
}

void Horde::Impl::gap() {
  for (auto& u : units) u->gap();
  has_state = 0;
  has_action = 0;
}

std::string Horde::Impl::layout() const {
  std::ostringstream o;
  o << "horde-layout 1; signals " << spec.signals.size() << "; actions " << n_actions
    << "; precision " << (spec.engine.double_precision ? "double" : "float") << "\n";
  for (std::size_t u = 0; u < units.size(); ++u) {
    const UnitInfo info = units[u]->info();
    o << "unit " << u << " " << info.learner << " n=" << info.n_features << " demons";
    for (std::size_t d : info.demons) o << " " << spec.demons[d].name;
    o << "\n";
  }
  return o.str();
}

void Horde::Impl::visit(StateVisitor& v, bool loading) {
  v.visit("engine/observations", counters.observations);
  v.visit("engine/updates", counters.updates);
  v.visit("engine/skipped", counters.skipped);
  v.visit("engine/held", counters.held);
  v.visit("engine/has_state", has_state);
  v.visit("engine/has_action", has_action);
  v.visit("engine/action", action);
  v.visit("engine/b", b);
  signals->visit_state(v);
  v.visit("engine/values", std::span<double>(values));
  v.visit("engine/predictions", std::span<double>(predictions));
  v.visit("engine/pi", std::span<double>(pi[cur]));
  for (std::size_t f = 0; f < features.size(); ++f) {
    FeatureSlot& s = features[f];
    const std::string p = "features/" + std::to_string(f) + "/";
    PrefixedVisitor fv(p, v);
    s.set.visit_state(fv);
    // x(S_t): indices and, when real-valued, values.
    std::vector<std::int64_t> idx;
    std::vector<double> val;
    if (!loading) {
      const SparseView x = s.x[cur].view();
      idx.assign(x.indices.begin(), x.indices.end());
      if (!x.binary()) val.assign(x.values.begin(), x.values.end());
    }
    v.visit(p + "x_indices", idx);
    v.visit(p + "x_values", val);
    if (loading) {
      SparseVector& x = s.x[cur];
      x.clear();
      bool ok = idx.size() <= x.capacity() && (val.empty() || val.size() == idx.size());
      for (std::size_t j = 0; ok && j < idx.size(); ++j) {
        if (idx[j] < 0 || static_cast<std::size_t>(idx[j]) >= s.set.size()) {
          ok = false;
          break;
        }
        const auto i = static_cast<FeatureIndex>(idx[j]);
        if (val.empty())
          x.push_back(i);
        else
          x.push_back(i, val[j]);
      }
      if (!ok && load_error.ok())
        load_error = Status::Corruption("section \"" + p +
                                        "x_indices\": the features of the current state do not "
                                        "fit feature set \"" +
                                        spec.feature_sets[f].name + "\"");
    }
  }
  for (std::size_t u = 0; u < units.size(); ++u) {
    PrefixedVisitor uv("unit/" + std::to_string(u) + "/", v);
    units[u]->visit_state(uv);
  }
}

void Horde::Impl::visit_checks(StateVisitor& v) {
  for (std::size_t u = 0; u < units.size(); ++u) {
    PrefixedVisitor uv("unit/" + std::to_string(u) + "/", v);
    units[u]->visit_checks(uv);
  }
  std::vector<std::uint64_t> flat;
  for (const PolicyChecks& p : policy_checks)
    flat.insert(flat.end(), {p.states, p.nonfinite, p.negative, p.all_zero});
  v.visit("engine/policy_checks", std::span<std::uint64_t>(flat));
  if (v.loading())
    for (std::size_t p = 0; p < policy_checks.size(); ++p)
      policy_checks[p] = PolicyChecks{.states = flat[4 * p],
                                      .nonfinite = flat[4 * p + 1],
                                      .negative = flat[4 * p + 2],
                                      .all_zero = flat[4 * p + 3]};
}

Status Horde::Impl::check_finite() {
  FiniteStateCheck check("/learner/");
  for (std::size_t u = 0; u < units.size() && check.ok(); ++u) {
    PrefixedVisitor uv("unit/" + std::to_string(u) + "/", check);
    units[u]->visit_state(uv);
  }
  return check.status();
}

Result<std::unique_ptr<Horde>> Horde::create(const HordeSpec& spec, const HordeOptions& options) {
  if (Status s = validate(spec); !s.ok()) return s;
  if (options.threads == 0) return Status::InvalidArgument("threads: expected at least 1, got 0");
  auto impl = std::make_unique<Impl>();
  impl->spec = spec;
  impl->options = options;
  if (Status s = impl->build(/*check_memory=*/true); !s.ok()) return s;
  return std::unique_ptr<Horde>(new Horde(std::move(impl)));
}

Horde::Horde(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Horde::~Horde() = default;

const HordeSpec& Horde::spec() const { return impl_->spec; }
const std::vector<std::string>& Horde::sensors() const { return impl_->signals->sensors(); }
std::size_t Horde::n_demons() const { return impl_->spec.demons.size(); }
bool Horde::has_state() const { return impl_->has_state != 0; }
void Horde::break_trajectory() { impl_->gap(); }
std::span<const double> Horde::values() const { return impl_->values; }
std::span<const double> Horde::predictions() const { return impl_->predictions; }
const HordeCounters& Horde::counters() const { return impl_->counters; }

DemonChecks Horde::checks(std::size_t k) const {
  const auto [u, j] = impl_->demon_unit[k];
  return impl_->units[u]->demon_checks(j);
}

const PolicyChecks& Horde::policy_checks(std::size_t p) const { return impl_->policy_checks[p]; }

void Horde::observe(std::span<const double> sensors, ReturnSink* sink) {
  Impl& m = *impl_;
  ++m.counters.observations;
  // A state with no action recorded breaks the chain of transitions.
  if (m.has_state && !m.has_action) m.gap();

  // Signals, in order; a missing reading is held or skips the observation.
  SignalCounters sc;
  const bool complete = m.signals->compute(sensors, &sc);
  m.counters.held += sc.held;
  m.counters.skipped += sc.skipped;
  if (!complete) {
    m.gap();
    return;
  }

  const bool learn = m.has_state && m.has_action;
  m.cur = 1 - m.cur;
  m.compute_features();
  m.compute_policies();
  m.refresh_frame();
  m.frame.learn = learn;
  m.frame.action = static_cast<std::size_t>(m.action);
  m.frame.b = m.b;
  m.frame.step = m.counters.updates;
  m.frame.obs = m.counters.observations - 1;
  m.frame.parallel_returns = sink == nullptr;
  auto body = [&m](std::size_t u) { m.units[u]->step(m.frame); };
  for (const auto& plan : m.plans) m.pool->run(plan, body);
  if (sink != nullptr)
    for (auto& u : m.units) u->returns_step(m.frame, sink);
  if (learn) ++m.counters.updates;
  m.sum_unit_counters();
  m.has_state = 1;
  m.has_action = 0;
}

void Horde::act(std::size_t action, double b) {
  Impl& m = *impl_;
  if (!m.has_state) return;
  m.action = action;
  m.b = b;
  m.has_action = 1;
  for (std::size_t u : m.action_units) m.units[u]->act(action, m.predictions);
}

bool Horde::behaviour(std::span<double> probs) const {
  const Impl& m = *impl_;
  if (m.spec.behaviour == kNone) return false;
  const double* row = m.pi[m.cur].data() + m.spec.behaviour * m.n_actions;
  std::copy(row, row + m.n_actions, probs.begin());
  return true;
}

void Horde::policy(std::size_t p, std::span<double> probs) const {
  const Impl& m = *impl_;
  const double* row = m.pi[m.cur].data() + p * m.n_actions;
  std::copy(row, row + m.n_actions, probs.begin());
}

const ReturnStats& Horde::return_stats(std::size_t k) const {
  const auto [u, j] = impl_->demon_unit[k];
  const ReturnStats* s = impl_->units[u]->return_stats(j);
  return s != nullptr ? *s : impl_->empty_stats;
}

std::string Horde::return_summary(std::size_t k) const {
  const auto [u, j] = impl_->demon_unit[k];
  return impl_->units[u]->return_summary(j);
}

bool Horde::frozen(std::size_t k) const {
  const auto [u, j] = impl_->demon_unit[k];
  return impl_->units[u]->frozen(j);
}

std::uint64_t Horde::frozen_at(std::size_t k) const {
  const auto [u, j] = impl_->demon_unit[k];
  return impl_->units[u]->frozen_at(j);
}

std::vector<UnitInfo> Horde::units() const {
  std::vector<UnitInfo> out;
  for (const auto& u : impl_->units) out.push_back(u->info());
  return out;
}

double Horde::bytes_touched_per_step() const {
  double bytes = 0.0;
  for (const auto& u : impl_->units) bytes += u->bytes_touched(impl_->frame);
  return bytes;
}

std::size_t Horde::memory_bytes() const {
  std::size_t bytes = 0;
  for (const auto& u : impl_->units) {
    const UnitInfo i = u->info();
    bytes += i.weight_bytes + i.trace_bytes + i.return_bytes;
  }
  return bytes;
}

std::vector<double> Horde::weights(std::size_t k) const {
  const auto [u, j] = impl_->demon_unit[k];
  return impl_->units[u]->weights(j);
}

Status Horde::save(const std::string& path) const {
  CheckpointWriter writer;
  const std::string layout = impl_->layout();
  writer.add_string("horde/layout", layout);
  StateSaver saver("", &writer);
  impl_->visit(saver, /*loading=*/false);
  impl_->visit_checks(saver);
  if (!writer.status().ok()) return writer.status();
  return writer.write_atomically(path);
}

Status Horde::restore(const std::string& path) {
  auto ckpt = Checkpoint::read(path);
  if (!ckpt.ok()) return ckpt.status();
  const Checkpoint& c = ckpt.value();
  auto layout = c.string("horde/layout");
  if (!layout.ok())
    return Status::Corruption(path + ": not a horde checkpoint: " + layout.status().message());
  auto fresh = std::make_unique<Impl>();
  fresh->spec = impl_->spec;
  fresh->options = impl_->options;
  if (Status s = fresh->build(); !s.ok()) return s;
  if (layout.value() != fresh->layout())
    return Status::InvalidArgument(path +
                                   ": the checkpoint was written by a horde with other demons, "
                                   "learners or features; this horde is:\n" +
                                   fresh->layout() + "the checkpoint's is:\n" +
                                   std::string(layout.value()));
  StateLoader loader("", c);
  fresh->visit(loader, /*loading=*/true);
  if (c.has("engine/policy_checks")) fresh->visit_checks(loader);
  if (!loader.status().ok()) return Status::Corruption(path + ": " + loader.status().message());
  if (!fresh->load_error.ok()) return fresh->load_error;
  if (Status s = fresh->check_finite(); !s.ok())
    return Status::Corruption(path + ": " + s.message());
  // The stacked features of S_t follow from x(S_t).
  fresh->restack_current();
  fresh->sum_unit_counters();
  fresh->refresh_frame();
  impl_ = std::move(fresh);
  return Status::Ok();
}

}  // namespace horde
