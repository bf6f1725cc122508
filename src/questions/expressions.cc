// Expressions of a horde file: names, numbers and muParser formulas.
//
// A formula is checked once at load time with muParser: its syntax, and the
// variables it reads (GetUsedVar, which also lists names that are not
// defined). Each variable must be a signal or a demon the expression may
// read; the engine compiles the formula again over its own variables.
#include <fmt/format.h>
#include <muParser.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>

#include "questions/loader.h"

namespace horde::questions_internal {
namespace {

bool is_ident_start(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
bool is_ident_char(char c) { return is_ident_start(c) || (c >= '0' && c <= '9'); }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// The identifiers of a formula's text with the position of their first
// appearance; numbers (1e-3, .5) are skipped so that their exponents are not
// taken for names.
std::map<std::string, std::size_t, std::less<>> identifier_positions(std::string_view text) {
  std::map<std::string, std::size_t, std::less<>> out;
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (is_digit(c) || (c == '.' && i + 1 < text.size() && is_digit(text[i + 1]))) {
      while (i < text.size() && (is_digit(text[i]) || text[i] == '.')) ++i;
      if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
        std::size_t j = i + 1;
        if (j < text.size() && (text[j] == '+' || text[j] == '-')) ++j;
        if (j < text.size() && is_digit(text[j])) {
          i = j;
          while (i < text.size() && is_digit(text[i])) ++i;
        }
      }
    } else if (is_ident_start(c)) {
      const std::size_t start = i;
      while (i < text.size() && is_ident_char(text[i])) ++i;
      out.emplace(std::string(text.substr(start, i - start)), start);
    } else {
      ++i;
    }
  }
  return out;
}

// The optimal-string-alignment distance: insertions, deletions,
// substitutions and transpositions of neighbours each cost 1.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t w = b.size() + 1;
  std::vector<std::size_t> d((a.size() + 1) * w);
  for (std::size_t i = 0; i <= a.size(); ++i) d[i * w] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      std::size_t v =
          std::min({d[(i - 1) * w + j] + 1, d[i * w + j - 1] + 1, d[(i - 1) * w + j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        v = std::min(v, d[(i - 2) * w + j - 2] + 1);
      d[i * w + j] = v;
    }
  return d[a.size() * w + b.size()];
}

// What a name in an expression turns out to be.
enum class Found { kSignal, kDemon };

// Resolves one variable of an expression against the scope; throws at `at`.
std::pair<Found, std::size_t> resolve_name(const TableReader& r, std::string_view key,
                                           const std::string& name, const SourceLocation& at,
                                           const Names& names, const Scope& scope) {
  if (const std::size_t i = names.signal(name); i != kNone) {
    if (i < scope.visible_signals) return {Found::kSignal, i};
    fail(at, fmt::format("{}: {}: signal \"{}\" is defined after this one; {} may read only "
                         "earlier signals",
                         r.context(), key, name, scope.reader));
  }
  if (const std::size_t k = names.demon(name); k != kNone) {
    if (scope.demons) return {Found::kDemon, k};
    fail(at, fmt::format("{}: {}: {} may read only signals, not demon \"{}\"", r.context(), key,
                         scope.reader, name));
  }
  std::vector<std::string> candidates(
      names.signals.begin(),
      names.signals.begin() +
          static_cast<std::ptrdiff_t>(std::min(scope.visible_signals, names.signals.size())));
  const std::size_t n_signals = candidates.size();
  if (scope.demons) candidates.insert(candidates.end(), names.demons.begin(), names.demons.end());
  std::string msg = fmt::format("{}: {}: unknown {} \"{}\"{}", r.context(), key,
                                scope.demons ? "signal or demon" : "signal", name,
                                did_you_mean(name, candidates));
  if (n_signals == 0)
    msg += "; no signal may be read here";
  else
    msg += fmt::format("; signals are: {}",
                       name_list(std::span<const std::string>(candidates.data(), n_signals)));
  if (scope.demons && candidates.size() > n_signals)
    msg += fmt::format("; demons are: {}",
                       name_list(std::span<const std::string>(candidates.data() + n_signals,
                                                              candidates.size() - n_signals)));
  fail(at, msg);
}

}  // namespace

void Names::add_signal(const std::string& name) {
  signal_index_.emplace(name, signals.size());
  signals.push_back(name);
}

void Names::add_demon(const std::string& name) {
  demon_index_.emplace(name, demons.size());
  demons.push_back(name);
}

std::size_t Names::signal(std::string_view name) const {
  const auto it = signal_index_.find(std::string(name));
  return it == signal_index_.end() ? kNone : it->second;
}

std::size_t Names::demon(std::string_view name) const {
  const auto it = demon_index_.find(std::string(name));
  return it == demon_index_.end() ? kNone : it->second;
}

bool is_identifier(std::string_view name) {
  if (name.empty() || !is_ident_start(name.front())) return false;
  return std::all_of(name.begin(), name.end(), is_ident_char);
}

bool is_reserved_name(std::string_view name) {
  static const std::vector<std::string> reserved = [] {
    mu::Parser p;
    std::vector<std::string> out;
    for (const auto& kv : p.GetFunDef()) out.push_back(kv.first);
    for (const auto& kv : p.GetConst()) out.push_back(kv.first);
    return out;
  }();
  return std::find(reserved.begin(), reserved.end(), name) != reserved.end();
}

std::string check_variable_name(std::string_view name) {
  if (std::string bad = check_name_length(name); !bad.empty()) return bad;
  if (!is_identifier(name))
    return fmt::format(
        "\"{}\" is not a valid name: use letters, digits and '_', not starting with a digit "
        "(formulas read it as a variable)",
        name);
  if (is_reserved_name(name))
    return fmt::format("\"{}\" is a muParser function or constant and cannot name a variable",
                       name);
  return "";
}

std::optional<double> parse_plain_number(std::string_view text) {
  text = trim(text);
  if (text.empty()) return std::nullopt;
  const char c = text.front();
  if (!(is_digit(c) || c == '-' || c == '.')) return std::nullopt;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

std::string did_you_mean(std::string_view name, std::span<const std::string> candidates) {
  // The edit distance costs the product of the lengths: a name too long to
  // be a name is not a typo of one.
  if (name.size() > kMaxNameLength) return "";
  std::vector<std::pair<std::size_t, std::string_view>> close;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(name, c);
    const std::size_t longest = std::max(name.size(), c.size());
    const bool prefix =
        name.size() >= 3 && c.size() >= 3 &&
        (c.starts_with(name) || std::string_view(name).starts_with(std::string_view(c)));
    if (d <= (longest <= 4 ? 1 : 2) && d < longest)
      close.emplace_back(d, c);
    else if (prefix)
      close.emplace_back(3, c);
  }
  if (close.empty()) return "";
  std::stable_sort(close.begin(), close.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  if (close.size() > 3) close.resize(3);
  std::string out = " (did you mean ";
  for (std::size_t i = 0; i < close.size(); ++i) {
    if (i > 0) out += i + 1 == close.size() ? " or " : ", ";
    out += fmt::format("\"{}\"", close[i].second);
  }
  return out + "?)";
}

std::string name_list(std::span<const std::string> names, std::size_t max_shown) {
  std::string out;
  const std::size_t shown = std::min(names.size(), max_shown);
  for (std::size_t i = 0; i < shown; ++i)
    out += fmt::format("{}\"{}\"", i == 0 ? "" : ", ", names[i]);
  if (names.size() > shown) out += fmt::format(" and {} more", names.size() - shown);
  return out;
}

FormulaInfo analyze_formula(const std::string& text) {
  FormulaInfo info;
  auto error = [&](std::string message, std::size_t pos) {
    info.ok = false;
    info.message = std::move(message);
    info.position = std::min(pos, text.size());
    return info;
  };
  // '=' alone assigns to a variable in muParser: certainly a mistaken '=='.
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '=') continue;
    const char before = i > 0 ? text[i - 1] : ' ';
    const char after = i + 1 < text.size() ? text[i + 1] : ' ';
    if (after == '=') {
      ++i;
      continue;
    }
    if (before == '<' || before == '>' || before == '!') continue;
    return error("'=' assigns in muParser; compare with '=='", i);
  }
  try {
    mu::Parser p;
    p.SetExpr(text);
    const mu::varmap_type used = p.GetUsedVar();  // names, defined or not
    const auto positions = identifier_positions(text);
    for (const auto& kv : used) {
      const std::string& name = kv.first;
      const auto it = positions.find(name);
      const std::size_t pos = it != positions.end() ? it->second : text.find(name);
      if (!is_identifier(name))
        return error(fmt::format("unexpected token \"{}\"", name),
                     pos == std::string::npos ? 0 : pos);
      info.variables.emplace_back(name, pos);
    }
    std::sort(info.variables.begin(), info.variables.end(),
              [](const auto& a, const auto& b) { return a.second < b.second; });
    // Evaluate once over dummy values: finds what only evaluation checks
    // (the number of results).
    std::vector<double> dummy(info.variables.size(), 0.0);
    for (std::size_t i = 0; i < dummy.size(); ++i) p.DefineVar(info.variables[i].first, &dummy[i]);
    const double v = p.Eval();
    if (p.GetNumResults() != 1)
      return error(fmt::format("a formula gives one value, this one gives {} (a stray ',')",
                               p.GetNumResults()),
                   text.find(','));
    info.value = v;
  } catch (const mu::Parser::exception_type& e) {
    const int pos = e.GetPos();
    std::string msg = e.GetMsg();
    // muParser ends some messages with " at position N." / "."; the location
    // says where.
    if (const std::size_t at = msg.find(" at position "); at != std::string::npos) msg.resize(at);
    while (!msg.empty() && (msg.back() == '.' || msg.back() == ' ')) msg.pop_back();
    return error(msg, pos < 0 ? text.size() : static_cast<std::size_t>(pos));
  }
  return info;
}

void resolve_formula(const TableReader& r, const toml::node& n, std::string_view key,
                     const FormulaInfo& info, const std::string& text, const Names& names,
                     const Scope& scope, Expression* e) {
  for (const auto& [name, pos] : info.variables) {
    const SourceLocation at = inside_string(r.source(), n, text, pos);
    const auto [found, index] = resolve_name(r, key, name, at, names, scope);
    std::vector<std::size_t>& list = found == Found::kSignal ? e->signals : e->demons;
    if (std::find(list.begin(), list.end(), index) == list.end()) list.push_back(index);
  }
}

Expression read_expression(const TableReader& r, const toml::node& n, std::string_view key,
                           const Names& names, const Scope& scope) {
  const Source& src = r.source();
  Expression e;
  e.where = src.at(n);
  if (n.is_number()) {
    const double v = number_value(src, n, r.context(), key);
    if (!std::isfinite(v))
      fail(e.where, fmt::format("{}: {}: expected a finite number, got {}", r.context(), key, v));
    e.kind = Expression::Kind::kConstant;
    e.value = v;
    const std::string_view raw = src.raw(n);
    e.text = !raw.empty() ? std::string(raw) : fmt::format("{}", v);
    return e;
  }
  if (!n.is_string()) wrong_type(src, n, r.context(), key, "a number or a string");
  const std::string text = r.text_of(n);
  if (text.size() > kMaxFormulaLength)
    fail(e.where, fmt::format("{}: {}: the formula is {} bytes long; a formula is at most {}: "
                              "\"{}\"",
                              r.context(), key, text.size(), kMaxFormulaLength, excerpt(text, 60)));
  e.text = text;
  if (const std::optional<double> v = parse_plain_number(text)) {
    const std::string_view digits = trim(text);
    if (std::abs(*v) > 9007199254740992.0 &&
        digits.find_first_not_of("-0123456789") == std::string_view::npos)
      fail(e.where, fmt::format("{}: {}: the integer {} is beyond 2^53 = 9007199254740992 in "
                                "magnitude: a double cannot hold it exactly (write {} if that "
                                "is meant)",
                                r.context(), key, excerpt(digits, 40), *v));
    e.kind = Expression::Kind::kConstant;
    e.value = *v;
    return e;
  }
  const std::string_view name = trim(text);
  if (name.empty()) fail(e.where, fmt::format("{}: {}: the expression is empty", r.context(), key));
  if (is_identifier(name) && !is_reserved_name(name)) {
    const std::size_t offset = static_cast<std::size_t>(name.data() - text.data());
    const auto [found, index] =
        resolve_name(r, key, std::string(name), inside_string(src, n, text, offset), names, scope);
    e.kind = found == Found::kSignal ? Expression::Kind::kSignal : Expression::Kind::kDemon;
    e.index = index;
    return e;
  }
  const FormulaInfo info = analyze_formula(text);
  if (!info.ok)
    fail(inside_string(src, n, text, info.position),
         fmt::format("{}: {}: formula \"{}\": {}", r.context(), key, excerpt(text), info.message));
  resolve_formula(r, n, key, info, text, names, scope, &e);
  if (info.variables.empty()) {
    if (!std::isfinite(info.value))
      fail(e.where, fmt::format("{}: {}: formula \"{}\" reads no variable and is {}, not a "
                                "finite number",
                                r.context(), key, excerpt(text), info.value));
    e.kind = Expression::Kind::kConstant;
    e.value = info.value;
    return e;
  }
  e.kind = Expression::Kind::kFormula;
  return e;
}

}  // namespace horde::questions_internal
