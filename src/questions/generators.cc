// Demon generators ([[generate]], docs/horde-file.md): one template demon and
// the cartesian product of the lists in `each`. Every string of the template
// has its {var} replaced by the variable's value as written in the file; in
// the name, characters an identifier may not hold become '_'.
#include <fmt/format.h>

#include <algorithm>

#include "questions/loader.h"

namespace horde::questions_internal {
namespace {

// The values of one variable of `each`.
std::vector<TemplateValue> variable_values(const Source& src, const std::string& var,
                                           const toml::node& n, const HordeSpec& spec) {
  std::vector<TemplateValue> out;
  const std::string where = fmt::format("generator: each.{}", var);
  if (n.is_string()) {
    const std::string& s = n.as_string()->get();
    if (s != "@sensors" && s != "@signals")
      fail(src.at(n),
           fmt::format("{}: expected a list, \"@sensors\" or \"@signals\", got \"{}\"", where, s));
    for (std::size_t i = 0; i < spec.signals.size(); ++i)
      if (s == "@signals" || !spec.signals[i].derived())
        out.push_back({.name = var, .text = spec.signals[i].name});
    if (out.empty())
      fail(src.at(n), fmt::format("{}: \"{}\" is empty: the file defines no {}", where, s,
                                  s == "@sensors" ? "sensor" : "signal"));
    return out;
  }
  if (!n.is_array())
    fail(src.at(n), fmt::format("{}: expected a list, \"@sensors\" or \"@signals\", got {}", where,
                                type_name(n)));
  const toml::array& a = *n.as_array();
  if (a.empty()) fail(src.at(n), fmt::format("{}: the list is empty", where));
  for (const toml::node& e : a) {
    TemplateValue v{.name = var};
    if (e.is_string()) {
      v.text = e.as_string()->get();
    } else if (e.is_number()) {
      v.numeric = true;
      v.number = number_value(src, e, "generator", "each." + var);
      const std::string_view raw = src.raw(e);
      v.text = !raw.empty() ? std::string(raw) : fmt::format("{}", v.number);
    } else {
      fail(src.at(e), fmt::format("{}: expected strings or numbers, got {}", where, type_name(e)));
    }
    for (const TemplateValue& prev : out)
      if (prev.text == v.text)
        fail(src.at(e), fmt::format("{}: \"{}\" is listed twice", where, v.text));
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace

std::vector<DemonSource> expand_generator(const Source& src, const toml::table& generator,
                                          const Names& names, const HordeSpec& spec) {
  (void)names;
  const TableReader r(src, generator, "generator", {"each", "demon", "control"});
  const toml::table* each = r.opt_table("each");
  if (each == nullptr) r.missing("each");
  if (r.has("demon") == r.has("control"))
    r.fail_here("give exactly one template: a [generate.demon] or a [generate.control] table");
  const bool control = r.has("control");
  const toml::table* tmpl = r.opt_table(control ? "control" : "demon");

  Bindings proto;
  std::vector<std::vector<TemplateValue>> lists;
  for (const auto& [k, v] : in_file_order(*each)) {
    const std::string var(k->str());
    if (!is_identifier(var))
      fail(src.at(*k), fmt::format("generator: each: \"{}\" is not a valid variable name (letters, "
                                   "digits and '_')",
                                   var));
    proto.variables.push_back(var);
    lists.push_back(variable_values(src, var, *v, spec));
  }
  if (lists.empty()) r.fail_at("each", "expected at least one variable");

  const toml::node* name_node = tmpl->get("name");
  const std::string kind = control ? "control demon" : "demon";
  if (name_node == nullptr)
    fail(src.at(*tmpl), fmt::format("generated {}: missing required key \"name\"", kind));
  if (!name_node->is_string()) wrong_type(src, *name_node, "generated " + kind, "name", "a string");
  const std::string& name_template = name_node->as_string()->get();
  for (const std::string& var : proto.variables)
    if (name_template.find("{" + var + "}") == std::string::npos)
      fail(src.at(*name_node),
           fmt::format("generated {}: name \"{}\" does not use the variable \"{}\": the demons "
                       "it makes would share names",
                       kind, name_template, var));

  std::vector<DemonSource> out;
  std::vector<std::size_t> pick(lists.size(), 0);
  while (true) {
    Bindings b = proto;
    for (std::size_t i = 0; i < lists.size(); ++i) b.values.push_back(lists[i][pick[i]]);
    DemonSource d;
    d.table = tmpl;
    d.control = control;
    d.where = src.at(*tmpl);
    d.name_where = src.at(*name_node);
    d.name = substitute(src, *name_node, name_template, b, /*for_name=*/true,
                        fmt::format("generated {} ({})", kind, b.describe()));
    d.bindings = std::move(b);
    out.push_back(std::move(d));
    // The last variable varies fastest.
    std::size_t i = lists.size();
    while (i > 0 && ++pick[i - 1] == lists[i - 1].size()) pick[--i] = 0;
    if (i == 0) break;
  }
  return out;
}

}  // namespace horde::questions_internal
