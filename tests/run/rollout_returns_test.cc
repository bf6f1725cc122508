// The returns a rollout sums (run/rollout_returns.h): by their definition,
// and a demon whose cumulant or continuation is not finite at some state
// loses its own return there, never its neighbours'.
#include "horde/run/rollout_returns.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "horde/questions/horde_file.h"

namespace horde {
namespace {

// A, B and Z share gamma 0.5; B's cumulant is infinite where a = 0; C's
// gamma is not finite where a < 0.5; Z ends at a > 2 with terminal 10.
constexpr const char* kHorde = R"toml(
[clock]
step = 0.1
[actions]
names = ["go"]
[[signal]]
name = "a"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "bias"
[[policy]]
name = "p"
action = "go"
[[demon]]
name = "A"
policy = "p"
features = "f"
cumulant = "a"
gamma = 0.5
learner = { algorithm = "td", alpha = 0.1 }
[[demon]]
name = "B"
policy = "p"
features = "f"
cumulant = "1 / a"
gamma = 0.5
learner = { algorithm = "td", alpha = 0.1 }
[[demon]]
name = "C"
policy = "p"
features = "f"
cumulant = "a"
gamma = "sqrt(a - 0.5)"
learner = { algorithm = "td", alpha = 0.1 }
[[demon]]
name = "Z"
policy = "p"
features = "f"
cumulant = 1
terminal = 10
gamma = "a > 2 ? 0 : 0.9"
learner = { algorithm = "td", alpha = 0.1 }
)toml";

TEST(PolicyReturns, OneDemonsNonFiniteQuantityEndsOnlyItsOwnReturn) {
  auto spec = parse_horde_file(kHorde, "r.toml");
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  std::vector<double> signals(1), values(4);
  auto made = PolicyReturns::create(spec.value(), {0, 1, 2}, signals, values);
  ASSERT_TRUE(made.ok()) << made.status().message();
  PolicyReturns r = std::move(made).value();
  r.start();
  // a = 1, 0, 1, 1, ...: A's return sums 0.5^(j-1) a_j until 0.5^j < 1e-3.
  double expected = 0.0, product = 1.0;
  int steps = 0;
  for (int j = 1; j <= 20 && r.open(); ++j) {
    signals[0] = j == 2 ? 0.0 : 1.0;
    if (product >= 1e-3) {
      expected += product * signals[0];
      product *= 0.5;
    }
    r.step(1e-3);
    steps = j;
  }
  EXPECT_EQ(steps, 10);  // 0.5^10 < 1e-3 <= 0.5^9
  EXPECT_TRUE(r.converged(0));
  EXPECT_EQ(r.length(0), 10u);
  EXPECT_DOUBLE_EQ(r.ret(0), expected);
  // B: infinite at the second state; its first term stays, it is not converged.
  EXPECT_FALSE(r.converged(1));
  EXPECT_EQ(r.length(1), 1u);
  EXPECT_DOUBLE_EQ(r.ret(1), 1.0);
  // C: gamma sqrt(-0.5) is not finite at the second state.
  EXPECT_FALSE(r.converged(2));
  EXPECT_EQ(r.length(2), 1u);
}

TEST(PolicyReturns, ATerminationClosesAReturnWithItsTerminalPseudoReward) {
  auto spec = parse_horde_file(kHorde, "r.toml");
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  std::vector<double> signals(1), values(4);
  PolicyReturns r = PolicyReturns::create(spec.value(), {3}, signals, values).value();
  r.start();
  // Z: C = 1 per step and Z = 10, gamma 0.9 until a > 2, where it is 0:
  // each state adds Gamma (C + (1 - gamma) Z), so
  // G = (1 + 0.1 * 10) + 0.9 (1 + 0.1 * 10) + 0.81 (1 + 1 * 10).
  for (double a : {1.0, 1.0, 3.0}) {
    signals[0] = a;
    r.step(1e-3);
  }
  EXPECT_FALSE(r.open());
  EXPECT_TRUE(r.converged(0));
  EXPECT_EQ(r.length(0), 3u);
  EXPECT_DOUBLE_EQ(r.ret(0), 2.0 + 0.9 * 2.0 + 0.81 * 11.0);
}

}  // namespace
}  // namespace horde
