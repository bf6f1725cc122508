// The engine's per-unit counters (docs/horde.md, "Robustness"), summed into
// HordeCounters and per demon (Horde::checks), on a short stream whose counts
// are worked out by hand.
#include <gtest/gtest.h>

#include <vector>

#include "engine/horde_test_util.h"
#include "horde/engine/horde.h"

namespace horde {
namespace {

using testing::AddDemon;
using testing::BaseSpec;
using testing::Formula;

// One sensor s0 and three demons in two units:
//  - "clamped": gamma = 2 s0, above 1 (clamped) where s0 > 0.5, and
//    lambda = s0 - 0.25, below 0 (clamped) where s0 < 0.25;
//  - "root": cumulant sqrt(s0 - 0.5), NaN where s0 < 0.5, and "plain", which
//    shares root's unit (all but the cumulant equal): the unit does not learn
//    a step where any of its cumulants is not finite, counted once.
HordeSpec HandMadeSpec() {
  HordeSpec s = BaseSpec(1, 2);
  AddDemon(&s, "clamped", "td", 0, 0.0, 0.0, 0, {.alpha = 0.1});
  s.demons[0].gamma = Formula(s, "2 * s0", {0});
  s.demons[0].lambda = Formula(s, "s0 - 0.25", {0});
  AddDemon(&s, "root", "td", 0, 0.5, 0.5, 0, {.alpha = 0.1});
  s.demons[1].cumulant = Formula(s, "sqrt(s0 - 0.5)", {0});
  AddDemon(&s, "plain", "td", 0, 0.5, 0.5, 0, {.alpha = 0.1});
  return s;
}

TEST(HordeCounters, ClampedAndNonFiniteStepsOfAHandMadeStream) {
  auto made = Horde::create(HandMadeSpec());
  ASSERT_TRUE(made.ok()) << made.status().message();
  Horde& h = *made.value();
  ASSERT_EQ(h.units().size(), 2u);

  //  t   s0   clamps (gamma, lambda)   root's unit
  //  0   0.6  gamma                    finite (first state: nothing to learn)
  //  1   0.3  -                        NaN: S_0 -> S_1 not learned (1)
  //  2   0.2  lambda                   NaN, but S_1 starts no transition
  //  3   0.7  gamma                    finite, S_2 starts none either
  //  4   0.4  -                        NaN: S_3 -> S_4 not learned (2)
  //  5   0.9  gamma                    finite
  //  6   0.8  gamma                    finite: S_5 -> S_6 learned
  //  7   0.1  lambda                   NaN: S_6 -> S_7 not learned (3)
  const std::vector<double> stream = {0.6, 0.3, 0.2, 0.7, 0.4, 0.9, 0.8, 0.1};
  for (double x : stream) {
    h.observe(std::vector<double>{x});
    h.act(0, 0.5);
  }
  const HordeCounters& c = h.counters();
  EXPECT_EQ(c.observations, 8u);
  EXPECT_EQ(c.clamped, 6u);
  EXPECT_EQ(c.nonfinite, 3u);
  // Of root's unit only S_5 -> S_6 was learned, with a trace restarted at
  // S_5: plain's w = alpha C(S_6) x(S_5), 0.1 * 0.8 on the 4 tiles and the
  // bias of S_5, all else 0.
  std::size_t active = 0;
  for (double wi : h.weights(2)) {
    if (wi == 0.0) continue;
    EXPECT_FLOAT_EQ(wi, 0.1 * 0.8);
    ++active;
  }
  EXPECT_EQ(active, 5u);
}

// The same stream, counted per demon.
//  "clamped": gamma = 2 s0 (clamped where s0 > 0.5: 0.6, 0.7, 0.9, 0.8),
//             lambda = s0 - 0.25 (clamped where s0 < 0.25: 0.2, 0.1);
//  "root":    cumulant sqrt(s0 - 0.5), NaN where s0 < 0.5 (0.3, 0.2, 0.4, 0.1);
//  "plain":   root's unit, its own cumulant always finite.
TEST(HordeChecks, EachDemonCountsItsOwnQuantitiesAndItsUnitsValidSteps) {
  auto made = Horde::create(HandMadeSpec());
  ASSERT_TRUE(made.ok()) << made.status().message();
  Horde& h = *made.value();
  for (double x : {0.6, 0.3, 0.2, 0.7, 0.4, 0.9, 0.8, 0.1}) {
    h.observe(std::vector<double>{x});
    h.act(0, 0.5);
  }
  const DemonChecks c = h.checks(0), r = h.checks(1), p = h.checks(2);
  EXPECT_EQ(c.states, 8u);
  EXPECT_EQ(c.valid_steps, 8u);
  EXPECT_EQ(c.clamped_gamma, 4u);
  EXPECT_EQ(c.clamped_lambda, 2u);
  EXPECT_EQ(c.nonfinite_cumulant + c.nonfinite_terminal + c.nonfinite_gamma + c.nonfinite_lambda,
            0u);
  EXPECT_EQ(r.states, 8u);
  EXPECT_EQ(r.valid_steps, 4u);
  EXPECT_EQ(r.nonfinite_cumulant, 4u);
  EXPECT_EQ(r.clamped_gamma + r.clamped_lambda, 0u);
  EXPECT_EQ(p.valid_steps, 4u);  // the unit's: root's NaN stops plain too
  EXPECT_EQ(p.nonfinite_cumulant, 0u);
  const HordeCounters& t = h.counters();
  EXPECT_EQ(t.nonfinite_cumulant, 4u);
  EXPECT_EQ(t.clamped_gamma, 4u);
  EXPECT_EQ(t.clamped_lambda, 2u);
  EXPECT_EQ(t.clamped, 6u);  // the sum over the units, as before
}

}  // namespace
}  // namespace horde
