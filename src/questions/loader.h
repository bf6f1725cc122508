// The horde-file loader's internal parts (docs/horde-file.md), shared by
// horde_file.cc (the sections), demons.cc (demons, learners, dependencies),
// generators.cc (demon generators), expressions.cc (muParser) and
// toml_reader.cc (typed, position-aware access to toml++ tables).
//
// Errors: inside the loader a problem is thrown as a LoadError (a position and
// a message) and parse_horde_file turns it into one Status. The exception
// never leaves the loader; it keeps the hundreds of checks short.
#ifndef HORDE_SRC_QUESTIONS_LOADER_H_
#define HORDE_SRC_QUESTIONS_LOADER_H_

#include <toml++/toml.h>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "horde/questions/horde_spec.h"

namespace horde::questions_internal {

// ---- errors -------------------------------------------------------------------

struct LoadError {
  SourceLocation where;
  std::string message;
};

// Throws LoadError{at, message}.
[[noreturn]] void fail(const SourceLocation& at, std::string message);

// "where: message" (or just the message when nothing is known of where).
std::string located(const SourceLocation& where, const std::string& message);

// ---- limits of the text (docs/horde-file.md) ------------------------------------

// The longest name (of a signal, demon, action, feature set or policy) and
// the longest formula, in bytes: a name is written on every row of a
// returns file, so a megabyte name would be a gigabyte of output.
inline constexpr std::size_t kMaxNameLength = 200;
inline constexpr std::size_t kMaxFormulaLength = 10000;

// At most `max` bytes of `text`, then "... (N more bytes)" when cut: what a
// message quotes of the input.
std::string excerpt(std::string_view text, std::size_t max = 200);

// "" if `name` is at most kMaxNameLength bytes long, else why not.
std::string check_name_length(std::string_view name);

// ---- names and expressions (expressions.cc) ------------------------------------

// [A-Za-z_][A-Za-z0-9_]*: what muParser accepts as a variable name.
bool is_identifier(std::string_view name);
// A muParser built-in function or constant name (sin, max, _pi, ...).
bool is_reserved_name(std::string_view name);
// "" if `name` may name a signal or a demon, else why not.
std::string check_variable_name(std::string_view name);

// The number a whole string spells (surrounding blanks allowed), if it is one:
// "0.9", "-1", "1e-3". Not "inf", "nan" or "+1" (those go to muParser).
std::optional<double> parse_plain_number(std::string_view text);

// Up to three of `candidates` close to `name` (edit distance, common prefix),
// formatted as ` (did you mean "a" or "b"?)`, or "".
std::string did_you_mean(std::string_view name, std::span<const std::string> candidates);
// `"a", "b", "c"` for short lists, or the first few and a count.
std::string name_list(std::span<const std::string> names, std::size_t max_shown = 12);

// The result of running muParser over a formula's text.
struct FormulaInfo {
  bool ok = true;
  // ok: every variable the formula reads, in order of first appearance, each
  // with its 0-based position in the text.
  std::vector<std::pair<std::string, std::size_t>> variables = {};
  // ok, no variables: the formula's value.
  double value = 0.0;
  // !ok: muParser's message and the 0-based position it gives, at most
  // text.size() (the end: the closing quote in the file).
  std::string message = {};
  std::size_t position = 0;
};
FormulaInfo analyze_formula(const std::string& text);

// ---- the source text ----------------------------------------------------------

class Source {
 public:
  Source(std::string file, std::string_view text);
  const std::string& file() const { return file_; }
  SourceLocation at(const toml::source_position& p) const;
  SourceLocation at(const toml::node& n) const { return at(n.source().begin); }
  SourceLocation at(const toml::key& k) const { return at(k.source().begin); }
  // The characters a value occupies in the file when it lies on one line
  // (a string with its quotes), else "".
  std::string_view raw(const toml::node& n) const;

 private:
  std::string file_;
  std::vector<std::string_view> lines_;  // views into text_
  std::string text_;
};

// A position `offset` characters into a string value whose text is `text`:
// exact when the string is written on one line without escapes, else the
// string's own position.
SourceLocation inside_string(const Source& src, const toml::node& n, std::string_view text,
                             std::size_t offset);

// A table's entries in the order they are written (toml++ iterates in key
// order).
std::vector<std::pair<const toml::key*, const toml::node*>> in_file_order(const toml::table& t);

// `kind "name"` when the table has a string `name`, else `kind`: a context
// for messages given before the name is checked.
std::string named_context(std::string_view kind, const toml::table& t);

// "a table", "an array", "a string", "an integer", "a float", "a boolean", ...
std::string type_name(const toml::node& n);

// The value of an integer or float node as a double. An integer beyond 2^53
// in magnitude, which a double cannot hold exactly, is an error at its
// position naming `context`, `what` and the integer as written.
// REQUIRES: n.is_number().
double number_value(const Source& src, const toml::node& n, std::string_view context,
                    std::string_view what);

// ---- generator bindings -------------------------------------------------------

// One template variable's value in one generated demon.
struct TemplateValue {
  std::string name;  // the variable
  std::string text;  // as written: a string's text, a number's source text
  bool numeric = false;
  double number = 0.0;
};

// The variables of one generated demon, in `each` order.
struct Bindings {
  std::vector<TemplateValue> values;
  std::vector<std::string> variables;  // every variable of the generator
  // `s = "ir_front", g = 0.9`
  std::string describe() const;
  const TemplateValue* find(std::string_view name) const;
};

// Replaces every {var} in `text` with its value's text (in a name, each
// character that may not appear in an identifier becomes '_'). Throws at the
// string's position for an unknown variable or an unmatched brace.
// `context` starts the message.
std::string substitute(const Source& src, const toml::node& at, const std::string& text,
                       const Bindings& bindings, bool for_name, std::string_view context);

// ---- typed access to a table ---------------------------------------------------

class TableReader {
 public:
  // Checks at once that `table` has only the `allowed` keys (an unknown key is
  // an error at its position, naming the allowed ones). `context` names the
  // table in messages: `demon "x"`, `[engine]`. `bindings`, when given, are
  // applied to every string read (a generated demon).
  TableReader(const Source& src, const toml::table& table, std::string context,
              std::span<const std::string_view> allowed, const Bindings* bindings = nullptr);
  TableReader(const Source& src, const toml::table& table, std::string context,
              std::initializer_list<std::string_view> allowed, const Bindings* bindings = nullptr)
      : TableReader(src, table, std::move(context),
                    std::span<const std::string_view>(allowed.begin(), allowed.size()), bindings) {}

  const Source& source() const { return src_; }
  const toml::table& table() const { return table_; }
  const std::string& context() const { return context_; }
  void set_context(std::string context) { context_ = std::move(context); }
  const Bindings* bindings() const { return bindings_; }

  const toml::node* find(std::string_view key) const { return table_.get(key); }
  bool has(std::string_view key) const { return find(key) != nullptr; }
  // The position of the table itself, of a key's value (the table's when the
  // key is absent), of the key itself.
  SourceLocation where() const { return src_.at(table_); }
  SourceLocation where(std::string_view key) const;
  SourceLocation where_key(std::string_view key) const;

  // Throws "context: key: message" at the key's value.
  [[noreturn]] void fail_at(std::string_view key, const std::string& message) const;
  // Throws "context: message" at the table.
  [[noreturn]] void fail_here(const std::string& message) const;
  // Throws "context: missing required key \"key\"" at the table.
  [[noreturn]] void missing(std::string_view key) const;

  // The node of a required key.
  const toml::node& require(std::string_view key) const;

  // Strings (after template substitution; `for_name` as in substitute()).
  std::string string(std::string_view key, bool for_name = false) const;  // required
  std::optional<std::string> opt_string(std::string_view key, bool for_name = false) const;
  // A string from one of `choices`; returns its index.
  std::size_t choice(std::string_view key, std::initializer_list<std::string_view> choices,
                     std::size_t default_index) const;

  // Numbers: an integer or a float (in a generated demon, also a string that
  // becomes a number once substituted). Non-finite values are refused unless
  // allow_infinite.
  double number(std::string_view key, double default_value, bool allow_infinite = false) const;
  std::optional<double> opt_number(std::string_view key, bool allow_infinite = false) const;
  double require_number(std::string_view key) const;
  // Integers in [lo, hi].
  std::int64_t integer(std::string_view key, std::int64_t default_value, std::int64_t lo,
                       std::int64_t hi) const;
  std::int64_t require_integer(std::string_view key, std::int64_t lo, std::int64_t hi) const;
  bool boolean(std::string_view key, bool default_value) const;

  const toml::table* opt_table(std::string_view key) const;
  const toml::array* opt_array(std::string_view key) const;

  // The string a node holds after substitution (the node must be a string).
  std::string text_of(const toml::node& n, bool for_name = false) const;
  // A node as a number (see number()); `what` names it in messages.
  double number_of(const toml::node& n, std::string_view what, bool allow_infinite = false) const;

 private:
  const Source& src_;
  const toml::table& table_;
  std::string context_;
  const Bindings* bindings_;
};

// Throws "context: key: expected E, got T" at n.
[[noreturn]] void wrong_type(const Source& src, const toml::node& n, std::string_view context,
                             std::string_view key, std::string_view expected);

// ---- the loader's shared state --------------------------------------------------

// What an expression may read.
struct Scope {
  std::size_t visible_signals = 0;  // signals [0, visible_signals) may be read
  bool demons = false;              // demons may be read
  std::string_view reader = {};     // "a signal formula", "a policy weight", ...
};

// Names known so far, for resolving references (hashed: a horde may have
// thousands of demons).
struct Names {
  std::vector<std::string> signals;
  std::vector<std::string> demons;  // every demon, generators expanded
  void add_signal(const std::string& name);
  void add_demon(const std::string& name);
  // The index, or kNone.
  std::size_t signal(std::string_view name) const;
  std::size_t demon(std::string_view name) const;

 private:
  std::unordered_map<std::string, std::size_t> signal_index_, demon_index_;
};

// Reads an expression: a number, or a string that is a number, a signal's or
// a demon's name, or a muParser formula (folded to a constant when it reads no
// variable). `key` names it in messages.
Expression read_expression(const TableReader& r, const toml::node& n, std::string_view key,
                           const Names& names, const Scope& scope);
// Checks the variables a formula reads against `scope`; fills e->signals and
// e->demons. Throws at the variable's position.
void resolve_formula(const TableReader& r, const toml::node& n, std::string_view key,
                     const FormulaInfo& info, const std::string& text, const Names& names,
                     const Scope& scope, Expression* e);

// ---- the demons (demons.cc, generators.cc) ---------------------------------------

// One demon as the file gives it: a [[demon]] or [[control]] table, or a
// generator's template with one binding.
struct DemonSource {
  const toml::table* table = nullptr;
  bool control = false;
  std::optional<Bindings> bindings = {};
  std::string name = {};           // resolved in the first pass
  SourceLocation where = {};       // the table (the template's, when generated)
  SourceLocation name_where = {};  // its name's value
  std::string context() const;     // `demon "x"`, `control demon "x" (generated with ...)`
};

// The demons one [[generate]] table makes, in expansion order (the first
// variable of `each` varies slowest), with their names substituted.
std::vector<DemonSource> expand_generator(const Source& src, const toml::table& generator,
                                          const Names& names, const HordeSpec& spec);

// The demons of the file in file order: [[demon]], [[control]] and expanded
// [[generate]] entries interleaved by position. Names are substituted and
// checked (identifiers, unique, no clash with a signal).
std::vector<DemonSource> collect_demons(const Source& src, const toml::table& root,
                                        const Names& names, const HordeSpec& spec);

// The policies' greedy references, resolved once the demons are known.
struct PendingGreedy {
  std::size_t policy = 0;
  std::string demon;
  SourceLocation where;
};

// Reads every demon into spec->demons (signals, actions, feature sets and
// policies already read), resolves the greedy policies, fills depends_on and
// demon_order.
void read_demons(const Source& src, const std::vector<DemonSource>& sources, const Names& names,
                 const std::vector<PendingGreedy>& greedy, HordeSpec* spec);

// The topological order of the demons from their depends_on (file order where
// possible); on a cycle, fills *cycle with its demons (first in file order
// first) and returns an empty order.
std::vector<std::size_t> topological_order(const std::vector<DemonSpec>& demons,
                                           std::vector<std::size_t>* cycle);
// The demons an expression or a policy makes `d` read, sorted and unique.
std::vector<std::size_t> demon_dependencies(const HordeSpec& spec, const DemonSpec& d);

}  // namespace horde::questions_internal

#endif  // HORDE_SRC_QUESTIONS_LOADER_H_
