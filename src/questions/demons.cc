// The demons of a horde file: [[demon]] (prediction demons), [[control]]
// (control demons) and the generated ones; their learners, checked against
// the registry; and the order their dependencies impose.
#include <fmt/format.h>

#include <algorithm>
#include <functional>
#include <queue>
#include <unordered_map>

#include "horde/features/action_features.h"
#include "questions/loader.h"

namespace horde::questions_internal {
namespace {

bool before(const SourceLocation& a, const SourceLocation& b) {
  return a.line != b.line ? a.line < b.line : a.column < b.column;
}

constexpr std::string_view kPredictionKeys[] = {
    "name",     "policy", "features", "values",  "cumulant",          "gamma",
    "terminal", "lambda", "learner",  "returns", "return_weight_cap", "output"};
constexpr std::string_view kControlKeys[] = {
    "name",    "features", "cumulant",          "gamma", "terminal", "lambda",
    "learner", "returns",  "return_weight_cap", "output"};
constexpr std::string_view kLearnerKeys[] = {"algorithm", "alpha",   "alpha_h", "eta",     "beta",
                                             "zeta",      "psi0",    "psi_max", "rho_bar", "c_bar",
                                             "tdrc_beta", "epsilon", "trace"};

// The LearnerParams field each learner key sets.
struct ParamField {
  std::string_view key;
  double LearnerParams::*field;
};
constexpr ParamField kParamFields[] = {
    {"alpha", &LearnerParams::alpha},         {"alpha_h", &LearnerParams::alpha_h},
    {"beta", &LearnerParams::beta},           {"zeta", &LearnerParams::zeta},
    {"psi0", &LearnerParams::psi0},           {"psi_max", &LearnerParams::psi_max},
    {"rho_bar", &LearnerParams::rho_bar},     {"c_bar", &LearnerParams::c_bar},
    {"tdrc_beta", &LearnerParams::tdrc_beta}, {"epsilon", &LearnerParams::epsilon},
};

std::string learner_names(bool control) {
  std::string out;
  for (const LearnerInfo& i : learners())
    if (i.control == control && i.name != "gq" && i.name != "sarsa")
      out += fmt::format("{}{}", out.empty() ? "" : ", ", i.name);
  return out;
}

std::string reads_list(const LearnerInfo& info) {
  std::string out;
  for (const std::string_view field : info.uses)
    out += fmt::format("{}{}", out.empty() ? "" : ", ", field);
  return out;
}

// The key a registry message ("parameter alpha = ...") is about, if present.
std::string_view key_of_message(const TableReader& r, const std::string& message) {
  for (std::string_view lead : {"parameters ", "parameter "}) {
    if (!message.starts_with(lead)) continue;
    const std::string_view rest = std::string_view(message).substr(lead.size());
    for (const ParamField& f : kParamFields) {
      if (!rest.starts_with(f.key) || rest.size() <= f.key.size() || rest[f.key.size()] != ' ')
        continue;
      if (r.has(f.key)) return f.key;
      if (f.key == "alpha_h" && r.has("eta")) return "eta";
    }
  }
  return {};
}

TraceOptions read_trace(const TableReader& lr) {
  TraceOptions t;
  const toml::table* tt = lr.opt_table("trace");
  if (tt == nullptr) return t;
  const TableReader r(lr.source(), *tt, lr.context() + " trace",
                      {"kind", "threshold", "max_entries"}, lr.bindings());
  t.kind = r.choice("kind", {"sparse", "dense"}, 0) == 1 ? TraceOptions::Kind::kDense
                                                         : TraceOptions::Kind::kSparse;
  t.threshold = r.number("threshold", t.threshold);
  t.max_entries = static_cast<std::size_t>(
      r.integer("max_entries", static_cast<std::int64_t>(t.max_entries), 1, std::int64_t{1} << 40));
  if (std::string bad = validate(t); !bad.empty()) r.fail_here(bad);
  return t;
}

LearnerSpec read_learner(const TableReader& dr, const DemonSpec& d) {
  const toml::table* t = dr.opt_table("learner");
  if (t == nullptr) dr.missing("learner");
  const TableReader r(dr.source(), *t, dr.context() + " learner", kLearnerKeys, dr.bindings());
  LearnerSpec spec;
  const std::string algorithm = r.string("algorithm");
  const LearnerInfo* info = find_learner(algorithm);
  if (info == nullptr) {
    std::vector<std::string> all;
    for (const LearnerInfo& i : learners()) all.emplace_back(i.name);
    r.fail_at("algorithm", fmt::format("unknown learner \"{}\"{}; learners are: {}", algorithm,
                                       did_you_mean(algorithm, all), name_list(all, 100)));
  }
  spec.algorithm = std::string(info->name);

  // What kind of learner the demon needs.
  const bool control_demon = d.kind == DemonSpec::Kind::kControl;
  if (control_demon && !info->control)
    r.fail_at("algorithm",
              fmt::format("\"{}\" is a prediction learner (it learns state values); a control "
                          "demon needs a control learner: {}",
                          info->name, learner_names(true)));
  if (info->name == "sarsa")
    r.fail_at("algorithm",
              "sarsa learns from the next action A_{t+1}, which a horde does not know when it "
              "learns S_t -> S_{t+1}; use expected-sarsa or greedy-gq");
  if (control_demon && info->name == "gq")
    r.fail_at("algorithm",
              "\"gq\" learns the action values of a given target policy; a control demon's "
              "target is greedy in its own values: use greedy-gq (or " +
                  learner_names(true) + ")");
  if (!control_demon && d.values == DemonSpec::Values::kState && info->control)
    r.fail_at("algorithm",
              fmt::format("\"{}\" learns action values, but the demon has values = \"state\"; "
                          "use a prediction learner ({}), or values = \"action\" with gq",
                          info->name, learner_names(false)));
  if (!control_demon && d.values == DemonSpec::Values::kAction && info->name != "gq")
    r.fail_at("algorithm",
              fmt::format("a demon with values = \"action\" and a given target policy needs the "
                          "learner gq (GQ(lambda)), not \"{}\"{}",
                          info->name,
                          info->control ? "; for a greedy target write a [[control]] demon"
                                        : " (a prediction learner: use values = \"state\")"));

  // The parameters: each must be one the learner reads.
  for (const ParamField& f : kParamFields) {
    if (!r.has(f.key)) continue;
    if (!uses_param(*info, f.key))
      r.fail_at(f.key, fmt::format("learner \"{}\" does not read {}; it reads: {}", info->name,
                                   f.key, reads_list(*info)));
    spec.params.*f.field = r.number(f.key, 0.0);
  }
  if (uses_param(*info, "alpha") && !r.has("alpha")) r.missing("alpha");
  if (r.has("eta")) {
    if (!uses_param(*info, "alpha_h"))
      r.fail_at("eta", fmt::format("eta sets alpha_h = eta * alpha, and learner \"{}\" does not "
                                   "read alpha_h; it reads: {}",
                                   info->name, reads_list(*info)));
    if (r.has("alpha_h")) r.fail_at("eta", "give alpha_h or eta (alpha_h = eta * alpha), not both");
    const double eta = r.number("eta", 0.0);
    if (!(eta >= 0)) r.fail_at("eta", "expected a number >= 0");
    spec.params.alpha_h = eta * spec.params.alpha;
  }
  // alpha_h has no default that suits every problem, and 0 would freeze h at
  // zero and silently make a gradient learner a TD learner; the same words as
  // `horde learn` and the Python module.
  if (uses_param(*info, "alpha_h") && !r.has("alpha_h") && !r.has("eta"))
    r.fail_here(fmt::format(
        "algorithm {} needs the step size of h: give eta (alpha_h = eta * alpha) or alpha_h",
        info->name));
  spec.trace = read_trace(r);
  if (Status s = validate(spec); !s.ok()) {
    const std::string_view key = key_of_message(r, s.message());
    if (!key.empty()) r.fail_at(key, s.message());
    r.fail_here(s.message());
  }
  return spec;
}

// Checks a constant that must be in [0, 1].
void check_unit(const TableReader& r, std::string_view key, const Expression& e) {
  if (e.kind == Expression::Kind::kConstant && !(e.value >= 0 && e.value <= 1))
    fail(e.where,
         fmt::format("{}: {}: expected a value in [0, 1], got {}", r.context(), key, e.value));
}

bool reads_demon(const Expression& e, std::size_t k) {
  if (e.kind == Expression::Kind::kDemon) return e.index == k;
  return std::find(e.demons.begin(), e.demons.end(), k) != e.demons.end();
}

bool greedy_kind(PolicySpec::Kind k) {
  return k == PolicySpec::Kind::kGreedy || k == PolicySpec::Kind::kEpsilonGreedy ||
         k == PolicySpec::Kind::kSoftmax;
}

DemonSpec read_demon(const Source& src, const DemonSource& ds, std::size_t index,
                     const Names& names, const HordeSpec& spec, SourceLocation* policy_where,
                     std::vector<bool>* phi_checked) {
  const std::string context = ds.context();
  if (ds.control) {
    if (ds.table->get("policy") != nullptr)
      fail(src.at(*ds.table->get("policy")),
           context +
               ": policy: a control demon's target policy is greedy in its own action "
               "values, so it takes no policy (for a given target policy write a [[demon]] "
               "with values = \"action\" and learner gq)");
    if (ds.table->get("values") != nullptr)
      fail(src.at(*ds.table->get("values")),
           context + ": values: a control demon always learns action values");
  }
  const Bindings* b = ds.bindings ? &*ds.bindings : nullptr;
  const TableReader r = ds.control ? TableReader(src, *ds.table, context, kControlKeys, b)
                                   : TableReader(src, *ds.table, context, kPredictionKeys, b);
  DemonSpec d;
  d.name = ds.name;
  d.where = ds.where;
  d.kind = ds.control ? DemonSpec::Kind::kControl : DemonSpec::Kind::kPrediction;
  d.values = ds.control || r.choice("values", {"state", "action"}, 0) == 1
                 ? DemonSpec::Values::kAction
                 : DemonSpec::Values::kState;
  if (!ds.control) {
    const std::string policy = r.string("policy");
    d.policy = spec.find_policy(policy);
    *policy_where = r.where("policy");
    if (d.policy == kNone) {
      std::vector<std::string> all;
      for (const PolicySpec& p : spec.policies) all.push_back(p.name);
      r.fail_at("policy",
                fmt::format("unknown policy \"{}\"{}; policies are: {}", policy,
                            did_you_mean(policy, all), all.empty() ? "(none)" : name_list(all)));
    }
  }
  const std::string features = r.string("features");
  d.feature_set = spec.find_feature_set(features);
  if (d.feature_set == kNone) {
    std::vector<std::string> all;
    for (const FeatureSetSpec& f : spec.feature_sets) all.push_back(f.name);
    r.fail_at("features",
              fmt::format("unknown feature set \"{}\"{}; feature sets are: {}", features,
                          did_you_mean(features, all), all.empty() ? "(none)" : name_list(all)));
  }
  const Scope scope{
      .visible_signals = names.signals.size(), .demons = true, .reader = "a demon's expression"};
  d.cumulant = read_expression(r, r.require("cumulant"), "cumulant", names, scope);
  d.gamma = read_expression(r, r.require("gamma"), "gamma", names, scope);
  check_unit(r, "gamma", d.gamma);
  if (r.has("terminal"))
    d.terminal = read_expression(r, r.require("terminal"), "terminal", names, scope);
  if (r.has("lambda")) d.lambda = read_expression(r, r.require("lambda"), "lambda", names, scope);
  check_unit(r, "lambda", d.lambda);
  for (const auto& [key, e] :
       {std::pair<std::string_view, const Expression*>{"cumulant", &d.cumulant},
        {"terminal", &d.terminal},
        {"gamma", &d.gamma},
        {"lambda", &d.lambda}})
    if (reads_demon(*e, index))
      fail(e->where, fmt::format("{}: {}: a demon may not read its own value (\"{}\")", context,
                                 key, d.name));
  d.learner = read_learner(r, d);
  switch (r.choice("returns", {"matched", "importance", "on-policy"}, 0)) {
    case 0:
      d.returns = OffPolicyReturn::kMatchedOnly;
      break;
    case 1:
      d.returns = OffPolicyReturn::kImportanceSampled;
      break;
    default:
      d.returns = OffPolicyReturn::kOnPolicy;
      break;
  }
  if (r.has("return_weight_cap")) {
    if (d.returns != OffPolicyReturn::kImportanceSampled)
      r.fail_at("return_weight_cap", "only returns = \"importance\" takes a weight cap");
    d.return_weight_cap = r.number("return_weight_cap", 1.0);
    if (!(d.return_weight_cap > 0)) r.fail_at("return_weight_cap", "expected a number > 0");
  }
  d.output = r.boolean("output", true);
  if (d.values == DemonSpec::Values::kAction && !(*phi_checked)[d.feature_set]) {
    // phi(s, a) must fit a FeatureIndex (checked once per feature set).
    (*phi_checked)[d.feature_set] = true;
    const Result<FeatureSetLayout> layout = feature_set_layout(spec.feature_sets[d.feature_set]);
    if (layout.ok()) {
      const FeatureSetLayout& l = layout.value();
      const Result<ActionStacker> st =
          ActionStacker::create({.num_actions = spec.actions.size(),
                                 .state_size = l.stacked_size,
                                 .state_max_active = l.stacked_max_active,
                                 .shared_size = l.shared_size,
                                 .shared_max_active = l.shared_max_active});
      if (!st.ok()) r.fail_at("features", st.status().message());
    }
  }
  return d;
}

}  // namespace

std::string DemonSource::context() const {
  std::string out = fmt::format("{} \"{}\"", control ? "control demon" : "demon", excerpt(name));
  if (bindings) out += fmt::format(" (generated with {})", bindings->describe());
  return out;
}

std::vector<DemonSource> collect_demons(const Source& src, const toml::table& root,
                                        const Names& names, const HordeSpec& spec) {
  struct Entry {
    const toml::table* table;
    std::string_view kind;
    SourceLocation where;
  };
  std::vector<Entry> entries;
  for (std::string_view kind : {"demon", "control", "generate"}) {
    const toml::node* n = root.get(kind);
    if (n == nullptr) continue;
    if (!n->is_array())
      fail(src.at(*n), fmt::format("{}: expected an array of tables ([[{}]]), got {}", kind, kind,
                                   type_name(*n)));
    for (const toml::node& e : *n->as_array()) {
      if (!e.is_table())
        fail(src.at(e), fmt::format("{}: expected tables, got {}", kind, type_name(e)));
      entries.push_back({e.as_table(), kind, src.at(e)});
    }
  }
  std::stable_sort(entries.begin(), entries.end(),
                   [](const Entry& a, const Entry& b) { return before(a.where, b.where); });

  std::vector<DemonSource> out;
  for (const Entry& e : entries) {
    if (e.kind == "generate") {
      for (DemonSource& d : expand_generator(src, *e.table, names, spec))
        out.push_back(std::move(d));
      continue;
    }
    DemonSource d;
    d.table = e.table;
    d.control = e.kind == "control";
    d.where = e.where;
    const std::string kind = d.control ? "control demon" : "demon";
    const toml::node* name = e.table->get("name");
    if (name == nullptr) fail(e.where, kind + ": missing required key \"name\"");
    if (!name->is_string()) wrong_type(src, *name, kind, "name", "a string");
    d.name = name->as_string()->get();
    d.name_where = src.at(*name);
    out.push_back(std::move(d));
  }
  std::unordered_map<std::string, std::size_t> seen;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const DemonSource& d = out[i];
    if (std::string bad = check_variable_name(d.name); !bad.empty())
      fail(d.name_where, fmt::format("{}: name: {}", d.context(), bad));
    if (const std::size_t s = names.signal(d.name); s != kNone)
      fail(d.name_where,
           fmt::format("{}: name: \"{}\" already names a signal (at {}); expressions could not "
                       "tell them apart",
                       d.context(), d.name, spec.signals[s].where.str()));
    const auto [it, fresh] = seen.emplace(d.name, i);
    if (!fresh)
      fail(d.name_where, fmt::format("{}: name: demon \"{}\" is already defined at {}", d.context(),
                                     d.name, out[it->second].name_where.str()));
  }
  return out;
}

std::vector<std::size_t> demon_dependencies(const HordeSpec& spec, const DemonSpec& d) {
  std::vector<std::size_t> out;
  for (const Expression* e : {&d.cumulant, &d.terminal, &d.gamma, &d.lambda}) {
    if (e->kind == Expression::Kind::kDemon) out.push_back(e->index);
    if (e->kind == Expression::Kind::kFormula)
      out.insert(out.end(), e->demons.begin(), e->demons.end());
  }
  if (d.policy < spec.policies.size()) {
    const PolicySpec& p = spec.policies[d.policy];
    if (greedy_kind(p.kind) && p.demon != kNone) out.push_back(p.demon);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<std::size_t> topological_order(const std::vector<DemonSpec>& demons,
                                           std::vector<std::size_t>* cycle) {
  const std::size_t n = demons.size();
  std::vector<std::size_t> waiting(n, 0);            // unmet dependencies
  std::vector<std::vector<std::size_t>> readers(n);  // who depends on k
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j : demons[k].depends_on) {
      if (j >= n) continue;
      ++waiting[k];
      readers[j].push_back(k);
    }
  std::priority_queue<std::size_t, std::vector<std::size_t>, std::greater<>> ready;
  for (std::size_t k = 0; k < n; ++k)
    if (waiting[k] == 0) ready.push(k);
  std::vector<std::size_t> order;
  while (!ready.empty()) {
    const std::size_t k = ready.top();
    ready.pop();
    order.push_back(k);
    for (std::size_t r : readers[k])
      if (--waiting[r] == 0) ready.push(r);
  }
  if (order.size() == n) return order;
  // Every demon left waits on another one left: walk those edges from the
  // first one until a demon repeats.
  std::vector<std::size_t> path;
  std::vector<std::size_t> seen_at(n, kNone);
  std::size_t k = 0;
  while (waiting[k] == 0) ++k;
  while (seen_at[k] == kNone) {
    seen_at[k] = path.size();
    path.push_back(k);
    std::size_t next = kNone;
    for (std::size_t j : demons[k].depends_on)
      if (j < n && waiting[j] != 0 && j < next) next = j;
    k = next;
  }
  std::vector<std::size_t> c(path.begin() + static_cast<std::ptrdiff_t>(seen_at[k]), path.end());
  std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
  if (cycle != nullptr) *cycle = std::move(c);
  return {};
}

void read_demons(const Source& src, const std::vector<DemonSource>& sources, const Names& names,
                 const std::vector<PendingGreedy>& greedy, HordeSpec* spec) {
  std::vector<SourceLocation> policy_where(sources.size());
  std::vector<bool> phi_checked(spec->feature_sets.size(), false);
  spec->demons.reserve(sources.size());
  for (std::size_t i = 0; i < sources.size(); ++i)
    spec->demons.push_back(
        read_demon(src, sources[i], i, names, *spec, &policy_where[i], &phi_checked));

  for (const PendingGreedy& g : greedy) {
    PolicySpec& p = spec->policies[g.policy];
    p.demon = names.demon(g.demon);
    if (p.demon == kNone)
      fail(g.where, fmt::format("policy \"{}\": greedy: unknown demon \"{}\"{}; demons are: {}",
                                p.name, g.demon, did_you_mean(g.demon, names.demons),
                                names.demons.empty() ? "(none)" : name_list(names.demons)));
    if (spec->demons[p.demon].values != DemonSpec::Values::kAction)
      fail(g.where, fmt::format("policy \"{}\": greedy: demon \"{}\" learns state values; a "
                                "greedy policy needs a demon with action values (values = "
                                "\"action\", or a [[control]] demon)",
                                p.name, g.demon));
  }

  for (std::size_t i = 0; i < spec->demons.size(); ++i) {
    DemonSpec& d = spec->demons[i];
    if (d.policy != kNone && greedy_kind(spec->policies[d.policy].kind) &&
        spec->policies[d.policy].demon == i)
      fail(policy_where[i],
           fmt::format("{}: policy: policy \"{}\" is greedy in this demon's own values, so the "
                       "demon would depend on itself; write it as a [[control]] demon",
                       sources[i].context(), spec->policies[d.policy].name));
    d.depends_on = demon_dependencies(*spec, d);
  }

  std::vector<std::size_t> cycle;
  spec->demon_order = topological_order(spec->demons, &cycle);
  if (!cycle.empty()) {
    std::string msg = "dependency cycle: demon";
    for (std::size_t k : cycle) msg += fmt::format(" \"{}\" ->", spec->demons[k].name);
    msg += fmt::format(
        " \"{}\" (a demon depends on the demons its expressions read and on the "
        "demon its policy is greedy in)",
        spec->demons[cycle.front()].name);
    fail(spec->demons[cycle.front()].where, msg);
  }
}

}  // namespace horde::questions_internal
