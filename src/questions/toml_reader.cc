// Typed, position-aware access to the toml++ tables of a horde file, and the
// template substitution of demon generators.
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>

#include "questions/loader.h"

namespace horde::questions_internal {
namespace {

bool before(const toml::source_position& a, const toml::source_position& b) {
  return a.line != b.line ? a.line < b.line : a.column < b.column;
}

bool is_ident_char(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
}

}  // namespace

namespace {

// Every quoted run of a message longer than 300 bytes cut to 200: a message
// quotes a name or a formula as written, and the input may hold a megabyte
// of one. (A run already cut by excerpt() is shorter, and kept.)
std::string shorten_quotes(std::string message) {
  constexpr std::size_t kMax = 200, kLongest = 300;
  if (message.size() <= kLongest) return message;
  std::string out;
  std::size_t i = 0;
  while (i < message.size()) {
    const std::size_t open = message.find('"', i);
    const std::size_t close = open == std::string::npos ? open : message.find('"', open + 1);
    if (close == std::string::npos) {
      out.append(message, i);
      break;
    }
    out.append(message, i, open + 1 - i);
    const std::string_view run = std::string_view(message).substr(open + 1, close - open - 1);
    out += run.size() > kLongest ? excerpt(run, kMax) : std::string(run);
    out += '"';
    i = close + 1;
  }
  return out;
}

}  // namespace

void fail(const SourceLocation& at, std::string message) {
  throw LoadError{at, shorten_quotes(std::move(message))};
}

std::string excerpt(std::string_view text, std::size_t max) {
  if (text.size() <= max) return std::string(text);
  std::size_t n = max;  // not inside a UTF-8 sequence
  while (n > 0 && (static_cast<unsigned char>(text[n]) & 0xC0) == 0x80) --n;
  return fmt::format("{}... ({} more bytes)", text.substr(0, n), text.size() - n);
}

std::string check_name_length(std::string_view name) {
  if (name.size() <= kMaxNameLength) return "";
  return fmt::format("the name is {} bytes long; a name is at most {}: \"{}\"", name.size(),
                     kMaxNameLength, excerpt(name, 60));
}

std::string located(const SourceLocation& where, const std::string& message) {
  const std::string w = where.str();
  return w.empty() ? message : w + ": " + message;
}

// ---- Source --------------------------------------------------------------------

Source::Source(std::string file, std::string_view text) : file_(std::move(file)), text_(text) {
  std::string_view rest = text_;
  while (true) {
    const std::size_t nl = rest.find('\n');
    std::string_view line = rest.substr(0, nl);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines_.push_back(line);
    if (nl == std::string_view::npos) break;
    rest.remove_prefix(nl + 1);
  }
}

SourceLocation Source::at(const toml::source_position& p) const {
  return SourceLocation{
      .file = file_, .line = static_cast<int>(p.line), .column = static_cast<int>(p.column)};
}

std::string_view Source::raw(const toml::node& n) const {
  const toml::source_region& r = n.source();
  if (r.begin.line == 0 || r.begin.line != r.end.line || r.end.column <= r.begin.column) return {};
  if (r.begin.line > lines_.size()) return {};
  const std::string_view line = lines_[r.begin.line - 1];
  const std::size_t end = r.end.column - 1;
  if (end > line.size()) return {};
  // Columns count characters; they are bytes only on an ASCII line.
  if (std::any_of(line.begin(), line.begin() + static_cast<std::ptrdiff_t>(end),
                  [](char c) { return static_cast<unsigned char>(c) >= 0x80; }))
    return {};
  return line.substr(r.begin.column - 1, end - (r.begin.column - 1));
}

SourceLocation inside_string(const Source& src, const toml::node& n, std::string_view text,
                             std::size_t offset) {
  SourceLocation at = src.at(n);
  const std::string_view raw = src.raw(n);
  if (raw.size() == text.size() + 2 && raw.substr(1, text.size()) == text &&
      (raw.front() == '"' || raw.front() == '\''))
    at.column += static_cast<int>(1 + std::min(offset, text.size()));
  return at;
}

std::vector<std::pair<const toml::key*, const toml::node*>> in_file_order(const toml::table& t) {
  std::vector<std::pair<const toml::key*, const toml::node*>> out;
  for (auto&& [k, v] : t) out.emplace_back(&k, &v);
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return before(a.first->source().begin, b.first->source().begin);
  });
  return out;
}

std::string named_context(std::string_view kind, const toml::table& t) {
  const toml::node* n = t.get("name");
  if (n != nullptr && n->is_string())
    return fmt::format("{} \"{}\"", kind, excerpt(n->as_string()->get()));
  return std::string(kind);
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
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    case toml::node_type::none:
      break;
  }
  return "nothing";
}

double number_value(const Source& src, const toml::node& n, std::string_view context,
                    std::string_view what) {
  if (const toml::value<std::int64_t>* i = n.as_integer()) {
    constexpr std::int64_t kExact = std::int64_t{1} << 53;
    const std::int64_t v = i->get();
    if (v > kExact || v < -kExact) {
      // As written (it may be hexadecimal, or have '_' separators).
      const std::string_view raw = src.raw(n);
      fail(src.at(n), fmt::format("{}: {}: the integer {} is beyond 2^53 = 9007199254740992 in "
                                  "magnitude: a double cannot hold it exactly (write {} if "
                                  "that is meant)",
                                  context, what, raw.empty() ? fmt::format("{}", v) : raw,
                                  static_cast<double>(v)));
    }
    return static_cast<double>(v);
  }
  return n.as_floating_point()->get();
}

void wrong_type(const Source& src, const toml::node& n, std::string_view context,
                std::string_view key, std::string_view expected) {
  fail(src.at(n), fmt::format("{}: {}: expected {}, got {}", context, key, expected, type_name(n)));
}

// ---- generator bindings ------------------------------------------------------------

std::string Bindings::describe() const {
  std::string out;
  for (const TemplateValue& v : values) {
    if (!out.empty()) out += ", ";
    out += v.numeric ? fmt::format("{} = {}", v.name, v.text)
                     : fmt::format("{} = \"{}\"", v.name, v.text);
  }
  return out;
}

const TemplateValue* Bindings::find(std::string_view name) const {
  for (const TemplateValue& v : values)
    if (v.name == name) return &v;
  return nullptr;
}

std::string substitute(const Source& src, const toml::node& at, const std::string& text,
                       const Bindings& bindings, bool for_name, std::string_view context) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '}')
      fail(inside_string(src, at, text, i),
           fmt::format("{}: template \"{}\": '}}' without '{{'", context, text));
    if (c != '{') {
      out += c;
      ++i;
      continue;
    }
    const std::size_t close = text.find('}', i + 1);
    if (close == std::string::npos)
      fail(inside_string(src, at, text, i),
           fmt::format("{}: template \"{}\": '{{' without '}}'", context, text));
    const std::string var = text.substr(i + 1, close - i - 1);
    const TemplateValue* v = bindings.find(var);
    if (v == nullptr) {
      std::string vars;
      for (const std::string& name : bindings.variables)
        vars += fmt::format("{}{}", vars.empty() ? "" : ", ", name);
      fail(inside_string(src, at, text, i),
           fmt::format("{}: unknown template variable \"{}\" in \"{}\"{}; the generator's "
                       "variables are: {}",
                       context, var, text, did_you_mean(var, bindings.variables), vars));
    }
    if (for_name) {
      for (const char ch : v->text) out += is_ident_char(ch) ? ch : '_';
    } else {
      out += v->text;
    }
    i = close + 1;
  }
  return out;
}

// ---- TableReader ----------------------------------------------------------------

TableReader::TableReader(const Source& src, const toml::table& table, std::string context,
                         std::span<const std::string_view> allowed, const Bindings* bindings)
    : src_(src), table_(table), context_(std::move(context)), bindings_(bindings) {
  for (const auto& [k, v] : in_file_order(table_)) {
    (void)v;
    if (std::find(allowed.begin(), allowed.end(), k->str()) != allowed.end()) continue;
    std::vector<std::string> names(allowed.begin(), allowed.end());
    std::string list;
    for (const std::string& a : names) list += fmt::format("{}{}", list.empty() ? "" : ", ", a);
    fail(src_.at(*k),
         fmt::format("unknown key \"{}\" in {}{}; expected one of: {}", excerpt(k->str()), context_,
                     did_you_mean(k->str(), names), list));
  }
}

SourceLocation TableReader::where(std::string_view key) const {
  const toml::node* n = find(key);
  return n != nullptr ? src_.at(*n) : where();
}

SourceLocation TableReader::where_key(std::string_view key) const {
  for (auto&& [k, v] : table_) {
    (void)v;
    if (k.str() == key) return src_.at(k);
  }
  return where();
}

void TableReader::fail_at(std::string_view key, const std::string& message) const {
  fail(where(key), fmt::format("{}: {}: {}", context_, key, message));
}

void TableReader::fail_here(const std::string& message) const {
  fail(where(), fmt::format("{}: {}", context_, message));
}

void TableReader::missing(std::string_view key) const {
  fail_here(fmt::format("missing required key \"{}\"", key));
}

const toml::node& TableReader::require(std::string_view key) const {
  const toml::node* n = find(key);
  if (n == nullptr) missing(key);
  return *n;
}

std::string TableReader::text_of(const toml::node& n, bool for_name) const {
  const std::string& s = n.as_string()->get();
  if (bindings_ == nullptr) return s;
  return substitute(src_, n, s, *bindings_, for_name, context_);
}

std::string TableReader::string(std::string_view key, bool for_name) const {
  const toml::node& n = require(key);
  if (!n.is_string()) wrong_type(src_, n, context_, key, "a string");
  return text_of(n, for_name);
}

std::optional<std::string> TableReader::opt_string(std::string_view key, bool for_name) const {
  if (!has(key)) return std::nullopt;
  return string(key, for_name);
}

std::size_t TableReader::choice(std::string_view key,
                                std::initializer_list<std::string_view> choices,
                                std::size_t default_index) const {
  if (!has(key)) return default_index;
  const std::string s = string(key);
  std::size_t i = 0;
  std::string list;
  for (std::string_view c : choices) {
    if (c == s) return i;
    list += fmt::format("{}\"{}\"", i == 0 ? "" : ", ", c);
    ++i;
  }
  fail_at(key, fmt::format("expected one of {}, got \"{}\"", list, s));
}

double TableReader::number_of(const toml::node& n, std::string_view what,
                              bool allow_infinite) const {
  double v = 0.0;
  if (n.is_number()) {
    v = number_value(src_, n, context_, what);
  } else if (n.is_string() && bindings_ != nullptr) {
    const std::string s = text_of(n);
    const std::optional<double> parsed = parse_plain_number(s);
    if (!parsed)
      fail(src_.at(n), fmt::format("{}: {}: expected a number, got \"{}\"", context_, what, s));
    v = *parsed;
  } else {
    wrong_type(src_, n, context_, what, "a number");
  }
  if (std::isnan(v) || (!allow_infinite && std::isinf(v)))
    fail(src_.at(n), fmt::format("{}: {}: expected a finite number, got {}", context_, what, v));
  return v;
}

double TableReader::number(std::string_view key, double default_value, bool allow_infinite) const {
  const toml::node* n = find(key);
  return n == nullptr ? default_value : number_of(*n, key, allow_infinite);
}

std::optional<double> TableReader::opt_number(std::string_view key, bool allow_infinite) const {
  const toml::node* n = find(key);
  if (n == nullptr) return std::nullopt;
  return number_of(*n, key, allow_infinite);
}

double TableReader::require_number(std::string_view key) const {
  return number_of(require(key), key);
}

std::int64_t TableReader::require_integer(std::string_view key, std::int64_t lo,
                                          std::int64_t hi) const {
  const toml::node& n = require(key);
  std::int64_t v = 0;
  if (n.is_integer()) {
    v = n.as_integer()->get();
  } else if (n.is_string() && bindings_ != nullptr) {
    const std::string s = text_of(n);
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || end != s.data() + s.size())
      fail(src_.at(n), fmt::format("{}: {}: expected an integer, got \"{}\"", context_, key, s));
  } else {
    wrong_type(src_, n, context_, key, "an integer");
  }
  if (v < lo || v > hi)
    fail(src_.at(n),
         fmt::format("{}: {}: expected an integer in [{}, {}], got {}", context_, key, lo, hi, v));
  return v;
}

std::int64_t TableReader::integer(std::string_view key, std::int64_t default_value, std::int64_t lo,
                                  std::int64_t hi) const {
  return has(key) ? require_integer(key, lo, hi) : default_value;
}

bool TableReader::boolean(std::string_view key, bool default_value) const {
  const toml::node* n = find(key);
  if (n == nullptr) return default_value;
  if (!n->is_boolean()) wrong_type(src_, *n, context_, key, "a boolean (true or false)");
  return n->as_boolean()->get();
}

const toml::table* TableReader::opt_table(std::string_view key) const {
  const toml::node* n = find(key);
  if (n == nullptr) return nullptr;
  if (!n->is_table()) wrong_type(src_, *n, context_, key, "a table");
  return n->as_table();
}

const toml::array* TableReader::opt_array(std::string_view key) const {
  const toml::node* n = find(key);
  if (n == nullptr) return nullptr;
  if (!n->is_array()) wrong_type(src_, *n, context_, key, "an array");
  return n->as_array();
}

}  // namespace horde::questions_internal
