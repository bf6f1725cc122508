// User sweeps (include/horde/experiments/sweep.h, docs/sweeps.md): a sweep
// file with a [sweep] table names a horde file, a source, a grid over the
// learner parameters of chosen demons and a metric of chosen demons. The
// parser turns it into a SweepSpec with one "learner" (the horde file's
// name) whose grid is the axes, so the cells run through the same resumable
// runner as the built-in tasks; user_sweep_task is what one cell computes.
//
// Errors: inside the parser a problem is thrown as a UserSweepError (a
// toml++ position and what was expected) and becomes one InvalidArgument
// "file:line:column: message" at parse_user_sweep; it never leaves this file.
#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "experiments/common.h"
#include "horde/engine/horde.h"
#include "horde/experiments/sweep.h"
#include "horde/questions/horde_file.h"
#include "horde/run/evaluation.h"
#include "horde/run/observers.h"
#include "horde/run/runner.h"
#include "horde/run/sources.h"

namespace horde {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- parameters ----------------------------------------------------------------

// The LearnerParams fields a grid may set, by the name docs/learners.md uses.
struct Field {
  std::string_view name;
  double LearnerParams::*member;
};
constexpr Field kFields[] = {
    {"alpha", &LearnerParams::alpha},         {"alpha_h", &LearnerParams::alpha_h},
    {"beta", &LearnerParams::beta},           {"zeta", &LearnerParams::zeta},
    {"psi0", &LearnerParams::psi0},           {"psi_max", &LearnerParams::psi_max},
    {"rho_bar", &LearnerParams::rho_bar},     {"c_bar", &LearnerParams::c_bar},
    {"tdrc_beta", &LearnerParams::tdrc_beta}, {"epsilon", &LearnerParams::epsilon},
};

const Field* find_field(std::string_view name) {
  for (const Field& f : kFields)
    if (f.name == name) return &f;
  return nullptr;
}

// Every parameter name a grid takes: the fields, eta (alpha_h = eta *
// alpha, Maei 2011 section 5) and lambda (when the demon's is a constant).
std::string all_params() {
  std::string s;
  for (const Field& f : kFields) s += fmt::format("{}, ", f.name);
  return s + "eta, lambda";
}

// The parameters demon `d`'s learner reads, for messages.
std::string params_read(const DemonSpec& d) {
  std::string s;
  const LearnerInfo* info = find_learner(d.learner.algorithm);
  if (info != nullptr) {
    for (const Field& f : kFields)
      if (uses_param(*info, f.name)) s += fmt::format("{}, ", f.name);
    if (uses_param(*info, "alpha_h")) s += "eta, ";
  }
  if (d.lambda.kind == Expression::Kind::kConstant) s += "lambda, ";
  return s.empty() ? std::string("none") : s.substr(0, s.size() - 2);
}

// Sets parameter `param` = v of demon d. eta is applied after the rest (it
// multiplies the cell's alpha).
void set_param(DemonSpec& d, std::string_view param, double v) {
  if (param == "lambda") {
    const SourceLocation where = d.lambda.where;
    d.lambda = Expression::constant(v);
    d.lambda.where = where;
  } else if (param == "eta") {
    d.learner.params.alpha_h = v * d.learner.params.alpha;
  } else if (const Field* f = find_field(param)) {
    d.learner.params.*(f->member) = v;
  }
}

// ---- the parser ------------------------------------------------------------------

struct UserSweepError {
  toml::source_position where;
  std::string message;
};

[[noreturn]] void fail(const toml::source_position& at, std::string message) {
  throw UserSweepError{at, std::move(message)};
}
[[noreturn]] void fail(const toml::node& at, std::string message) {
  fail(at.source().begin, std::move(message));
}
[[noreturn]] void fail(const toml::key& at, std::string message) {
  fail(at.source().begin, std::move(message));
}

std::vector<std::pair<const toml::key*, const toml::node*>> in_file_order(const toml::table& t) {
  std::vector<std::pair<const toml::key*, const toml::node*>> v;
  for (const auto& [k, n] : t) v.emplace_back(&k, &n);
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    const toml::source_position pa = a.first->source().begin, pb = b.first->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });
  return v;
}

std::string string_value(const toml::node& n, std::string_view key, std::string_view what) {
  if (!n.is_string()) fail(n, fmt::format("{}: expected a string ({})", key, what));
  return n.as_string()->get();
}

std::int64_t int_value(const toml::node& n, std::string_view key, std::int64_t min) {
  if (!n.is_integer() || n.as_integer()->get() < min)
    fail(n, fmt::format("{}: expected an integer >= {}", key, min));
  return n.as_integer()->get();
}

double number_value(const toml::node& n, std::string_view key) {
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  if (const auto* f = n.as_floating_point()) return f->get();
  fail(n, fmt::format("{}: expected a number", key));
}

// An array of numbers, or { powers_of_two = [from, to], step = 1, scale = 1 }.
std::vector<double> value_list(const toml::node& n, std::string_view key) {
  const std::string expected = fmt::format(
      "{}: expected an array of numbers or {{ powers_of_two = [from, to], step = 1, scale = 1 }}",
      key);
  std::vector<double> values;
  if (const toml::array* a = n.as_array()) {
    if (a->empty()) fail(n, expected + ", got an empty array");
    for (const toml::node& e : *a) {
      values.push_back(number_value(e, key));
      if (!std::isfinite(values.back())) fail(e, fmt::format("{}: expected finite numbers", key));
    }
    return values;
  }
  const toml::table* t = n.as_table();
  const toml::node* range = t != nullptr ? t->get("powers_of_two") : nullptr;
  if (range == nullptr) fail(n, expected);
  const toml::array* r = range->as_array();
  if (r == nullptr || r->size() != 2 || !(*r)[0].is_integer() || !(*r)[1].is_integer() ||
      (*r)[0].as_integer()->get() > (*r)[1].as_integer()->get() ||
      (*r)[0].as_integer()->get() < -1000 || (*r)[1].as_integer()->get() > 1000)
    fail(*range,
         fmt::format("{}.powers_of_two: expected two integers [from, to], -1000 <= from <= to <= "
                     "1000",
                     key));
  const std::int64_t step =
      t->get("step") ? int_value(*t->get("step"), fmt::format("{}.step", key), 1) : 1;
  const double scale = t->get("scale") ? number_value(*t->get("scale"), key) : 1.0;
  if (!(scale > 0.0) || !std::isfinite(scale))
    fail(*t->get("scale"), fmt::format("{}.scale: expected a finite number > 0", key));
  for (const auto& [k, unused] : *t)
    if (k.str() != "powers_of_two" && k.str() != "step" && k.str() != "scale")
      fail(k, fmt::format("{}: unknown key \"{}\": expected powers_of_two, step or scale", key,
                          k.str()));
  for (std::int64_t x = (*r)[0].as_integer()->get(); x <= (*r)[1].as_integer()->get(); x += step)
    values.push_back(std::ldexp(scale, static_cast<int>(x)));
  return values;
}

// The demons a glob selects, in engine order; a glob that selects none
// names a few demons the horde has.
std::vector<std::size_t> select(const HordeSpec& spec, const toml::node& at, std::string_view key,
                                const std::string& glob) {
  std::vector<std::size_t> out;
  for (std::size_t d = 0; d < spec.demons.size(); ++d)
    if (glob_match(glob, spec.demons[d].name)) out.push_back(d);
  if (out.empty()) {
    std::string some;
    for (std::size_t d = 0; d < std::min<std::size_t>(spec.demons.size(), 5); ++d)
      some += fmt::format("{}\"{}\"", d == 0 ? "" : ", ", spec.demons[d].name);
    if (spec.demons.size() > 5) some += fmt::format(" and {} more", spec.demons.size() - 5);
    fail(at, fmt::format("{} = \"{}\": no demon of {} matches: expected a glob ('*', '?') over "
                         "its demons' names: {}",
                         key, glob, spec.file, some.empty() ? "(it has none)" : some));
  }
  return out;
}

// Checks that every selected demon takes `param` and each value.
void check_axis(const HordeSpec& spec, const toml::key& key, const toml::node& values_at,
                const UserSweepAxis& axis) {
  const std::string_view p = axis.param;
  if (find_field(p) == nullptr && p != "eta" && p != "lambda")
    fail(key, fmt::format("unknown key \"{}\" in [[sweep.grid]]: expected demons, name or a "
                          "learner parameter ({})",
                          p, all_params()));
  for (std::size_t d : axis.selected) {
    const DemonSpec& demon = spec.demons[d];
    const LearnerInfo* info = find_learner(demon.learner.algorithm);
    const bool reads = p == "lambda" ? demon.lambda.kind == Expression::Kind::kConstant
                       : info == nullptr
                           ? false
                           : uses_param(*info, p == "eta" ? std::string_view("alpha_h") : p);
    if (!reads) {
      const std::string why =
          p == "lambda"
              ? fmt::format("its lambda is \"{}\", not a constant", demon.lambda.text)
              : fmt::format("its learner {} does not read {}", demon.learner.algorithm, p);
      fail(key, fmt::format("{}: demon \"{}\" (demons = \"{}\") cannot take it: {}; it takes {}", p,
                            demon.name, axis.demons, why, params_read(demon)));
    }
    for (double v : axis.values) {
      if (p == "lambda" && (v < 0.0 || v > 1.0))
        fail(values_at, fmt::format("lambda = {}: expected a number in [0, 1]", v));
      if (p == "eta" && v < 0.0)
        fail(values_at, fmt::format("eta = {}: expected a number >= 0", v));
      DemonSpec changed = demon;
      set_param(changed, p, v);
      if (const Status s = validate(changed.learner); !s.ok())
        fail(values_at, fmt::format("{} = {} for demon \"{}\": {}", p, v, demon.name, s.message()));
    }
  }
}

std::uint64_t fnv1a(std::string_view s, std::uint64_t h = 14695981039346656037ull) {
  for (char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

// The horde file named by `horde`: relative to the sweep file's folder, else
// shipped in the binary under its base name (a shipped sweep run by name).
std::pair<HordeSpec, std::string> load_horde(const toml::node& at, const std::string& name,
                                             const std::string& file) {
  const fs::path path = fs::path(file).parent_path() / name;
  std::error_code ec;
  std::string text;
  if (fs::is_regular_file(path, ec)) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    text = s.str();
    Result<HordeSpec> spec = parse_horde_file(text, path.lexically_normal().string());
    if (!spec.ok()) fail(at, fmt::format("horde = \"{}\": {}", name, spec.status().message()));
    return {std::move(spec).value(), text};
  }
  const std::string base = fs::path(name).filename().string();
  Result<std::string> shipped = experiments::shipped_text(base);
  if (!shipped.ok())
    fail(at, fmt::format("horde = \"{}\": no such horde file ({}; paths are relative to the sweep "
                         "file), and no shipped horde of that name",
                         name, path.string()));
  Result<HordeSpec> spec = parse_horde_file(shipped.value(), base);
  if (!spec.ok()) fail(at, fmt::format("horde = \"{}\": {}", name, spec.status().message()));
  return {std::move(spec).value(), shipped.value()};
}

SweepSpec read(const toml::table& root, const std::string& file) {
  for (const auto& [k, v] : root)
    if (k.str() != "sweep")
      fail(k, fmt::format("unknown key \"{}\": a user sweep has only the table [sweep] (and its "
                          "[[sweep.grid]])",
                          k.str()));
  const toml::node* sweep = root.get("sweep");
  if (sweep == nullptr) fail(toml::source_position{1, 1}, "no [sweep] table");
  const toml::table* t = sweep->as_table();
  if (t == nullptr) fail(*sweep, "sweep: expected a table [sweep]");
  static constexpr std::string_view kKeys[] = {"horde",  "robot",   "log",    "noise",      "steps",
                                               "runs",   "seed",    "metric", "evaluation", "every",
                                               "budget", "horizon", "demons", "x",          "grid"};
  for (const auto& [k, v] : in_file_order(*t))
    if (std::find(std::begin(kKeys), std::end(kKeys), k->str()) == std::end(kKeys))
      fail(*k, fmt::format(
                   "unknown key \"{}\" in [sweep]: expected horde, robot or log, noise, "
                   "steps, runs, seed, metric, evaluation, every, budget, horizon, demons, x or "
                   "[[sweep.grid]]",
                   k->str()));
  const toml::source_position top = sweep->source().begin;
  auto required = [&](std::string_view key, std::string_view what) -> const toml::node& {
    const toml::node* n = t->get(key);
    if (n == nullptr) fail(top, fmt::format("[sweep] has no {}: expected {} = {}", key, key, what));
    return *n;
  };

  auto u = std::make_shared<UserSweep>();
  u->file = file;
  const toml::node& horde_at = required("horde", "\"path/to/horde.toml\" (relative to this file)");
  const std::string horde_name = string_value(horde_at, "horde", "a horde file's path");
  auto [horde, horde_text] = load_horde(horde_at, horde_name, file);
  u->horde_file = horde.file;
  std::uint64_t hash = fnv1a(horde_text);

  // The source: a simulated robot, or a log.
  const toml::node* robot = t->get("robot");
  const toml::node* log = t->get("log");
  if ((robot == nullptr) == (log == nullptr))
    fail(robot != nullptr ? robot->source().begin : top,
         "[sweep]: expected exactly one source: robot = \"critterbot\" (horde robots) or log = "
         "\"run.csv\"");
  if (robot != nullptr) u->robot = string_value(*robot, "robot", "a simulated robot's name");
  if (log != nullptr) {
    const std::string name = string_value(*log, "log", "a sensorimotor log's path");
    const fs::path path = fs::path(file).parent_path() / name;
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
      fail(*log, fmt::format("log = \"{}\": no such log ({}; paths are relative to the sweep file)",
                             name, path.string()));
    u->log = path.lexically_normal().string();
    hash = fnv1a(fmt::format("log {} {}", u->log, fs::file_size(path, ec)), hash);
  }
  if (const toml::node* n = t->get("noise")) {
    if (robot == nullptr) fail(*n, "noise: only for a simulated robot (robot = ...)");
    u->noise = number_value(*n, "noise");
    if (!(u->noise >= 0.0) || !std::isfinite(u->noise))
      fail(*n, "noise: expected a finite number >= 0");
  }
  if (robot != nullptr)
    u->steps = static_cast<std::uint64_t>(
        int_value(required("steps", "the steps of each run (e.g. 3000)"), "steps", 1));
  else if (const toml::node* n = t->get("steps"))
    u->steps = static_cast<std::uint64_t>(int_value(*n, "steps", 1));

  SweepSpec spec;
  spec.file = file;
  spec.task = fs::path(file).stem().string();
  if (const toml::node* n = t->get("runs")) {
    spec.runs = static_cast<std::size_t>(int_value(*n, "runs", 1));
    if (log != nullptr && spec.runs > 1)
      fail(*n, "runs: a log is one trajectory, every run would be the same: expected runs = 1");
  }
  if (const toml::node* n = t->get("seed"))
    spec.seed = static_cast<std::uint64_t>(int_value(*n, "seed", 0));

  // The metric and how the demons are judged.
  if (const toml::node* n = t->get("metric")) {
    u->metric = string_value(*n, "metric", "\"nrmse\" or \"greedy_score\"");
    if (u->metric != "nrmse" && u->metric != "greedy_score")
      fail(*n, fmt::format("metric = \"{}\": expected \"nrmse\" or \"greedy_score\"", u->metric));
  }
  u->rollout = robot != nullptr;
  if (const toml::node* n = t->get("evaluation")) {
    const std::string e = string_value(*n, "evaluation", "\"rollout\" or \"returns\"");
    if (e != "rollout" && e != "returns")
      fail(*n, fmt::format("evaluation = \"{}\": expected \"rollout\" (a simulated robot's true "
                           "returns) or \"returns\" (counted online returns)",
                           e));
    if (e == "rollout" && robot == nullptr)
      fail(*n,
           "evaluation = \"rollout\": rollouts need a simulated robot (robot = ...), not a log");
    u->rollout = e == "rollout";
  }
  if (u->metric == "greedy_score" && !u->rollout)
    fail(t->get("metric") != nullptr ? t->get("metric")->source().begin : top,
         "metric = \"greedy_score\": a greedy score is measured by rollouts: expected a simulated "
         "robot (robot = ...) and evaluation = \"rollout\"");
  u->every = std::max<std::uint64_t>(u->steps / 100, 1);
  if (const toml::node* n = t->get("every")) {
    if (!u->rollout) fail(*n, "every: the steps between rollout evaluations; this sweep has none");
    u->every = static_cast<std::uint64_t>(int_value(*n, "every", 1));
  }
  if (const toml::node* n = t->get("budget")) {
    if (!u->rollout) fail(*n, "budget: the rollouts' step budget; this sweep has no rollouts");
    u->budget = number_value(*n, "budget");
    if (!(u->budget > 0.0) || !std::isfinite(u->budget))
      fail(*n, "budget: expected a finite number > 0 (rollout steps per step of the run)");
  }
  if (const toml::node* n = t->get("horizon")) {
    if (!u->rollout) fail(*n, "horizon: the longest rollout; this sweep has no rollouts");
    u->horizon = static_cast<std::uint64_t>(int_value(*n, "horizon", 1));
  }
  const toml::node& demons_at =
      required("demons", "\"glob\" (the judged demons, e.g. \"ir0_in_*\")");
  u->demons = string_value(demons_at, "demons", "a glob over demon names");
  u->judged = select(horde, demons_at, "demons", u->demons);
  if (u->metric == "greedy_score")
    for (std::size_t d : u->judged)
      if (horde.demons[d].kind != DemonSpec::Kind::kControl)
        fail(demons_at, fmt::format("demons = \"{}\": \"{}\" is not a control demon: a greedy "
                                    "score needs control demons ([[control]])",
                                    u->demons, horde.demons[d].name));

  // The grid.
  const toml::node* grid = t->get("grid");
  const toml::array* entries = grid != nullptr ? grid->as_array() : nullptr;
  if (entries == nullptr || entries->empty())
    fail(grid != nullptr ? grid->source().begin : top,
         "[sweep] has no [[sweep.grid]]: expected at least one [[sweep.grid]] with demons = "
         "\"glob\" and a parameter's values (alpha = [0.001, 0.01])");
  SweepLearner learner{.algorithm = fs::path(u->horde_file).stem().string()};
  std::vector<std::vector<std::string>> set_by(horde.demons.size());  // params already set
  for (const toml::node& e : *entries) {
    const toml::table* g = e.as_table();
    if (g == nullptr) fail(e, "grid: expected tables [[sweep.grid]]");
    const toml::node* gd = g->get("demons");
    if (gd == nullptr)
      fail(e, "[[sweep.grid]] has no demons: expected demons = \"glob\" (whose parameters vary)");
    const std::string glob = string_value(*gd, "demons", "a glob over demon names");
    const std::vector<std::size_t> selected = select(horde, *gd, "demons", glob);
    std::string prefix;
    if (const toml::node* n = g->get("name"))
      prefix = string_value(*n, "name", "the entry's name, for its axes' columns") + ".";
    bool any = false;
    for (const auto& [k, v] : in_file_order(*g)) {
      if (k->str() == "demons" || k->str() == "name") continue;
      any = true;
      UserSweepAxis axis{.name = prefix + std::string(k->str()),
                         .param = std::string(k->str()),
                         .demons = glob,
                         .selected = selected,
                         .values = {}};
      if (find_field(axis.param) == nullptr && axis.param != "eta" && axis.param != "lambda")
        fail(*k, fmt::format("unknown key \"{}\" in [[sweep.grid]]: expected demons, name or a "
                             "learner parameter ({})",
                             axis.param, all_params()));
      axis.values = value_list(*v, axis.param);
      check_axis(horde, *k, *v, axis);
      for (const UserSweepAxis& a : u->axes)
        if (a.name == axis.name)
          fail(*k, fmt::format("{}: already an axis of an earlier [[sweep.grid]]: expected "
                               "name = \"...\" in each entry that varies it, to tell the axes "
                               "apart",
                               axis.name));
      for (std::size_t d : selected) {
        std::vector<std::string>& set = set_by[d];
        if (std::find(set.begin(), set.end(), axis.param) != set.end())
          fail(*k, fmt::format("{}: demon \"{}\" already takes it from an earlier "
                               "[[sweep.grid]]: expected each demon's parameter in one entry",
                               axis.param, horde.demons[d].name));
        set.push_back(axis.param);
      }
      learner.grid.emplace_back(axis.name, axis.values);
      u->axes.push_back(std::move(axis));
    }
    if (!any)
      fail(e, fmt::format("[[sweep.grid]] for \"{}\" varies nothing: expected a "
                          "parameter's values ({})",
                          glob, all_params()));
  }
  // eta multiplies alpha: alpha_h and eta both would set one field.
  for (std::size_t d = 0; d < set_by.size(); ++d) {
    const auto& set = set_by[d];
    if (std::find(set.begin(), set.end(), "eta") != set.end() &&
        std::find(set.begin(), set.end(), "alpha_h") != set.end())
      fail(*entries, fmt::format("demon \"{}\" takes both eta and alpha_h: expected one of them "
                                 "(alpha_h = eta * alpha)",
                                 horde.demons[d].name));
  }
  u->x = u->axes.front().name;
  if (const toml::node* n = t->get("x")) {
    u->x = string_value(*n, "x", "the axis of the sensitivity plots");
    if (std::none_of(u->axes.begin(), u->axes.end(),
                     [&](const UserSweepAxis& a) { return a.name == u->x; })) {
      std::string names;
      for (const UserSweepAxis& a : u->axes) names += (names.empty() ? "" : ", ") + a.name;
      fail(*n, fmt::format("x = \"{}\": expected one of the grid's axes: {}", u->x, names));
    }
  }
  // Everything else a cell's result depends on goes into its key.
  std::string what = fmt::format(
      "robot={} noise={} steps={} metric={} rollout={} every={} budget={} horizon={} judged={}",
      u->robot, u->noise, u->steps, u->metric, u->rollout ? 1 : 0, u->every, u->budget, u->horizon,
      u->demons);
  for (const UserSweepAxis& a : u->axes)
    what += fmt::format(" {}:{}@{}", a.name, a.param, a.demons);
  u->fingerprint = fmt::format("{:016x}", fnv1a(what, hash));
  u->horde = std::make_shared<const HordeSpec>(std::move(horde));
  spec.learners.push_back(std::move(learner));
  spec.user = std::move(u);
  return spec;
}

// ---- a cell ------------------------------------------------------------------------

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Status cell_error(const UserSweep& u, const SweepCell& cell, const Status& s) {
  return Status::InvalidArgument(
      fmt::format("{}: {} (seed {}): {}", u.file, cell.setting(), cell.seed, s.message()));
}

}  // namespace

bool glob_match(std::string_view pattern, std::string_view name) {
  // Greedy with one backtrack point: the last '*' seen.
  std::size_t p = 0, n = 0, star = std::string_view::npos, mark = 0;
  while (n < name.size()) {
    if (p < pattern.size() && (pattern[p] == '?' || pattern[p] == name[n])) {
      ++p;
      ++n;
    } else if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      mark = n;
    } else if (star != std::string_view::npos) {
      p = star + 1;
      n = ++mark;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

bool is_user_sweep(std::string_view text) {
  try {
    const toml::table root = toml::parse(text);
    return root.get("sweep") != nullptr;
  } catch (const toml::parse_error&) {
    return false;
  }
}

Result<SweepSpec> parse_user_sweep(std::string_view text, const std::string& file) {
  try {
    toml::table root;
    try {
      root = toml::parse(text, std::string_view(file));
    } catch (const toml::parse_error& e) {
      fail(e.source().begin, fmt::format("TOML syntax error: {}", e.description()));
    }
    if (root.get("sweep") == nullptr)
      fail(toml::source_position{1, 1}, "no [sweep] table: expected a user sweep's [sweep]");
    return read(root, file);
  } catch (const UserSweepError& e) {
    return Status::InvalidArgument(
        fmt::format("{}:{}:{}: {}", file, std::max<std::uint32_t>(e.where.line, 1),
                    std::max<std::uint32_t>(e.where.column, 1), e.message));
  }
}

Result<double> user_sweep_metric(const UserSweep& u, const SweepCell& cell) {
  HordeSpec spec = *u.horde;
  // eta last: it multiplies the cell's alpha.
  for (int pass = 0; pass < 2; ++pass)
    for (const UserSweepAxis& a : u.axes) {
      if ((a.param == "eta") != (pass == 1)) continue;
      const double v = cell.param(a.name);
      if (std::isnan(v))
        return cell_error(u, cell, Status::InvalidArgument("no value of " + a.name));
      for (std::size_t d : a.selected) set_param(spec.demons[d], a.param, v);
    }
  for (const UserSweepAxis& a : u.axes)
    for (std::size_t d : a.selected)
      if (Status s = validate(spec.demons[d].learner); !s.ok())
        return cell_error(u, cell,
                          Status::InvalidArgument(
                              fmt::format("demon \"{}\": {}", spec.demons[d].name, s.message())));
  Result<std::unique_ptr<Horde>> horde = Horde::create(spec, {.threads = 1});
  if (!horde.ok()) return cell_error(u, cell, horde.status());
  SourceOptions source;
  if (!u.robot.empty()) {
    source = {.robot = u.robot, .seed = cell.seed, .noise = u.noise, .steps = u.steps};
  } else {
    source.log = u.log;
  }
  Result<std::unique_ptr<Stream>> stream = open_source(source, horde.value()->spec());
  if (!stream.ok()) return cell_error(u, cell, stream.status());
  std::unique_ptr<RolloutEvaluator> evaluator;
  if (u.rollout) {
    // One rollout per policy and state (repeats = 1): the metric needs the
    // sample, not the noise floor that repeats estimate.
    Robot* robot = stream.value()->simulator();
    if (robot == nullptr)
      return cell_error(u, cell, Status::InvalidArgument("rollouts need a simulated robot"));
    Result<std::unique_ptr<RolloutEvaluator>> e = RolloutEvaluator::create(*horde.value(), *robot,
                                                                           {.every = u.every,
                                                                            .budget = u.budget,
                                                                            .horizon = u.horizon,
                                                                            .seed = cell.seed,
                                                                            .repeats = 1});
    if (!e.ok()) return cell_error(u, cell, e.status());
    evaluator = std::move(e).value();
  }
  Result<std::unique_ptr<Runner>> runner = Runner::create(
      *horde.value(), {.steps = u.steps, .seed = cell.seed, .state_hook = evaluator.get()});
  if (!runner.ok()) return cell_error(u, cell, runner.status());
  ReportCollector collector;
  if (!u.rollout) runner.value()->add_observer(&collector);
  Result<RunSummary> ran = runner.value()->run(*stream.value());
  if (!ran.ok()) return cell_error(u, cell, ran.status());
  if (evaluator)
    if (Status s = evaluator->finish(); !s.ok()) return cell_error(u, cell, s);

  const Horde& h = *horde.value();
  const bool score = u.metric == "greedy_score";
  std::vector<double> values;
  for (std::size_t d : u.judged) {
    // A frozen demon diverged: the setting is marked so, never the best.
    if (h.frozen(d)) return score ? -kInf : kInf;
    const double v = score       ? evaluator->greedy_score(d)
                     : evaluator ? evaluator->curves().final_nrmse(d)
                                 : collector.groups().final_nrmse(d);
    if (std::isfinite(v)) values.push_back(v);
  }
  if (values.empty())
    return cell_error(
        u, cell,
        Status::InvalidArgument(fmt::format(
            "none of the {} demons of \"{}\" has a {} after {} steps ({}): expected a longer run "
            "(steps){}",
            u.judged.size(), u.demons, u.metric, ran.value().rows,
            evaluator ? fmt::format("judged by rollouts from {} states, {} skipped for the budget",
                                    evaluator->states(), evaluator->skipped())
                      : std::string("judged by counted online returns"),
            evaluator ? ", a larger budget, or demons whose returns vary"
                      : " or demons whose returns vary")));
  return median(std::move(values));
}

SweepTask user_sweep_task(const SweepSpec& spec) {
  const std::shared_ptr<const UserSweep> u = spec.user;
  SweepTask t;
  t.name = spec.task;
  t.description = fmt::format(
      "{} of the demons \"{}\" ({} demon{}, the median) of {} on {}, {} steps, judged by {}",
      u->metric, u->demons, u->judged.size(), u->judged.size() == 1 ? "" : "s", u->horde_file,
      u->robot.empty() ? "the log " + u->log : "the simulated " + u->robot,
      u->steps == 0 ? std::string("all its") : std::to_string(u->steps),
      u->metric == "greedy_score" ? "greedy rollouts"
      : u->rollout                ? fmt::format("rollouts every {} steps", u->every)
                                  : std::string("counted online returns"));
  t.key = u->fingerprint;
  t.metrics = {u->metric};
  t.lower_is_better = u->metric == "nrmse";
  t.tail_fraction = 1.0;
  t.prepare = [](std::size_t, std::uint64_t, bool) -> Result<std::shared_ptr<const SweepRunData>> {
    return std::shared_ptr<const SweepRunData>(std::make_shared<SweepRunData>());
  };
  t.evaluate = [u](const SweepCell& cell, const SweepRunData&,
                   bool) -> Result<std::vector<SweepRow>> {
    Result<double> m = user_sweep_metric(*u, cell);
    if (!m.ok()) return m.status();
    return std::vector<SweepRow>{{.x = static_cast<double>(u->steps), .metrics = {m.value()}}};
  };
  return t;
}

}  // namespace horde
