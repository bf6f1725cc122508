// The prose of an experiment's report, kept in a Markdown template
// (src/experiments/templates/NAME.md, built into the binary) with named
// placeholders for the numbers, so that the text can be read and edited as
// text and the code only supplies the values.
//
//   auto t = ReportTemplate::load("horde-time-to-stop.md").value();
//   report.heading("What we did");
//   if (Status s = t.append(report, "what-we-did", {{"runs", shape.runs}, {"wall", wall}});
//       !s.ok())
//     return s;
//
// A template is a list of sections. A line `<!-- section NAME -->` starts
// section NAME, which runs to the next such line; the text before the first
// is a note for whoever edits the template and is never rendered. A section's
// leading and trailing blank lines are dropped; each paragraph is one line,
// as the report prints it. In a section, `{{name}}` is replaced by the value
// `name` as fmt's "{}" formats it, and `{{name:SPEC}}` as "{:SPEC}" does
// (`{{wall:.1f}}`). Any other brace is text.
//
// render() fails, naming the template, the section and the name, when the
// section does not exist, when a placeholder has no value (an unknown
// placeholder) and when a value has no placeholder in the section (an unused
// one), so that template and code cannot drift apart unnoticed.
#ifndef HORDE_SRC_EXPERIMENTS_REPORT_TEMPLATE_H_
#define HORDE_SRC_EXPERIMENTS_REPORT_TEMPLATE_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "horde/report/report.h"
#include "horde/util/status.h"

namespace horde::experiments {

// A placeholder's value: text, or a number that the placeholder formats.
using TemplateValue = std::variant<std::string, double, std::int64_t, std::uint64_t>;
using TemplateValues = std::vector<std::pair<std::string, TemplateValue>>;

class ReportTemplate {
 public:
  // The embedded template with this base name ("horde-time-to-stop.md").
  static Result<ReportTemplate> load(std::string_view name);
  // A template from its text; `name` is for messages. Errors: a section
  // named twice, a placeholder that is not closed or has no name.
  static Result<ReportTemplate> parse(std::string_view text, std::string name);

  const std::string& name() const { return name_; }
  // The section names, in the template's order.
  std::vector<std::string> sections() const;
  // The placeholders of a section, in order of first appearance (empty for
  // a section that does not exist).
  std::vector<std::string> placeholders(std::string_view section) const;

  // The section's text with every placeholder replaced by its value.
  Result<std::string> render(std::string_view section, const TemplateValues& values) const;
  // Renders the section and appends it to the report as a paragraph.
  [[nodiscard]] Status append(Report& report, std::string_view section,
                              const TemplateValues& values = {}) const;

 private:
  struct Section {
    std::string name;
    std::string text;
  };
  ReportTemplate(std::string name, std::vector<Section> sections)
      : name_(std::move(name)), sections_(std::move(sections)) {}
  const Section* find(std::string_view section) const;

  std::string name_;
  std::vector<Section> sections_;
};

}  // namespace horde::experiments

#endif  // HORDE_SRC_EXPERIMENTS_REPORT_TEMPLATE_H_
