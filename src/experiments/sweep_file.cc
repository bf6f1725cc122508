// Sweep files (include/horde/experiments/sweep.h, docs/sweeps.md): the cells
// of a sweep, the learner each describes, and the TOML parser.
//
// Errors: inside the parser a problem is thrown as a SweepFileError (a toml++
// position and what was expected); parse_sweep_file turns it into one
// InvalidArgument "file:line:column: message". The exception never leaves
// this file; it keeps the many checks short.
#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "horde/experiments/sweep.h"

namespace horde {

// ---- cells ---------------------------------------------------------------------

double SweepCell::param(std::string_view name, double fallback) const {
  for (const auto& [n, v] : params)
    if (n == name) return v;
  return fallback;
}

std::string SweepCell::setting() const {
  std::string s = learner;
  for (const auto& [n, v] : params) s += fmt::format(" {}={}", n, v);
  return s;
}

std::string SweepCell::id() const { return fmt::format("{} run={}", setting(), run); }

LearnerSpec to_learner_spec(const SweepCell& cell) {
  LearnerSpec spec;
  spec.algorithm = cell.learner;
  LearnerParams& p = spec.params;
  // Each field the sweep file may set; lambda belongs to the transitions
  // and eta is the thesis' ratio alpha_h / alpha, handled below.
  const std::pair<std::string_view, double*> fields[] = {
      {"alpha", &p.alpha}, {"alpha_h", &p.alpha_h},     {"beta", &p.beta},
      {"zeta", &p.zeta},   {"epsilon", &p.epsilon},     {"rho_bar", &p.rho_bar},
      {"c_bar", &p.c_bar}, {"tdrc_beta", &p.tdrc_beta},
  };
  for (const auto& [name, field] : fields) *field = cell.param(name, *field);
  // Thesis section 6.2: the second step size is eta * alpha.
  const double eta = cell.param("eta");
  if (!std::isnan(eta)) p.alpha_h = eta * p.alpha;
  return spec;
}

std::vector<SweepCell> SweepSpec::cells() const {
  std::vector<SweepCell> out;
  for (std::size_t run = 0; run < runs; ++run) {
    for (const SweepLearner& l : learners) {
      // An odometer over the grid, the last parameter fastest: the nested
      // loops of the parameters in their written order.
      std::vector<std::size_t> at(l.grid.size(), 0);
      for (;;) {
        SweepCell c{.learner = l.algorithm, .params = {}, .run = run, .seed = seed + run};
        for (std::size_t k = 0; k < l.grid.size(); ++k)
          c.params.emplace_back(l.grid[k].first, l.grid[k].second[at[k]]);
        out.push_back(std::move(c));
        std::size_t k = l.grid.size();
        while (k > 0 && ++at[k - 1] == l.grid[k - 1].second.size()) at[--k] = 0;
        if (k == 0) break;
      }
    }
  }
  return out;
}

// ---- the parser ------------------------------------------------------------------

namespace {

struct SweepFileError {
  toml::source_position where;
  std::string message;
};

[[noreturn]] void fail(const toml::source_position& at, std::string message) {
  throw SweepFileError{at, std::move(message)};
}
[[noreturn]] void fail(const toml::node& at, std::string message) {
  fail(at.source().begin, std::move(message));
}
[[noreturn]] void fail(const toml::key& at, std::string message) {
  fail(at.source().begin, std::move(message));
}

// Every parameter a sweep may vary, in documentation order; which of them a
// learner takes is allowed_params().
constexpr std::string_view kParams[] = {"alpha",   "alpha_h", "eta",   "beta",      "zeta",
                                        "epsilon", "rho_bar", "c_bar", "tdrc_beta", "lambda"};

bool known_param(std::string_view name) {
  return std::find(std::begin(kParams), std::end(kParams), name) != std::end(kParams);
}

// What a learner reads: the LearnerParams fields it uses that a sweep may
// set, eta wherever alpha_h is read, and lambda (the transitions') always.
// psi0 and psi_max are not sweepable: a task derives them from its policies.
std::vector<std::string> allowed_params(const LearnerInfo& info) {
  std::vector<std::string> out;
  for (std::string_view p : kParams) {
    const bool ok =
        p == "lambda" || (p == "eta" ? uses_param(info, "alpha_h") : uses_param(info, p));
    if (ok) out.emplace_back(p);
  }
  return out;
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

std::string all_param_names() {
  std::vector<std::string> v(std::begin(kParams), std::end(kParams));
  return joined(v);
}

std::string learner_names() {
  std::vector<std::string> v;
  for (const LearnerInfo& i : learners()) v.emplace_back(i.name);
  return joined(v);
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    default:
      return "a date or time";
  }
}

// A table's entries in the order they are written (toml++ iterates in key order).
std::vector<std::pair<const toml::key*, const toml::node*>> in_file_order(const toml::table& t) {
  std::vector<std::pair<const toml::key*, const toml::node*>> v;
  for (const auto& [k, n] : t) v.emplace_back(&k, &n);
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    const toml::source_position pa = a.first->source().begin, pb = b.first->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });
  return v;
}

double number(const toml::node& n, std::string_view what) {
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  if (const auto* f = n.as_floating_point()) return f->get();
  fail(n, fmt::format("{}: expected a number, got {}", what, type_name(n)));
}

std::int64_t integer(const toml::node& n, std::string_view what) {
  if (const auto* i = n.as_integer()) return i->get();
  fail(n, fmt::format("{}: expected an integer, got {}", what, type_name(n)));
}

// Fails at `at` unless `v` may be given to parameter `name`: the ranges of
// validate() (include/horde/learners/registry.h), eta >= 0, lambda in [0, 1].
void check_value(const toml::node& at, std::string_view name, double v) {
  if (!std::isfinite(v)) fail(at, fmt::format("{} = {}: expected a finite number", name, v));
  if (name == "lambda") {
    if (v < 0.0 || v > 1.0) fail(at, fmt::format("lambda = {}: expected a number in [0, 1]", v));
    return;
  }
  if (name == "eta") {
    if (v < 0.0) fail(at, fmt::format("eta = {}: expected a number >= 0", v));
    return;
  }
  // The ranges are validate()'s: ask it about this value alone, on a learner
  // that reads the parameter, with alpha 1 and every other field its default.
  for (const LearnerInfo& info : learners()) {
    if (!uses_param(info, name)) continue;
    const SweepCell c{.learner = std::string(info.name), .params = {{std::string(name), v}}};
    LearnerSpec spec = to_learner_spec(c);
    if (name != "alpha") spec.params.alpha = 1.0;
    if (const Status s = validate(spec); !s.ok()) fail(at, s.message());
    return;
  }
}

// A value list: an array of numbers, or { powers_of_two = [from, to], step,
// scale } for scale * 2^x, x = from, from + step, ..., to.
std::vector<double> value_list(const toml::node& n, std::string_view name) {
  constexpr std::string_view kExpected =
      "expected an array of numbers or a table { powers_of_two = [from, to], step = 1, scale = 1 }";
  std::vector<double> values;
  if (const toml::array* a = n.as_array()) {
    if (a->empty()) fail(n, fmt::format("{}: empty value list: {}", name, kExpected));
    for (const toml::node& e : *a) {
      values.push_back(number(e, fmt::format("{} values", name)));
      check_value(e, name, values.back());
    }
    return values;
  }
  const toml::table* t = n.as_table();
  if (t == nullptr) fail(n, fmt::format("{}: {}, got {}", name, kExpected, type_name(n)));
  const toml::node* range = nullptr;
  std::int64_t step = 1;
  double scale = 1.0;
  for (const auto& [k, v] : in_file_order(*t)) {
    if (k->str() == "powers_of_two") {
      range = v;
    } else if (k->str() == "step") {
      step = integer(*v, fmt::format("{}.step", name));
      if (step < 1) fail(*v, fmt::format("{}.step = {}: expected an integer >= 1", name, step));
    } else if (k->str() == "scale") {
      scale = number(*v, fmt::format("{}.scale", name));
      if (!std::isfinite(scale) || scale <= 0.0)
        fail(*v, fmt::format("{}.scale = {}: expected a finite number > 0", name, scale));
    } else {
      fail(*k, fmt::format("unknown key \"{}\" in the value list of {}: expected powers_of_two, "
                           "step or scale",
                           k->str(), name));
    }
  }
  if (range == nullptr) fail(n, fmt::format("{}: missing powers_of_two: {}", name, kExpected));
  const toml::array* r = range->as_array();
  constexpr std::string_view kRange = "expected two integers [from, to] with from <= to";
  if (r == nullptr || r->size() != 2 || !(*r)[0].is_integer() || !(*r)[1].is_integer())
    fail(*range, fmt::format("{}.powers_of_two: {}", name, kRange));
  const std::int64_t from = (*r)[0].as_integer()->get(), to = (*r)[1].as_integer()->get();
  if (from > to || from < -1000 || to > 1000)
    fail(*range, fmt::format("{}.powers_of_two = [{}, {}]: {} (and within [-1000, 1000])", name,
                             from, to, kRange));
  // ldexp is exact: 0.0125 * 2^-10 is the double nearest 0.0125 / 1024.
  for (std::int64_t x = from; x <= to; x += step) {
    values.push_back(std::ldexp(scale, static_cast<int>(x)));
    check_value(n, name, values.back());
  }
  return values;
}

// [grid]: parameter name -> values, in file order.
using NamedGrid = std::vector<std::pair<std::string, std::vector<double>>>;

const std::vector<double>* find(const NamedGrid& g, std::string_view name) {
  for (const auto& [n, values] : g)
    if (n == name) return &values;
  return nullptr;
}

NamedGrid read_grid(const toml::node& n) {
  const toml::table* t = n.as_table();
  if (t == nullptr) fail(n, fmt::format("grid: expected a table [grid], got {}", type_name(n)));
  NamedGrid g;
  for (const auto& [k, v] : in_file_order(*t)) {
    if (!known_param(k->str()))
      fail(*k, fmt::format("unknown parameter \"{}\" in [grid]: expected one of {}", k->str(),
                           all_param_names()));
    g.emplace_back(std::string(k->str()), value_list(*v, k->str()));
  }
  return g;
}

// `td does not read parameter "beta": expected one of ...: alpha, lambda`
std::string not_read(const LearnerInfo& info, std::string_view name) {
  return fmt::format(
      "{} does not read parameter \"{}\": expected one of the parameters it reads: {}", info.name,
      name, joined(allowed_params(info)));
}

SweepLearner read_learner(const toml::node& n, const NamedGrid& grid) {
  const toml::table* t = n.as_table();
  if (t == nullptr)
    fail(n, fmt::format("learner: expected tables [[learner]], got {}", type_name(n)));
  const toml::node* algorithm = t->get("algorithm");
  if (algorithm == nullptr)
    fail(n, fmt::format("[[learner]] without algorithm: expected algorithm = one of {}",
                        learner_names()));
  if (!algorithm->is_string())
    fail(*algorithm, fmt::format("algorithm: expected a string, one of {}", learner_names()));
  const std::string& name = algorithm->as_string()->get();
  const LearnerInfo* info = find_learner(name);
  if (info == nullptr)
    fail(*algorithm,
         fmt::format("unknown algorithm \"{}\": expected one of {}", name, learner_names()));
  const std::vector<std::string> allowed = allowed_params(*info);
  auto check_read = [&](const auto& at, std::string_view param) {
    if (std::find(allowed.begin(), allowed.end(), param) == allowed.end())
      fail(at, not_read(*info, param));
  };

  SweepLearner learner{.algorithm = std::string(info->name)};
  std::vector<const toml::node*> where;  // of each grid entry, for later messages
  if (const toml::node* params = t->get("params")) {
    const toml::array* a = params->as_array();
    if (a == nullptr)
      fail(*params,
           fmt::format("params: expected an array of parameter names, got {}", type_name(*params)));
    for (const toml::node& e : *a) {
      if (!e.is_string())
        fail(e, fmt::format("params: expected parameter names (strings), got {}", type_name(e)));
      const std::string& p = e.as_string()->get();
      if (!known_param(p))
        fail(e, fmt::format("unknown parameter \"{}\": expected one of {}", p, all_param_names()));
      check_read(e, p);
      for (const auto& [have, unused] : learner.grid)
        if (have == p)
          fail(e, fmt::format("params: \"{}\" is listed twice: expected each once", p));
      const std::vector<double>* g = find(grid, p);
      // A name given inline overrides [grid], so it need not be there.
      if (g == nullptr && t->get(p) == nullptr)
        fail(e, fmt::format("params: \"{}\" is not in [grid]: expected a value list "
                            "[grid] {} = [...] or {} = [...] in this [[learner]]",
                            p, p, p));
      learner.grid.emplace_back(p, g == nullptr ? std::vector<double>{} : *g);
      where.push_back(&e);
    }
  }
  for (const auto& [k, v] : in_file_order(*t)) {
    const std::string_view key = k->str();
    if (key == "algorithm" || key == "params") continue;
    if (!known_param(key))
      fail(*k, fmt::format("unknown key \"{}\" in [[learner]]: expected algorithm, params or a "
                           "parameter's value list ({})",
                           key, joined(allowed)));
    check_read(*k, key);
    std::vector<double> values = value_list(*v, key);
    auto in_params = std::find_if(learner.grid.begin(), learner.grid.end(),
                                  [&](const auto& e) { return e.first == key; });
    if (in_params != learner.grid.end()) {
      in_params->second = std::move(values);
    } else {
      learner.grid.emplace_back(std::string(key), std::move(values));
      where.push_back(v);
    }
  }
  // eta is a ratio to alpha, and eta and alpha_h set the same field.
  for (std::size_t k = 0; k < learner.grid.size(); ++k) {
    const std::string& p = learner.grid[k].first;
    auto has = [&](std::string_view q) {
      return std::any_of(learner.grid.begin(), learner.grid.end(),
                         [&](const auto& e) { return e.first == q; });
    };
    if (p == "eta" && has("alpha_h"))
      fail(*where[k], "eta and alpha_h both set the second step size: expected one of them");
    if (p == "eta" && !has("alpha"))
      fail(*where[k], "eta is a multiple of alpha (alpha_h = eta * alpha): expected alpha too");
  }
  return learner;
}

std::string required_string(const toml::table& root, std::string_view key, std::string_view what) {
  const toml::node* n = root.get(key);
  if (n == nullptr)
    fail(toml::source_position{1, 1}, fmt::format("missing {} = \"...\": expected {}", key, what));
  if (!n->is_string())
    fail(*n, fmt::format("{}: expected a string ({}), got {}", key, what, type_name(*n)));
  return n->as_string()->get();
}

SweepSpec read_spec(const toml::table& root, const std::string& file) {
  SweepSpec spec;
  spec.file = file;
  for (const auto& [k, v] : in_file_order(root)) {
    static constexpr std::string_view kKeys[] = {"task",  "runs", "seed",
                                                 "facet", "grid", "learner"};
    if (std::find(std::begin(kKeys), std::end(kKeys), k->str()) == std::end(kKeys))
      fail(*k, fmt::format("unknown key \"{}\": expected task, runs, seed, facet, [grid] or "
                           "[[learner]]",
                           k->str()));
  }
  spec.task = required_string(root, "task", "the sweep task's name (horde sweep --list-tasks)");
  if (const toml::node* runs = root.get("runs")) {
    const std::int64_t r = integer(*runs, "runs");
    if (r < 1) fail(*runs, fmt::format("runs = {}: expected an integer >= 1", r));
    spec.runs = static_cast<std::size_t>(r);
  }
  if (const toml::node* seed = root.get("seed")) {
    const std::int64_t s = integer(*seed, "seed");
    if (s < 0) fail(*seed, fmt::format("seed = {}: expected an integer >= 0", s));
    spec.seed = static_cast<std::uint64_t>(s);
  }
  const NamedGrid grid = root.get("grid") ? read_grid(*root.get("grid")) : NamedGrid{};
  const toml::node* learners_node = root.get("learner");
  if (learners_node == nullptr)
    fail(toml::source_position{1, 1}, "no [[learner]]: expected at least one [[learner]] table");
  const toml::array* ls = learners_node->as_array();
  if (ls == nullptr || ls->empty())
    fail(*learners_node, "learner: expected one or more [[learner]] tables");
  std::set<std::string> settings;
  for (const toml::node& l : *ls) {
    spec.learners.push_back(read_learner(l, grid));
    // Two [[learner]] tables may share an algorithm but not a setting: its
    // cells would be the same cells, written to the same files.
    const SweepSpec one{.task = {}, .runs = 1, .learners = {spec.learners.back()}};
    for (const SweepCell& c : one.cells())
      if (!settings.insert(c.setting()).second)
        fail(l, fmt::format("setting \"{}\" is already in an earlier [[learner]]: expected each "
                            "setting once",
                            c.setting()));
  }
  if (const toml::node* facet = root.get("facet")) {
    if (!facet->is_string())
      fail(*facet,
           fmt::format("facet: expected a parameter name (a string), got {}", type_name(*facet)));
    spec.facet = facet->as_string()->get();
    const bool someone_has =
        std::any_of(spec.learners.begin(), spec.learners.end(), [&](const SweepLearner& l) {
          return std::any_of(l.grid.begin(), l.grid.end(),
                             [&](const auto& e) { return e.first == spec.facet; });
        });
    if (!someone_has)
      fail(*facet,
           fmt::format("facet \"{}\": expected a parameter some [[learner]] varies", spec.facet));
  }
  return spec;
}

std::string located(const std::string& file, const toml::source_position& p,
                    const std::string& message) {
  return fmt::format("{}:{}:{}: {}", file, std::max<std::uint32_t>(p.line, 1),
                     std::max<std::uint32_t>(p.column, 1), message);
}

}  // namespace

Result<SweepSpec> parse_sweep_file(std::string_view text, const std::string& file) {
  try {
    toml::table root;
    try {
      root = toml::parse(text, std::string_view(file));
    } catch (const toml::parse_error& e) {
      fail(e.source().begin, fmt::format("TOML syntax error: {}", e.description()));
    }
    return read_spec(root, file);
  } catch (const SweepFileError& e) {
    return Status::InvalidArgument(located(file, e.where, e.message));
  }
}

Result<SweepSpec> load_sweep_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IOError(fmt::format("{}: cannot open the sweep file", path));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Status::IOError(fmt::format("{}: cannot read the sweep file", path));
  return parse_sweep_file(text.str(), path);
}

}  // namespace horde
