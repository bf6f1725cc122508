// Loading a horde file (docs/horde-file.md): the TOML is parsed by toml++,
// then each section is read in dependency order — [clock], [actions],
// [engine], [[signal]], [[feature_set]], [[policy]], [behaviour], then the
// demons ([[demon]], [[control]], [[generate]]; demons.cc, generators.cc).
#include "horde/questions/horde_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_set>

#include "horde/features/feature_set.h"
#include "questions/loader.h"

namespace horde {
namespace {

using namespace questions_internal;  // NOLINT: this file is the loader

// Calls fn(table, index) for each table of the array of tables `key`
// (written [[path]]).
template <typename Fn>
void for_each_table(const TableReader& r, std::string_view key, Fn fn, std::string_view path = {}) {
  const toml::node* n = r.find(key);
  if (n == nullptr) return;
  if (!n->is_array())
    fail(r.source().at(*n), fmt::format("{}: expected an array of tables ([[{}]]), got {}", key,
                                        path.empty() ? key : path, type_name(*n)));
  const toml::array& a = *n->as_array();
  for (std::size_t i = 0; i < a.size(); ++i) {
    const toml::node& e = *a.get(i);
    if (!e.is_table())
      fail(r.source().at(e), fmt::format("{}: expected tables, got {}", key, type_name(e)));
    fn(*e.as_table(), i);
  }
}

const toml::table* section(const TableReader& root, std::string_view key) {
  const toml::node* n = root.find(key);
  if (n == nullptr) return nullptr;
  if (!n->is_table())
    fail(root.source().at(*n),
         fmt::format("{}: expected a table ([{}]), got {}", key, key, type_name(*n)));
  return n->as_table();
}

void read_clock(const Source& src, const TableReader& root, HordeSpec* spec) {
  const toml::table* t = section(root, "clock");
  if (t == nullptr) return;
  TableReader r(src, *t, "[clock]", {"step"});
  spec->time_step = r.number("step", spec->time_step);
  if (!(spec->time_step > 0)) r.fail_at("step", "expected seconds per step > 0");
}

void read_actions(const Source& src, const TableReader& root, HordeSpec* spec) {
  const toml::table* t = section(root, "actions");
  if (t == nullptr) root.missing("actions");
  TableReader r(src, *t, "[actions]", {"names"});
  const toml::array* names = r.opt_array("names");
  if (names == nullptr) r.missing("names");
  if (names->empty()) r.fail_at("names", "expected at least one action");
  std::unordered_set<std::string> seen;  // O(n) for 10^5 actions, not O(n^2)
  for (const toml::node& n : *names) {
    if (!n.is_string()) wrong_type(src, n, "[actions]", "names", "strings");
    const std::string name = n.as_string()->get();
    if (name.empty()) fail(src.at(n), "[actions]: names: an action name may not be empty");
    if (std::string bad = check_name_length(name); !bad.empty())
      fail(src.at(n), "[actions]: names: " + bad);
    if (!seen.insert(name).second)
      fail(src.at(n), fmt::format("[actions]: names: action \"{}\" is named twice", name));
    spec->actions.push_back(name);
  }
}

void read_engine(const Source& src, const TableReader& root, HordeSpec* spec) {
  const toml::table* t = section(root, "engine");
  if (t == nullptr) return;
  TableReader r(
      src, *t, "[engine]",
      {"precision", "divergence_threshold", "return_epsilon", "return_horizon", "online_returns"});
  EngineSpec& e = spec->engine;
  e.double_precision = r.choice("precision", {"float", "double"}, e.double_precision ? 1 : 0) == 1;
  e.divergence_threshold = r.number("divergence_threshold", e.divergence_threshold, true);
  if (!(e.divergence_threshold > 0)) r.fail_at("divergence_threshold", "expected a number > 0");
  e.return_epsilon = r.number("return_epsilon", e.return_epsilon);
  if (!(e.return_epsilon > 0 && e.return_epsilon < 1))
    r.fail_at("return_epsilon", "expected a number in (0, 1)");
  e.return_horizon = static_cast<std::size_t>(r.integer(
      "return_horizon", static_cast<std::int64_t>(e.return_horizon), 0, std::int64_t{1} << 40));
  e.online_returns = r.boolean("online_returns", e.online_returns);
}

constexpr std::string_view kSignalKeys[] = {"name", "sensor", "formula", "missing"};

// The signals' names (and whether each is derived), before any formula is
// read: the demons' names are collected in between, so that a formula that
// reads a later signal or a demon is told so.
std::vector<const toml::table*> read_signal_names(const Source& src, const TableReader& root,
                                                  HordeSpec* spec, Names* names) {
  std::vector<const toml::table*> tables;
  for_each_table(root, "signal", [&](const toml::table& t, std::size_t) {
    tables.push_back(&t);
    TableReader r(src, t, named_context("signal", t), kSignalKeys);
    SignalSpec s;
    s.name = r.string("name");
    s.where = r.where();
    if (std::string bad = check_variable_name(s.name); !bad.empty()) r.fail_at("name", bad);
    if (const std::size_t prev = spec->find_signal(s.name); prev != kNone)
      r.fail_at("name", fmt::format("signal \"{}\" is already defined at {}", s.name,
                                    spec->signals[prev].where.str()));
    if (!r.has("formula")) s.sensor = s.name;  // for now: marks a sensor
    names->add_signal(s.name);
    spec->signals.push_back(std::move(s));
  });
  return tables;
}

void read_signals(const Source& src, const std::vector<const toml::table*>& tables,
                  const Names& names, HordeSpec* spec) {
  for (std::size_t i = 0; i < tables.size(); ++i) {
    SignalSpec& s = spec->signals[i];
    TableReader r(src, *tables[i], fmt::format("signal \"{}\"", s.name), kSignalKeys);
    s.missing =
        r.choice("missing", {"skip", "hold"}, 0) == 1 ? MissingPolicy::kHold : MissingPolicy::kSkip;
    if (r.has("formula")) {
      if (r.has("sensor"))
        r.fail_at("sensor", "a signal is either a sensor or a formula, not both");
      s.formula = read_expression(
          r, r.require("formula"), "formula", names,
          Scope{.visible_signals = i, .demons = false, .reader = "a signal's formula"});
      continue;
    }
    s.sensor = r.opt_string("sensor").value_or(s.name);
    if (s.sensor.empty()) r.fail_at("sensor", "a sensor channel name may not be empty");
    for (std::size_t j = 0; j < i; ++j)
      if (spec->signals[j].sensor == s.sensor)
        r.fail_at(r.has("sensor") ? "sensor" : "name",
                  fmt::format("sensor channel \"{}\" is already read by signal \"{}\"", s.sensor,
                              spec->signals[j].name));
  }
}

// Puts a tile coder's complaint at the key it is about.
std::string_view tile_error_key(std::string_view message) {
  if (message.find("num_tilings") != std::string_view::npos) return "tilings";
  if (message.find("memory_size") != std::string_view::npos ||
      message.find("exact number of tiles") != std::string_view::npos)
    return "memory";
  return "inputs";
}

TileCoderConfig read_tiles(const TableReader& r, const HordeSpec& spec, const std::string& name) {
  const Source& src = r.source();
  TileCoderConfig c;
  c.name = name;
  const toml::array* inputs = r.opt_array("inputs");
  if (inputs == nullptr) r.missing("inputs");
  if (inputs->empty()) r.fail_at("inputs", "expected at least one input");
  for (std::size_t k = 0; k < inputs->size(); ++k) {
    const toml::node& n = *inputs->get(k);
    if (!n.is_table())
      wrong_type(src, n, r.context(), "inputs",
                 "tables like { signal = \"x\", min = 0, max = 1, tiles = 8 }");
    TableReader in(src, *n.as_table(), fmt::format("{} input {}", r.context(), k),
                   {"signal", "min", "max", "tiles", "wrap"});
    const std::string signal = in.string("signal");
    const std::size_t index = spec.find_signal(signal);
    if (index == kNone) {
      std::vector<std::string> all;
      for (const SignalSpec& s : spec.signals) all.push_back(s.name);
      in.fail_at("signal", fmt::format("unknown signal \"{}\"{}; signals are: {}", signal,
                                       did_you_mean(signal, all), name_list(all)));
    }
    TileInput t;
    t.index = index;
    t.min = in.require_number("min");
    t.max = in.require_number("max");
    if (!(t.min < t.max)) in.fail_at("max", fmt::format("expected max > min = {}", t.min));
    t.tiles = static_cast<int>(in.require_integer("tiles", 1, std::int64_t{1} << 30));
    t.wrap = in.boolean("wrap", false);
    c.inputs.push_back(t);
  }
  c.num_tilings = static_cast<int>(r.require_integer("tilings", 1, 65536));
  c.layout = r.choice("layout", {"joint", "independent"}, 0) == 1 ? TilingLayout::kIndependent
                                                                  : TilingLayout::kJoint;
  c.backend =
      r.choice("backend", {"iht", "hashed"}, 0) == 1 ? TileBackend::kHashed : TileBackend::kIHT;
  if (c.backend == TileBackend::kHashed && !r.has("memory")) r.missing("memory");
  if (c.backend != TileBackend::kHashed && r.has("seed"))
    r.fail_at("seed", "a seed is for backend = \"hashed\" only");
  c.memory_size = static_cast<std::size_t>(
      r.integer("memory", 0, 0, static_cast<std::int64_t>(tiles3::IHT::kMaxSize)));
  c.hash_seed =
      static_cast<std::uint64_t>(r.integer("seed", 0, 0, std::numeric_limits<std::int64_t>::max()));
  Result<TileCoder> coder = TileCoder::create(c);
  if (!coder.ok()) {
    std::string msg = coder.status().message();
    const std::string prefix = fmt::format("tile coder '{}': ", name);
    if (msg.starts_with(prefix)) msg.erase(0, prefix.size());
    const std::string_view key = tile_error_key(msg);
    if (r.has(key)) r.fail_at(key, msg);
    r.fail_here(msg);
  }
  return c;
}

void read_feature_sets(const Source& src, const TableReader& root, HordeSpec* spec) {
  for_each_table(root, "feature_set", [&](const toml::table& t, std::size_t) {
    TableReader r(src, t, named_context("feature set", t), {"name", "component"});
    FeatureSetSpec fs;
    fs.name = r.string("name");
    fs.where = r.where();
    if (std::string bad = check_name_length(fs.name); !bad.empty()) r.fail_at("name", bad);
    r.set_context(fmt::format("feature set \"{}\"", fs.name));
    if (fs.name.empty()) r.fail_at("name", "a name may not be empty");
    if (const std::size_t prev = spec->find_feature_set(fs.name); prev != kNone)
      r.fail_at("name", fmt::format("feature set \"{}\" is already defined at {}", fs.name,
                                    spec->feature_sets[prev].where.str()));
    fs.config.name = fs.name;
    fs.config.num_inputs = spec->signals.size();
    if (!r.has("component"))
      r.fail_here("missing required key \"component\" (add [[feature_set.component]] tables)");
    for_each_table(
        r, "component",
        [&](const toml::table& ct, std::size_t c) {
          const std::string context = fmt::format("feature set \"{}\" component {}", fs.name, c);
          const toml::node* type_node = ct.get("type");
          if (type_node == nullptr)
            fail(src.at(ct),
                 context + ": missing required key \"type\" (tiles, signals, bias or last_action)");
          if (!type_node->is_string()) wrong_type(src, *type_node, context, "type", "a string");
          const std::string type = type_node->as_string()->get();
          const std::string name = fmt::format("{}[{}]", fs.name, c);
          bool shared = false;
          if (type == "tiles") {
            TableReader cr(
                src, ct, context + " (tiles)",
                {"type", "inputs", "tilings", "layout", "backend", "memory", "seed", "shared"});
            fs.config.components.emplace_back(read_tiles(cr, *spec, name));
            shared = cr.boolean("shared", false);
          } else if (type == "signals") {
            TableReader cr(src, ct, context + " (signals)", {"type", "signals", "shared"});
            const toml::array* list = cr.opt_array("signals");
            if (list == nullptr) cr.missing("signals");
            if (list->empty()) cr.fail_at("signals", "expected at least one signal");
            SignalFeaturesConfig sc{.indices = {}, .name = name};
            for (std::size_t k = 0; k < list->size(); ++k) {
              const toml::node& n = *list->get(k);
              if (!n.is_string()) wrong_type(src, n, cr.context(), "signals", "signal names");
              const std::string signal = n.as_string()->get();
              const std::size_t index = spec->find_signal(signal);
              if (index == kNone) {
                std::vector<std::string> all;
                for (const SignalSpec& sg : spec->signals) all.push_back(sg.name);
                fail(src.at(n),
                     fmt::format("{}: unknown signal \"{}\"{}; signals are: {}", cr.context(),
                                 signal, did_you_mean(signal, all), name_list(all)));
              }
              if (std::find(sc.indices.begin(), sc.indices.end(), index) != sc.indices.end())
                fail(src.at(n),
                     fmt::format("{}: signal \"{}\" is listed twice", cr.context(), signal));
              sc.indices.push_back(index);
            }
            fs.config.components.emplace_back(std::move(sc));
            shared = cr.boolean("shared", false);
          } else if (type == "bias") {
            TableReader cr(src, ct, context + " (bias)", {"type", "shared"});
            fs.config.components.emplace_back(BiasConfig{.name = name});
            shared = cr.boolean("shared", false);
          } else if (type == "last_action") {
            TableReader cr(src, ct, context + " (last_action)", {"type", "shared"});
            fs.config.components.emplace_back(LastActionConfig{
                .num_actions = static_cast<int>(spec->actions.size()), .name = name});
            shared = cr.boolean("shared", false);
          } else {
            fail(src.at(*type_node), fmt::format("{}: type: expected one of \"tiles\", "
                                                 "\"signals\", \"bias\", \"last_action\", got "
                                                 "\"{}\"",
                                                 context, type));
          }
          fs.shared.push_back(shared);
        },
        "feature_set.component");
    if (fs.config.components.empty()) r.fail_here("expected at least one component");
    if (Result<FeatureSet> set = FeatureSet::create(fs.config); !set.ok())
      r.fail_here(set.status().message());
    spec->feature_sets.push_back(std::move(fs));
  });
}

// A policy's preferences or probabilities: a table from action names.
template <typename Fn>
void for_each_action(const TableReader& r, std::string_view key, const HordeSpec& spec, Fn fn) {
  const toml::table* t = r.opt_table(key);
  for (const auto& [k, v] : in_file_order(*t)) {
    const std::size_t a = spec.find_action(k->str());
    if (a == kNone)
      fail(r.source().at(*k),
           fmt::format("{}: {}: unknown action \"{}\"{}; actions are: {}", r.context(), key,
                       k->str(), did_you_mean(k->str(), spec.actions), name_list(spec.actions)));
    fn(a, *v, fmt::format("{}.{}", key, k->str()));
  }
}

void read_policies(const Source& src, const TableReader& root, const Names& names, HordeSpec* spec,
                   std::vector<PendingGreedy>* greedy) {
  const std::size_t n_actions = spec->actions.size();
  for_each_table(root, "policy", [&](const toml::table& t, std::size_t) {
    TableReader r(src, t, named_context("policy", t),
                  {"name", "action", "probabilities", "weights", "uniform", "greedy", "epsilon",
                   "temperature"});
    PolicySpec p;
    p.name = r.string("name");
    p.where = r.where();
    if (std::string bad = check_name_length(p.name); !bad.empty()) r.fail_at("name", bad);
    r.set_context(fmt::format("policy \"{}\"", p.name));
    if (p.name.empty()) r.fail_at("name", "a name may not be empty");
    if (const std::size_t prev = spec->find_policy(p.name); prev != kNone)
      r.fail_at("name", fmt::format("policy \"{}\" is already defined at {}", p.name,
                                    spec->policies[prev].where.str()));
    int forms = 0;
    for (std::string_view k : {"action", "probabilities", "weights", "uniform", "greedy"})
      forms += r.has(k) ? 1 : 0;
    if (forms != 1)
      r.fail_here(
          fmt::format("give exactly one of action, probabilities, weights, uniform or "
                      "greedy (found {})",
                      forms));
    if (!r.has("greedy"))
      for (std::string_view k : {"epsilon", "temperature"})
        if (r.has(k)) r.fail_at(k, "only a greedy policy takes epsilon or temperature");
    if (r.has("action")) {
      const std::string a = r.string("action");
      const std::size_t i = spec->find_action(a);
      if (i == kNone)
        r.fail_at("action", fmt::format("unknown action \"{}\"{}; actions are: {}", a,
                                        did_you_mean(a, spec->actions), name_list(spec->actions)));
      p.kind = PolicySpec::Kind::kFixed;
      p.probabilities.assign(n_actions, 0.0);
      p.probabilities[i] = 1.0;
    } else if (r.has("uniform")) {
      if (!r.boolean("uniform", true)) r.fail_at("uniform", "write uniform = true or leave it out");
      p.kind = PolicySpec::Kind::kFixed;
      p.probabilities.assign(n_actions, 1.0 / static_cast<double>(n_actions));
    } else if (r.has("probabilities")) {
      p.kind = PolicySpec::Kind::kFixed;
      p.probabilities.assign(n_actions, 0.0);
      double sum = 0.0;
      for_each_action(r, "probabilities", *spec,
                      [&](std::size_t a, const toml::node& v, const std::string& what) {
                        const double x = r.number_of(v, what);
                        if (!(x >= 0 && x <= 1))
                          fail(src.at(v), fmt::format("{}: {}: expected a probability in [0, 1], "
                                                      "got {}",
                                                      r.context(), what, x));
                        p.probabilities[a] = x;
                        sum += x;
                      });
      if (std::abs(sum - 1.0) > 1e-9)
        r.fail_at("probabilities",
                  fmt::format("the probabilities sum to {}, not 1 (actions left out have 0)", sum));
    } else if (r.has("weights")) {
      p.kind = PolicySpec::Kind::kFormula;
      p.weights.assign(n_actions, Expression::constant(0.0));
      bool any = false;
      for_each_action(
          r, "weights", *spec, [&](std::size_t a, const toml::node& v, const std::string& what) {
            Expression e = read_expression(r, v, what, names,
                                           Scope{.visible_signals = spec->signals.size(),
                                                 .demons = false,
                                                 .reader = "a policy's weight"});
            if (e.kind == Expression::Kind::kConstant && e.value < 0)
              fail(e.where, fmt::format("{}: {}: a weight must be >= 0, got {}", r.context(), what,
                                        e.value));
            any = any || e.kind != Expression::Kind::kConstant || e.value > 0;
            p.weights[a] = std::move(e);
          });
      if (!any) r.fail_at("weights", "every weight is 0: no action could be chosen");
    } else {
      const std::string demon = r.string("greedy");
      if (r.has("epsilon") && r.has("temperature"))
        r.fail_at("temperature",
                  "give epsilon (epsilon-greedy) or temperature (softmax), not both");
      p.kind = PolicySpec::Kind::kGreedy;
      if (r.has("epsilon")) {
        p.kind = PolicySpec::Kind::kEpsilonGreedy;
        p.epsilon = r.number("epsilon", 0.0);
        if (!(p.epsilon >= 0 && p.epsilon <= 1))
          r.fail_at("epsilon", "expected a number in [0, 1]");
      } else if (r.has("temperature")) {
        p.kind = PolicySpec::Kind::kSoftmax;
        p.temperature = r.number("temperature", 1.0);
        if (!(p.temperature > 0)) r.fail_at("temperature", "expected a number > 0");
      }
      greedy->push_back(
          {.policy = spec->policies.size(), .demon = demon, .where = r.where("greedy")});
    }
    spec->policies.push_back(std::move(p));
  });
}

void read_behaviour(const Source& src, const TableReader& root, HordeSpec* spec) {
  const toml::table* t = section(root, "behaviour");
  if (t == nullptr) return;
  TableReader r(src, *t, "[behaviour]", {"policy"});
  const std::string name = r.string("policy");
  spec->behaviour = spec->find_policy(name);
  if (spec->behaviour == kNone) {
    std::vector<std::string> all;
    for (const PolicySpec& p : spec->policies) all.push_back(p.name);
    r.fail_at("policy", fmt::format("unknown policy \"{}\"{}; policies are: {}", name,
                                    did_you_mean(name, all), name_list(all)));
  }
}

}  // namespace

Result<HordeSpec> parse_horde_file(std::string_view text, const std::string& file) {
  try {
    const Source src(file, text);
    toml::table root;
    try {
      root = toml::parse(text, std::string_view(file));
    } catch (const toml::parse_error& e) {
      fail(src.at(e.source().begin), fmt::format("TOML syntax error: {}", e.description()));
    }
    const TableReader r(src, root, "the horde file",
                        {"clock", "actions", "engine", "signal", "feature_set", "policy",
                         "behaviour", "demon", "control", "generate"});
    HordeSpec spec;
    spec.file = file;
    Names names;
    read_clock(src, r, &spec);
    read_actions(src, r, &spec);
    read_engine(src, r, &spec);
    const std::vector<const toml::table*> signals = read_signal_names(src, r, &spec, &names);
    const std::vector<DemonSource> demons = collect_demons(src, root, names, spec);
    for (const DemonSource& d : demons) names.add_demon(d.name);
    read_signals(src, signals, names, &spec);
    read_feature_sets(src, r, &spec);
    std::vector<PendingGreedy> greedy;
    read_policies(src, r, names, &spec, &greedy);
    read_behaviour(src, r, &spec);
    read_demons(src, demons, names, greedy, &spec);
    return spec;
  } catch (const LoadError& e) {
    return Status::InvalidArgument(located(e.where, e.message));
  }
}

Result<HordeSpec> load_horde_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IOError(fmt::format("{}: cannot open the horde file", path));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Status::IOError(fmt::format("{}: cannot read the horde file", path));
  return parse_horde_file(text.str(), path);
}

}  // namespace horde
