// The run-time checks of every demon's question and every policy's weights
// (docs/horde.md, "Values at run time"), counted by hand on short streams, and
// the finite-weights check of a checkpoint whose checksums agree.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "engine/horde_test_util.h"
#include "horde/engine/horde.h"
#include "horde/state/checkpoint.h"

namespace horde {
namespace {

using testing::AddDemon;
using testing::BaseSpec;
using testing::Formula;

TEST(HordeChecks, ANonFiniteGammaCountsForEveryDemonOfItsUnit) {
  HordeSpec s = BaseSpec(1, 2);
  AddDemon(&s, "a", "td", 0, 0.5, 0.0, 0, {.alpha = 0.1});
  s.demons[0].gamma = Formula(s, "log(s0 - 0.5)", {0});  // NaN below 0.5, -inf at 0.5
  AddDemon(&s, "b", "td", 0, 0.5, 0.0, 0, {.alpha = 0.1});
  s.demons[1].gamma = s.demons[0].gamma;
  auto made = Horde::create(s);
  ASSERT_TRUE(made.ok()) << made.status().message();
  Horde& h = *made.value();
  ASSERT_EQ(h.units().size(), 1u);
  // log(0.1) < 0: clamped; log(0.5) < 0: clamped; 0.2, 0.5 (-inf), 0.4: not finite.
  for (double x : {0.6, 0.2, 1.0, 0.5, 0.4}) {
    h.observe(std::vector<double>{x});
    h.act(0, 0.5);
  }
  for (std::size_t k : {0u, 1u}) {
    EXPECT_EQ(h.checks(k).nonfinite_gamma, 3u) << k;
    EXPECT_EQ(h.checks(k).clamped_gamma, 2u) << k;
    EXPECT_EQ(h.checks(k).valid_steps, 2u) << k;
  }
  EXPECT_EQ(h.counters().nonfinite_gamma, 6u);  // demon-steps: 3 states x 2 demons
}

// A formula policy with weights (s0 - 99990, 1) as behaviour: negative at
// every state, so it is the uniform policy there and every state is counted;
// weights (0 * s0, 0) are all zero; (sqrt(s0 - 2), 1) are not finite.
TEST(HordeChecks, UnusablePolicyWeightsAreUniformAndCounted) {
  HordeSpec s = BaseSpec(1, 2);
  for (const auto& [name, w0] : std::vector<std::pair<std::string, std::string>>{
           {"negative", "s0 - 99990"}, {"zero", "0 * s0"}, {"nan", "sqrt(s0 - 2)"}}) {
    PolicySpec p;
    p.name = name;
    p.kind = PolicySpec::Kind::kFormula;
    p.weights = {Formula(s, w0, {0}),
                 name == "zero" ? Expression::constant(0.0) : Expression::constant(1.0)};
    s.policies.push_back(p);
  }
  PolicySpec good;
  good.name = "good";
  good.kind = PolicySpec::Kind::kFormula;
  good.weights = {Formula(s, "s0", {0}), Expression::constant(1.0)};
  s.policies.push_back(good);
  const std::size_t first = s.policies.size() - 4;
  s.behaviour = first;
  AddDemon(&s, "d", "td", 0, 0.5, 0.0, 0, {.alpha = 0.1});
  auto made = Horde::create(s);
  ASSERT_TRUE(made.ok()) << made.status().message();
  Horde& h = *made.value();
  std::vector<double> probs(2);
  for (double x : {0.2, 0.9, 0.5}) {
    h.observe(std::vector<double>{x});
    ASSERT_TRUE(h.behaviour(probs));
    EXPECT_EQ(probs[0], 0.5);
    EXPECT_EQ(probs[1], 0.5);
    h.act(0, 0.5);
  }
  h.policy(first + 3, probs);
  EXPECT_DOUBLE_EQ(probs[0], 0.5 / 1.5);
  const PolicyChecks& neg = h.policy_checks(first);
  EXPECT_EQ(neg.states, 3u);
  EXPECT_EQ(neg.negative, 3u);
  EXPECT_EQ(neg.invalid(), 3u);
  EXPECT_EQ(h.policy_checks(first + 1).all_zero, 3u);
  EXPECT_EQ(h.policy_checks(first + 2).nonfinite, 3u);
  EXPECT_EQ(h.policy_checks(first + 3).invalid(), 0u);
  EXPECT_EQ(h.policy_checks(0).states, 0u);  // fixed: nothing to check
  EXPECT_EQ(h.counters().invalid_policy, 9u);
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (name + "-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "-" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name()))
      .string();
}

TEST(HordeChecks, ChecksSurviveACheckpoint) {
  HordeSpec s = BaseSpec(1, 2);
  AddDemon(&s, "root", "td", 0, 0.5, 0.5, 0, {.alpha = 0.1});
  s.demons[0].cumulant = Formula(s, "sqrt(s0 - 0.5)", {0});
  auto a = Horde::create(s).value();
  for (double x : {0.6, 0.3, 0.7}) {
    a->observe(std::vector<double>{x});
    a->act(0, 0.5);
  }
  const std::string path = TempPath("checks.ckpt");
  ASSERT_TRUE(a->save(path).ok());
  auto b = Horde::create(s).value();
  ASSERT_TRUE(b->restore(path).ok());
  EXPECT_EQ(b->checks(0).states, 3u);
  EXPECT_EQ(b->checks(0).nonfinite_cumulant, 1u);
  EXPECT_EQ(b->counters().nonfinite_cumulant, 1u);
  std::filesystem::remove(path);
}

// Rewrites every section of a checkpoint, with entry `index` of f32 or f64
// section `name` replaced by `value`: new checksums over a forged value.
void Forge(const std::string& from, const std::string& to, const std::string& name,
           std::size_t index, double value) {
  const Checkpoint c = Checkpoint::read(from).value();
  CheckpointWriter w;
  std::vector<std::vector<double>> f64;
  std::vector<std::vector<float>> f32;
  f64.reserve(c.size());
  f32.reserve(c.size());
  for (const std::string& n : c.names()) {
    switch (*c.type(n)) {
      case SectionType::kFloat64: {
        auto v = c.f64(n).value();
        f64.emplace_back(v.begin(), v.end());
        if (n == name) f64.back().at(index) = value;
        w.add_f64(n, f64.back());
        break;
      }
      case SectionType::kFloat32: {
        auto v = c.f32(n).value();
        f32.emplace_back(v.begin(), v.end());
        if (n == name) f32.back().at(index) = static_cast<float>(value);
        w.add_f32(n, f32.back());
        break;
      }
      case SectionType::kInt64:
        w.add_i64(n, c.i64(n).value());
        break;
      case SectionType::kUint32:
        w.add_u32(n, c.u32(n).value());
        break;
      case SectionType::kBytes:
        w.add_bytes(n, c.bytes(n).value());
        break;
      case SectionType::kString:
        w.add_string(n, c.string(n).value());
        break;
    }
  }
  ASSERT_TRUE(w.write_atomically(to).ok());
}

TEST(HordeChecks, ACheckpointWithANaNWeightIsRefusedWithItsSection) {
  HordeSpec s = BaseSpec(1, 2);
  AddDemon(&s, "d", "gtd", 0, 0.5, 0.5, 1, {.alpha = 0.1, .alpha_h = 0.05});
  auto a = Horde::create(s).value();
  testing::RandomStream stream(1, 2, 7);
  for (int t = 0; t < 50; ++t) {
    a->observe(stream.next());
    a->act(stream.action(), stream.b());
  }
  const std::string good = TempPath("good.ckpt"), bad = TempPath("bad.ckpt");
  ASSERT_TRUE(a->save(good).ok());
  const Checkpoint c = Checkpoint::read(good).value();
  std::vector<std::string> learner;
  for (const std::string& n : c.names())
    if (n.find("/learner/") != std::string::npos &&
        (c.type(n) == SectionType::kFloat32 || c.type(n) == SectionType::kFloat64))
      learner.push_back(n);
  ASSERT_FALSE(learner.empty());
  for (const std::string& name : learner) {
    const std::size_t size = c.type(name) == SectionType::kFloat32 ? c.f32(name).value().size()
                                                                   : c.f64(name).value().size();
    if (size == 0) continue;
    for (double v :
         {std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::infinity()}) {
      Forge(good, bad, name, size - 1, v);
      auto b = Horde::create(s).value();
      const Status st = b->restore(bad);
      ASSERT_FALSE(st.ok()) << name;
      EXPECT_NE(st.message().find(bad), std::string::npos) << st.message();
      EXPECT_NE(st.message().find("section \"" + name + "\""), std::string::npos) << st.message();
      EXPECT_EQ(b->counters().observations, 0u);  // unchanged
    }
  }
  // The forger itself changes nothing else: an unforged copy loads.
  Forge(good, bad, learner[0], 0,
        c.type(learner[0]) == SectionType::kFloat32
            ? static_cast<double>(c.f32(learner[0]).value()[0])
            : c.f64(learner[0]).value()[0]);
  auto b = Horde::create(s).value();
  EXPECT_TRUE(b->restore(bad).ok());
  std::filesystem::remove(good);
  std::filesystem::remove(bad);
}

}  // namespace
}  // namespace horde
