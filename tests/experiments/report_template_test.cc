// The reports' Markdown templates (src/experiments/report_template.h): the
// sections, the placeholders and their formats, and the errors that keep a
// template and the code that fills it in step: an unknown placeholder, an
// unused value, a missing section.
#include "experiments/report_template.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "experiments/templates.h"
#include "horde/experiments/experiment.h"

namespace horde::experiments {
namespace {

constexpr const char* kText =
    "A note for the editor, never rendered.\n"
    "<!-- section intro -->\n"
    "\n"
    "The robot ran {{runs}} runs of {{steps}} steps in {{wall:.1f}} s.\n"
    "\n"
    "<!-- section list -->\n"
    "- {{name}} at {0, 0.5, 1} (braces are text)\n"
    "- again: {{name}}\n"
    "<!-- section empty -->\n";

ReportTemplate Parsed() {
  Result<ReportTemplate> t = ReportTemplate::parse(kText, "t.md");
  EXPECT_TRUE(t.ok()) << t.status().message();
  return std::move(t).value();
}

TEST(ReportTemplate, SectionsRunToTheNextMarkerWithoutTheirBlankEdges) {
  const ReportTemplate t = Parsed();
  EXPECT_EQ(t.sections(), (std::vector<std::string>{"intro", "list", "empty"}));
  EXPECT_EQ(t.placeholders("intro"), (std::vector<std::string>{"runs", "steps", "wall"}));
  EXPECT_EQ(t.placeholders("list"), (std::vector<std::string>{"name"}));
  EXPECT_EQ(t.render("empty", {}).value(), "");
}

TEST(ReportTemplate, PlaceholdersTakeTheirValuesWithFmtFormats) {
  const ReportTemplate t = Parsed();
  Result<std::string> r = t.render(
      "intro", {{"runs", std::uint64_t{3}}, {"steps", std::int64_t{-2}}, {"wall", 12.345}});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value(), "The robot ran 3 runs of -2 steps in 12.3 s.");
  // "{}" formats a double in its shortest exact form; a name used twice
  // takes one value.
  EXPECT_EQ(t.render("list", {{"name", 0.1}}).value(),
            "- 0.1 at {0, 0.5, 1} (braces are text)\n- again: 0.1");
  EXPECT_EQ(t.render("list", {{"name", std::string("td")}}).value(),
            "- td at {0, 0.5, 1} (braces are text)\n- again: td");
}

TEST(ReportTemplate, AnUnknownPlaceholderIsAnError) {
  Result<std::string> r = Parsed().render("intro", {{"runs", 1.0}, {"wall", 2.0}});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("t.md, section \"intro\""), std::string::npos);
  EXPECT_NE(r.status().message().find("{{steps}} has no value"), std::string::npos)
      << r.status().message();
}

TEST(ReportTemplate, AnUnusedValueIsAnError) {
  Result<std::string> r = Parsed().render("list", {{"name", 1.0}, {"extra", 2.0}});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("the value \"extra\" has no placeholder"), std::string::npos)
      << r.status().message();
  // Nor may a value be given twice.
  EXPECT_FALSE(Parsed().render("list", {{"name", 1.0}, {"name", 2.0}}).ok());
}

TEST(ReportTemplate, AMissingSectionOrABadFormatIsAnError) {
  Result<std::string> r = Parsed().render("outro", {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("no section \"outro\" (it has: intro, list, empty)"),
            std::string::npos)
      << r.status().message();
  // A number's format on text.
  EXPECT_FALSE(
      Parsed().render("intro", {{"runs", 1.0}, {"steps", 1.0}, {"wall", std::string("x")}}).ok());
}

TEST(ReportTemplate, MalformedTemplatesAreRejectedWithTheirLine) {
  Result<ReportTemplate> twice =
      ReportTemplate::parse("<!-- section a -->\nx\n<!-- section a -->\ny\n", "d.md");
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("d.md:3: section \"a\" again"), std::string::npos)
      << twice.status().message();
  EXPECT_FALSE(ReportTemplate::parse("<!-- section a -->\n{{open\n", "o.md").ok());
  EXPECT_FALSE(ReportTemplate::parse("<!-- section a -->\n{{x;y}}\n", "s.md").ok());
  EXPECT_FALSE(ReportTemplate::parse("<!-- section A B -->\n", "n.md").ok());
}

TEST(ReportTemplate, EveryExperimentHasATemplateThatParses) {
  for (const ExperimentInfo& e : all_experiments()) {
    const std::string name = std::string(e.name) + ".md";
    Result<ReportTemplate> t = ReportTemplate::load(name);
    ASSERT_TRUE(t.ok()) << name << ": " << t.status().message();
    EXPECT_FALSE(t.value().sections().empty()) << name;
  }
  EXPECT_EQ(report_template_file_names().size(), all_experiments().size());
  EXPECT_FALSE(ReportTemplate::load("nexting.md").ok());
}

}  // namespace
}  // namespace horde::experiments
