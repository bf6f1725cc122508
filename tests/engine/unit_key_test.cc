// Which demons share a unit, and so a trace (docs/horde.md, "Units"): only
// demons equal in every part of the unit key. Two demons that differ in any
// one field of LearnerParams or TraceOptions, or in any other part of the
// key, learn apart; a compile-time count of the fields of both structs fails
// here when a field is added without a row below.
#include <gtest/gtest.h>

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "engine/horde_test_util.h"
#include "horde/engine/horde.h"

namespace horde {
namespace {

using testing::AddDemon;
using testing::BaseSpec;
using testing::Formula;

// The number of fields of an aggregate: the most initialisers T{...} takes
// (every field here is a scalar or an enum, so no brace elision).
struct AnyField {
  template <typename T>
  constexpr operator T() const {
    return T{};
  }
};
template <typename T, typename... Fields>
constexpr std::size_t FieldCount() {
  if constexpr (requires { T{Fields{}..., AnyField{}}; })
    return FieldCount<T, Fields..., AnyField>();
  else
    return sizeof...(Fields);
}

// A new field must get a row in kLearnerVariations (or kTraceVariations) and
// this count raised with it.
static_assert(FieldCount<LearnerParams>() == 10, "a LearnerParams field has no row below");
static_assert(FieldCount<TraceOptions>() == 3, "a TraceOptions field has no row below");

// One field changed from its default, to a value the learner accepts.
struct Variation {
  const char* field;
  std::function<void(LearnerSpec*)> apply;
};

const Variation kLearnerVariations[] = {
    {"alpha", [](LearnerSpec* s) { s->params.alpha = 0.07; }},
    {"alpha_h", [](LearnerSpec* s) { s->params.alpha_h = 0.01; }},
    {"beta", [](LearnerSpec* s) { s->params.beta = 0.5; }},
    {"zeta", [](LearnerSpec* s) { s->params.zeta = 0.5; }},
    {"psi0", [](LearnerSpec* s) { s->params.psi0 = 0.5; }},
    {"psi_max", [](LearnerSpec* s) { s->params.psi_max = 2.0; }},
    {"rho_bar", [](LearnerSpec* s) { s->params.rho_bar = 0.5; }},
    {"c_bar", [](LearnerSpec* s) { s->params.c_bar = 0.5; }},
    {"tdrc_beta", [](LearnerSpec* s) { s->params.tdrc_beta = 0.5; }},
    {"epsilon", [](LearnerSpec* s) { s->params.epsilon = 0.1; }},
};

const Variation kTraceVariations[] = {
    {"kind", [](LearnerSpec* s) { s->trace.kind = TraceOptions::Kind::kDense; }},
    {"threshold", [](LearnerSpec* s) { s->trace.threshold = 1e-6; }},
    {"max_entries", [](LearnerSpec* s) { s->trace.max_entries = 4096; }},
};

// Two td demons over the same features, policy, gamma and lambda, learning
// different cumulants: one unit unless `vary` changes the second.
HordeSpec TwoDemons(const std::function<void(DemonSpec*)>& vary = {}) {
  HordeSpec s = BaseSpec(2, 2);
  AddDemon(&s, "first", "td", 0, 0.9, 0.5, 1, {.alpha = 0.05});
  AddDemon(&s, "second", "td", 1, 0.9, 0.5, 1, {.alpha = 0.05});
  if (vary) vary(&s.demons[1]);
  return s;
}

// The number of units the engine forms for `s`.
std::size_t UnitCount(const HordeSpec& s) {
  auto h = Horde::create(s);
  EXPECT_TRUE(h.ok()) << h.status().message();
  return h.ok() ? h.value()->units().size() : 0;
}

TEST(UnitKey, DemonsEqualButForTheCumulantShareAUnit) { EXPECT_EQ(UnitCount(TwoDemons()), 1u); }

TEST(UnitKey, TheRowsCoverEveryFieldOnce) {
  std::vector<LearnerSpec> varied;
  for (std::span<const Variation> rows : {std::span<const Variation>(kLearnerVariations),
                                          std::span<const Variation>(kTraceVariations)}) {
    for (const Variation& v : rows) {
      LearnerSpec spec;
      v.apply(&spec);
      varied.push_back(spec);
    }
  }
  ASSERT_EQ(varied.size(), FieldCount<LearnerParams>() + FieldCount<TraceOptions>());
  const LearnerSpec plain;
  for (std::size_t i = 0; i < varied.size(); ++i) {
    EXPECT_FALSE(varied[i].params == plain.params && varied[i].trace == plain.trace)
        << "row " << i << " changes nothing";
    // Two rows that changed the same field to the same value would be equal.
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_FALSE(varied[i].params == varied[j].params && varied[i].trace == varied[j].trace)
          << "rows " << j << " and " << i;
  }
}

TEST(UnitKey, EveryLearnerParameterSeparatesDemons) {
  // td reads only alpha; a parameter it ignores still keeps demons apart, so
  // that no field's meaning to some learner has to be known here.
  for (const Variation& v : kLearnerVariations)
    EXPECT_EQ(UnitCount(TwoDemons([&](DemonSpec* d) { v.apply(&d->learner); })), 2u) << v.field;
}

TEST(UnitKey, EveryTraceOptionSeparatesDemons) {
  for (const Variation& v : kTraceVariations)
    EXPECT_EQ(UnitCount(TwoDemons([&](DemonSpec* d) { v.apply(&d->learner); })), 2u) << v.field;
}

TEST(UnitKey, EveryOtherPartOfTheKeySeparatesDemons) {
  const std::vector<std::pair<const char*, std::function<void(HordeSpec*)>>> parts = {
      {"feature set",
       [](HordeSpec* s) {
         s->feature_sets.push_back(s->feature_sets[0]);
         s->feature_sets.back().name = "tiles_again";
         s->demons[1].feature_set = 1;
       }},
      {"policy", [](HordeSpec* s) { s->demons[1].policy = 2; }},
      {"gamma", [](HordeSpec* s) { s->demons[1].gamma = Expression::constant(0.8); }},
      {"lambda", [](HordeSpec* s) { s->demons[1].lambda = Expression::constant(0.4); }},
      {"learner",
       [](HordeSpec* s) {
         s->demons[1].learner.algorithm = "gtd";
         s->demons[1].learner.params.alpha_h = 0.0;
       }},
      {"return mode",
       [](HordeSpec* s) { s->demons[1].returns = OffPolicyReturn::kImportanceSampled; }},
      {"return weight cap", [](HordeSpec* s) { s->demons[1].return_weight_cap = 2.0; }},
      {"stage",
       [](HordeSpec* s) {
         // The second demon's cumulant is the first demon's value.
         Expression e;
         e.kind = Expression::Kind::kDemon;
         e.index = 0;
         e.text = "first";
         s->demons[1].cumulant = e;
         ASSERT_TRUE(fill_dependencies(s).ok());
       }},
  };
  for (const auto& [part, vary] : parts) {
    HordeSpec s = TwoDemons();
    vary(&s);
    EXPECT_EQ(UnitCount(s), 2u) << part;
  }
}

TEST(UnitKey, AliasesAndConstantsCompareByValueFormulasByText) {
  HordeSpec alias = BaseSpec(2, 2);
  AddDemon(&alias, "first", "gtd", 0, 0.9, 0.5, 1, {.alpha = 0.05, .alpha_h = 0.01});
  AddDemon(&alias, "second", "tdc", 1, 0.9, 0.5, 1, {.alpha = 0.05, .alpha_h = 0.01});
  EXPECT_EQ(UnitCount(alias), 1u) << "the canonical name of an alias";
  EXPECT_EQ(UnitCount(TwoDemons([](DemonSpec* d) { d->gamma.text = "0.90"; })), 1u)
      << "a constant written otherwise";
  EXPECT_EQ(UnitCount(TwoDemons([](DemonSpec* d) {
              d->gamma = Expression::constant(0.9 + 1e-12);
              d->gamma.text = Expression::constant(0.9).text;
            })),
            2u)
      << "constants whose texts agree but whose values do not";
  const HordeSpec base = BaseSpec(2, 2);
  auto formulas = [&](const char* first, const char* second) {
    HordeSpec s = TwoDemons();
    s.demons[0].gamma = Formula(base, first, {0});
    s.demons[1].gamma = Formula(base, second, {0});
    return UnitCount(s);
  };
  EXPECT_EQ(formulas("0.9 * s0", "0.9 * s0"), 1u) << "the same formula";
  EXPECT_EQ(formulas("0.9 * s0", "s0 * 0.9"), 2u) << "formulas by text";
}

TEST(UnitKey, UnitsKeepTheOrderOfFirstAppearance) {
  HordeSpec s = BaseSpec(2, 2);
  AddDemon(&s, "a0", "td", 0, 0.9, 0.5, 1, {.alpha = 0.05});
  AddDemon(&s, "b0", "td", 0, 0.8, 0.5, 1, {.alpha = 0.05});
  AddDemon(&s, "a1", "td", 1, 0.9, 0.5, 1, {.alpha = 0.05});
  AddDemon(&s, "c0", "gtd", 0, 0.9, 0.5, 1, {.alpha = 0.05, .alpha_h = 0.01});
  AddDemon(&s, "b1", "td", 1, 0.8, 0.5, 1, {.alpha = 0.05});
  auto h = Horde::create(s);
  ASSERT_TRUE(h.ok()) << h.status().message();
  const std::vector<UnitInfo> units = h.value()->units();
  ASSERT_EQ(units.size(), 3u);
  EXPECT_EQ(units[0].demons, (std::vector<std::size_t>{0, 2}));
  EXPECT_EQ(units[1].demons, (std::vector<std::size_t>{1, 4}));
  EXPECT_EQ(units[2].demons, (std::vector<std::size_t>{3}));
}

}  // namespace
}  // namespace horde
