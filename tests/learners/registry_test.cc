// The learner catalogue: names, aliases, parameter validation and factories.
#include "horde/learners/registry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <span>
#include <string_view>
#include <vector>

#include "learners/learner_table.h"

namespace horde {
namespace {

TEST(Registry, EveryLearnerOfThePapersIsThere) {
  for (const char* name :
       {"td",        "gtd", "gtd2",      "htd",        "pgtd",  "pgtd2",         "etd",  "etdb",
        "abtd",      "ptd", "tb",        "vtrace",     "totd",  "togtd",         "tdrc", "gq",
        "greedy-gq", "q",   "watkins-q", "greedy-abq", "sarsa", "expected-sarsa"}) {
    const LearnerInfo* info = find_learner(name);
    ASSERT_NE(info, nullptr) << name;
    EXPECT_EQ(info->name, name);
    EXPECT_FALSE(info->title.empty()) << name;
    EXPECT_FALSE(info->source.empty()) << name;
    EXPECT_TRUE(uses_param(*info, "alpha")) << name;
  }
  EXPECT_EQ(find_learner("tdc"), find_learner("gtd"));
  EXPECT_EQ(find_learner("nonsense"), nullptr);
}

// learners(), and so `horde learn --help` and horde.learners() in Python,
// list prediction learners first, in documentation order.
TEST(Registry, LearnersInDocumentationOrderWithWhatTheyRead) {
  struct Row {
    std::string_view name;
    std::vector<std::string_view> uses;
  };
  const std::vector<Row> want = {
      {"td", {"alpha"}},
      {"gtd", {"alpha", "alpha_h"}},
      {"gtd2", {"alpha", "alpha_h"}},
      {"htd", {"alpha", "alpha_h"}},
      {"pgtd", {"alpha", "alpha_h"}},
      {"pgtd2", {"alpha", "alpha_h"}},
      {"etd", {"alpha"}},
      {"etdb", {"alpha", "beta"}},
      {"abtd", {"alpha", "zeta", "psi0", "psi_max"}},
      {"ptd", {"alpha"}},
      {"tb", {"alpha"}},
      {"vtrace", {"alpha", "rho_bar", "c_bar"}},
      {"totd", {"alpha"}},
      {"togtd", {"alpha", "alpha_h"}},
      {"tdrc", {"alpha", "alpha_h", "tdrc_beta"}},
      {"gq", {"alpha", "alpha_h"}},
      {"greedy-gq", {"alpha", "alpha_h"}},
      {"q", {"alpha"}},
      {"watkins-q", {"alpha"}},
      {"greedy-abq", {"alpha", "zeta", "psi0", "psi_max"}},
      {"sarsa", {"alpha"}},
      {"expected-sarsa", {"alpha", "epsilon"}},
  };
  const std::span<const LearnerInfo> all = learners();
  ASSERT_EQ(all.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(all[i].name, want[i].name) << i;
    EXPECT_EQ(std::vector<std::string_view>(all[i].uses.begin(), all[i].uses.end()), want[i].uses)
        << want[i].name;
    EXPECT_EQ(all[i].control, i >= 15) << want[i].name;
    for (std::string_view field : want[i].uses) EXPECT_TRUE(uses_param(all[i], field));
    EXPECT_FALSE(uses_param(all[i], "lambda")) << want[i].name;
  }
}

TEST(Registry, NamesAndAliasesAreUnique) {
  std::set<std::string> seen;
  for (const LearnerInfo& info : learners()) {
    EXPECT_TRUE(seen.insert(std::string(info.name)).second) << info.name;
    std::string_view a = info.aliases;
    while (!a.empty()) {
      const std::size_t comma = a.find(',');
      EXPECT_TRUE(seen.insert(std::string(a.substr(0, comma))).second) << a.substr(0, comma);
      if (comma == std::string_view::npos) break;
      a.remove_prefix(comma + 1);
    }
  }
}

TEST(Registry, EveryPredictionLearnerIsBuiltByName) {
  for (const LearnerInfo& info : learners()) {
    if (info.control) continue;
    LearnerSpec spec{
        .algorithm = std::string(info.name),
        .params = {
            .alpha = 0.1, .alpha_h = 0.01, .beta = 0.5, .zeta = 0.5, .psi0 = 1.0, .psi_max = 2.0}};
    auto d = make_prediction_learner<double>(spec, 10, 3);
    ASSERT_TRUE(d.ok()) << info.name << ": " << d.status().message();
    EXPECT_EQ(d.value()->name(), info.name);
    EXPECT_EQ(d.value()->has_h(), info.has_h) << info.name;
    EXPECT_EQ(d.value()->n_demons(), 3u);
    spec.trace.kind = TraceOptions::Kind::kDense;
    auto f = make_prediction_learner<float>(spec, 10, 1);
    ASSERT_TRUE(f.ok()) << info.name;
  }
}

TEST(Registry, ValidationNamesTheParameterAndTheRange) {
  LearnerSpec spec{.algorithm = "gtd", .params = {.alpha = -1.0, .alpha_h = 0.1}};
  Status s = validate(spec);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("alpha = -1"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("(0, inf)"), std::string::npos) << s.message();

  spec = LearnerSpec{.algorithm = "etdb", .params = {.alpha = 0.1, .beta = 1.5}};
  s = validate(spec);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("beta"), std::string::npos) << s.message();
  // td does not read beta, so a bad beta does not matter to it.
  spec.algorithm = "td";
  EXPECT_TRUE(validate(spec).ok());

  spec = LearnerSpec{.algorithm = "abtd",
                     .params = {.alpha = 0.1, .zeta = 0.5, .psi0 = 2.0, .psi_max = 1.0}};
  s = validate(spec);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("psi_max"), std::string::npos) << s.message();

  spec =
      LearnerSpec{.algorithm = "tdrc", .params = {.alpha = 0.1, .alpha_h = 0.5, .tdrc_beta = 2.0}};
  s = validate(spec);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("alpha_h * tdrc_beta < 1"), std::string::npos) << s.message();

  spec = LearnerSpec{.algorithm = "td", .params = {.alpha = std::nan("")}};
  EXPECT_FALSE(validate(spec).ok());

  spec = LearnerSpec{.algorithm = "bogus"};
  s = validate(spec);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("unknown algorithm 'bogus'"), std::string::npos);
  EXPECT_NE(s.message().find("gtd"), std::string::npos) << "lists the known names";

  spec = LearnerSpec{.algorithm = "td", .params = {.alpha = 0.1}, .trace = {.threshold = -1.0}};
  EXPECT_FALSE(validate(spec).ok());
}

TEST(Registry, ControlLearnersAreNotPredictionLearners) {
  LearnerSpec spec{.algorithm = "q", .params = {.alpha = 0.1}};
  auto r = make_prediction_learner<double>(spec, 4, 1);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("control learner"), std::string::npos);
}

// Every row of the learner table has the factories of its kind and only
// those, and the prediction learners come first.
TEST(Registry, TheLearnerTableIsConsistent) { EXPECT_TRUE(learner_table_is_consistent()); }

}  // namespace
}  // namespace horde
