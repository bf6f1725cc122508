#include "experiments/report_template.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <optional>

#include "experiments/templates.h"

namespace horde::experiments {
namespace {

constexpr std::string_view kMarkerBegin = "<!-- section ";
constexpr std::string_view kMarkerEnd = " -->";

bool name_char(char c) {
  return std::islower(static_cast<unsigned char>(c)) ||
         std::isdigit(static_cast<unsigned char>(c)) || c == '_';
}

// One placeholder at text[begin, end): its name and format spec.
struct Placeholder {
  std::size_t begin = 0, end = 0;
  std::string name, spec;
};

// The next placeholder at or after `from`, or nullopt; an error for `{{name`
// that is never closed.
Result<std::optional<Placeholder>> next_placeholder(std::string_view text, std::size_t from,
                                                    std::string_view where) {
  for (std::size_t open = text.find("{{", from); open != std::string_view::npos;
       open = text.find("{{", open + 1)) {
    const std::size_t start = open + 2;
    if (start >= text.size() || !name_char(text[start]) ||
        std::isdigit(static_cast<unsigned char>(text[start])))
      continue;  // not a placeholder: braces as text
    const std::size_t close = text.find("}}", start);
    if (close == std::string_view::npos)
      return Status::InvalidArgument(
          fmt::format("{}: a placeholder \"{}\" is not closed with }}}}", where,
                      text.substr(open, std::min<std::size_t>(30, text.size() - open))));
    Placeholder p{.begin = open, .end = close + 2};
    const std::string_view inside = text.substr(start, close - start);
    std::size_t n = 0;
    while (n < inside.size() && name_char(inside[n])) ++n;
    p.name = std::string(inside.substr(0, n));
    if (n < inside.size()) {
      if (inside[n] != ':')
        return Status::InvalidArgument(fmt::format(
            "{}: placeholder \"{{{{{}}}}}\": expected {{{{name}}}} or {{{{name:format}}}}", where,
            inside));
      p.spec = std::string(inside.substr(n + 1));
    }
    return std::optional<Placeholder>(std::move(p));
  }
  return std::optional<Placeholder>();
}

std::string format_value(const TemplateValue& value, const std::string& spec) {
  const std::string f = "{:" + spec + "}";
  return std::visit([&](const auto& v) { return fmt::format(fmt::runtime(f), v); }, value);
}

// Drops the blank lines at both ends of a section.
std::string trim_blank_lines(std::string_view s) {
  std::size_t b = 0;
  while (b < s.size()) {
    const std::size_t eol = s.find('\n', b);
    const std::string_view line = s.substr(b, eol == std::string_view::npos ? s.npos : eol - b);
    if (line.find_first_not_of(" \t\r") != std::string_view::npos) break;
    if (eol == std::string_view::npos) return {};
    b = eol + 1;
  }
  std::size_t e = s.size();
  while (e > b && (s[e - 1] == '\n' || s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r'))
    --e;
  return std::string(s.substr(b, e - b));
}

}  // namespace

Result<ReportTemplate> ReportTemplate::load(std::string_view name) {
  const std::optional<std::string_view> text = report_template_file(name);
  if (!text) return Status::NotFound(fmt::format("no report template named \"{}\"", name));
  return parse(*text, std::string(name));
}

Result<ReportTemplate> ReportTemplate::parse(std::string_view text, std::string name) {
  std::vector<Section> sections;
  std::string current;
  bool in_section = false;
  auto close = [&] {
    if (in_section) sections.back().text = trim_blank_lines(current);
    current.clear();
  };
  std::size_t line_no = 0;
  for (std::size_t b = 0; b <= text.size();) {
    const std::size_t eol = text.find('\n', b);
    const std::string_view line =
        text.substr(b, eol == std::string_view::npos ? std::string_view::npos : eol - b);
    ++line_no;
    if (line.starts_with(kMarkerBegin) && line.ends_with(kMarkerEnd)) {
      const std::string_view section =
          line.substr(kMarkerBegin.size(), line.size() - kMarkerBegin.size() - kMarkerEnd.size());
      if (section.empty() || !std::all_of(section.begin(), section.end(),
                                          [](char c) { return name_char(c) || c == '-'; }))
        return Status::InvalidArgument(
            fmt::format("{}:{}: a section name is letters, digits, '-' and '_'", name, line_no));
      for (const Section& s : sections)
        if (s.name == section)
          return Status::InvalidArgument(
              fmt::format("{}:{}: section \"{}\" again", name, line_no, section));
      close();
      sections.push_back({std::string(section), {}});
      in_section = true;
    } else if (in_section) {
      current += line;
      current += '\n';
    }
    if (eol == std::string_view::npos) break;
    b = eol + 1;
  }
  close();
  for (const Section& s : sections) {
    const std::string where = fmt::format("{}, section \"{}\"", name, s.name);
    for (std::size_t at = 0;;) {
      Result<std::optional<Placeholder>> p = next_placeholder(s.text, at, where);
      if (!p.ok()) return p.status();
      if (!p.value()) break;
      at = p.value()->end;
    }
  }
  return ReportTemplate(std::move(name), std::move(sections));
}

std::vector<std::string> ReportTemplate::sections() const {
  std::vector<std::string> out;
  for (const Section& s : sections_) out.push_back(s.name);
  return out;
}

const ReportTemplate::Section* ReportTemplate::find(std::string_view section) const {
  for (const Section& s : sections_)
    if (s.name == section) return &s;
  return nullptr;
}

std::vector<std::string> ReportTemplate::placeholders(std::string_view section) const {
  std::vector<std::string> out;
  const Section* s = find(section);
  if (s == nullptr) return out;
  for (std::size_t at = 0;;) {
    Result<std::optional<Placeholder>> p = next_placeholder(s->text, at, name_);
    if (!p.ok() || !p.value()) break;
    if (std::find(out.begin(), out.end(), p.value()->name) == out.end())
      out.push_back(p.value()->name);
    at = p.value()->end;
  }
  return out;
}

Result<std::string> ReportTemplate::render(std::string_view section,
                                           const TemplateValues& values) const {
  const Section* s = find(section);
  if (s == nullptr)
    return Status::InvalidArgument(fmt::format("{}: no section \"{}\" (it has: {})", name_, section,
                                               fmt::join(sections(), ", ")));
  const std::string where = fmt::format("{}, section \"{}\"", name_, section);
  for (std::size_t i = 0; i < values.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (values[i].first == values[j].first)
        return Status::InvalidArgument(
            fmt::format("{}: the value \"{}\" is given twice", where, values[i].first));
  std::vector<bool> used(values.size(), false);
  std::string out;
  std::size_t at = 0;
  for (;;) {
    Result<std::optional<Placeholder>> p = next_placeholder(s->text, at, where);
    if (!p.ok()) return p.status();
    if (!p.value()) break;
    const Placeholder& ph = *p.value();
    out.append(s->text, at, ph.begin - at);
    std::size_t k = 0;
    while (k < values.size() && values[k].first != ph.name) ++k;
    if (k == values.size())
      return Status::InvalidArgument(
          fmt::format("{}: the placeholder {{{{{}}}}} has no value", where, ph.name));
    used[k] = true;
    try {
      out += format_value(values[k].second, ph.spec);
    } catch (const fmt::format_error& e) {
      return Status::InvalidArgument(
          fmt::format("{}: the placeholder {{{{{}:{}}}}}: {}", where, ph.name, ph.spec, e.what()));
    }
    at = ph.end;
  }
  out.append(s->text, at, std::string::npos);
  for (std::size_t k = 0; k < values.size(); ++k)
    if (!used[k])
      return Status::InvalidArgument(
          fmt::format("{}: the value \"{}\" has no placeholder", where, values[k].first));
  return out;
}

Status ReportTemplate::append(Report& report, std::string_view section,
                              const TemplateValues& values) const {
  Result<std::string> text = render(section, values);
  if (!text.ok()) return text.status();
  report.text(text.value());
  return Status::Ok();
}

}  // namespace horde::experiments
