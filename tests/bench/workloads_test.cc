// The benchmark hordes of `horde bench`: the specs are valid and have the
// counts they are built for (demons, features, active features, policies), the
// synthetic stream is deterministic for a seed, and small versions run through
// the engine with the same values on 1 and 2 threads and the same values as
// one learner object per demon.
#include "bench/workloads.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/features/feature_set.h"
#include "support/test_util.h"

namespace horde {
namespace {

FeatureSet feature_set(const HordeSpec& spec) {
  Result<FeatureSet> fs = FeatureSet::create(spec.feature_sets.at(0).config);
  EXPECT_TRUE(fs.ok()) << fs.status().message();
  return std::move(fs).value();
}

// The active count of every state along `steps` steps of the stream.
std::set<std::size_t> active_counts(const HordeSpec& spec, std::size_t steps) {
  FeatureSet fs = feature_set(spec);
  SparseVector x = fs.make_vector();
  SyntheticStream stream(spec, 7);
  const std::vector<double>& b = spec.policies[spec.behaviour].probabilities;
  std::set<std::size_t> counts;
  for (std::size_t t = 0; t < steps; ++t) {
    EXPECT_TRUE(fs.compute(stream.sensors(), &x));
    counts.insert(x.size());
    std::vector<FeatureIndex> idx(x.indices().begin(), x.indices().end());
    std::sort(idx.begin(), idx.end());
    EXPECT_TRUE(std::adjacent_find(idx.begin(), idx.end()) == idx.end());
    EXPECT_LT(idx.back(), fs.size());
    stream.act(b);
  }
  EXPECT_EQ(fs.diagnostics().merged_tiles, 0u);
  return counts;
}

TEST(NextingSpec, FullSizeHasTheStatedCounts) {
  const HordeSpec spec = nexting_spec();
  ASSERT_TRUE(validate(spec).ok()) << validate(spec).message();
  EXPECT_EQ(spec.demons.size(), 6000u);
  std::map<double, std::size_t> per_gamma;
  for (const DemonSpec& d : spec.demons) {
    EXPECT_EQ(d.learner.algorithm, "td");
    EXPECT_EQ(d.policy, spec.behaviour);  // on-policy
    EXPECT_EQ(d.lambda.value, 0.9);
    EXPECT_EQ(d.cumulant.kind, Expression::Kind::kSignal);
    ++per_gamma[d.gamma.value];
  }
  EXPECT_EQ(
      per_gamma,
      (std::map<double, std::size_t>{
          {0.0, 1000}, {0.8, 1000}, {0.9, 1000}, {0.95, 1000}, {0.975, 1000}, {0.9875, 1000}}));
  const FeatureSet fs = feature_set(spec);
  EXPECT_EQ(fs.size(), kNextingFeatures);
  EXPECT_EQ(fs.size(), 6065u);
  EXPECT_EQ(fs.max_active(), 457u);
  EXPECT_EQ(spec.sensor_signals().size(), 1000u);
}

TEST(NextingSpec, EveryStateHasExactly457ActiveFeatures) {
  EXPECT_EQ(active_counts(nexting_spec({.cumulants = 4}), 2000), (std::set<std::size_t>{457}));
}

TEST(NextingSpec, SmallVersionValidates) {
  const HordeSpec spec = nexting_spec({.cumulants = 3, .gammas = {0.0, 0.9}});
  ASSERT_TRUE(validate(spec).ok()) << validate(spec).message();
  EXPECT_EQ(spec.demons.size(), 6u);
  EXPECT_EQ(spec.sensor_signals().size(), kNextingCodedSensors);  // at least the coded ones
}

TEST(ScalingSpec, FullSizeHasTheStatedCounts) {
  const HordeSpec spec = scaling_spec();
  ASSERT_TRUE(validate(spec).ok()) << validate(spec).message();
  EXPECT_EQ(spec.demons.size(), 8000u);
  EXPECT_EQ(spec.actions.size(), 5u);
  ASSERT_EQ(spec.policies.size(), 301u);  // 300 targets + the behaviour
  EXPECT_EQ(spec.policies[spec.behaviour].probabilities, std::vector<double>(5, 0.2));
  // Demons with the same policy share gamma, lambda and learner: one trace.
  std::map<std::size_t, std::set<std::tuple<double, double, std::string>>> groups;
  std::map<std::size_t, std::size_t> per_policy;
  for (const DemonSpec& d : spec.demons) {
    EXPECT_EQ(d.learner.algorithm, "gtd");
    ASSERT_LT(d.policy, 300u);
    const std::vector<double>& pi = spec.policies[d.policy].probabilities;
    EXPECT_EQ(pi[d.policy % 5], 1.0);  // policy j always takes action j mod 5
    groups[d.policy].insert({d.gamma.value, d.lambda.value, d.learner.algorithm});
    ++per_policy[d.policy];
  }
  EXPECT_EQ(groups.size(), 300u);
  for (const auto& [p, g] : groups) EXPECT_EQ(g.size(), 1u) << "policy " << p;
  for (const auto& [p, n] : per_policy) {
    EXPECT_GE(n, 26u);
    EXPECT_LE(n, 27u);
  }
  const FeatureSet fs = feature_set(spec);
  EXPECT_EQ(fs.size(), 65536u);
  EXPECT_EQ(fs.max_active(), 500u);
}

TEST(ScalingSpec, EveryStateHasExactly500ActiveFeatures) {
  EXPECT_EQ(active_counts(scaling_spec({.demons = 10, .policies = 5}), 2000),
            (std::set<std::size_t>{500}));
}

TEST(SyntheticStream, IsDeterministicForASeed) {
  const HordeSpec spec = scaling_spec({.demons = 10, .policies = 5, .sensors = 20});
  SyntheticStream a(spec, 42), b(spec, 42), c(spec, 43);
  ASSERT_EQ(a.n_sensors(), 20u);
  const std::vector<double> probs(5, 0.2);
  bool differs = false;
  std::set<std::size_t> actions;
  for (int t = 0; t < 1000; ++t) {
    ASSERT_TRUE(std::equal(a.sensors().begin(), a.sensors().end(), b.sensors().begin()));
    differs = differs || !std::equal(a.sensors().begin(), a.sensors().end(), c.sensors().begin());
    for (double v : a.sensors()) {
      ASSERT_GE(v, 0.0);
      ASSERT_LE(v, 1.0);
    }
    const std::size_t x = a.act(probs);
    ASSERT_EQ(x, b.act(probs));
    c.act(probs);
    actions.insert(x);
  }
  EXPECT_TRUE(differs);
  EXPECT_EQ(actions.size(), 5u);  // uniform behaviour: every action occurs
}

TEST(SyntheticStream, NeverDrawsAnActionOfProbabilityZero) {
  SyntheticStream s(3, 3, 1);
  const std::vector<double> probs = {0.0, 1.0, 0.0};
  for (int t = 0; t < 1000; ++t) ASSERT_EQ(s.act(probs), 1u);
}

TEST(PerDemonLearners, RefusesADemonOutsideTheForm) {
  HordeSpec spec = nexting_spec({.cumulants = 2, .gammas = {0.9}});
  spec.demons[1].gamma.kind = Expression::Kind::kFormula;
  spec.demons[1].gamma.text = "0.5 + 0.4";
  Result<std::unique_ptr<PerDemonLearners>> r = PerDemonLearners::create(spec);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("t0_s1"), std::string::npos) << r.status().message();
}

// Runs `steps` steps of the stream through the engine.
std::vector<double> engine_values(const HordeSpec& spec, std::size_t threads, std::size_t steps,
                                  std::size_t* units = nullptr) {
  Result<std::unique_ptr<Horde>> made = Horde::create(spec, {.threads = threads});
  EXPECT_TRUE(made.ok()) << made.status().message();
  if (!made.ok()) return {};
  Horde& h = *made.value();
  if (units != nullptr) *units = h.units().size();
  SyntheticStream stream(spec, 3);
  std::vector<double> probs(spec.actions.size());
  for (std::size_t t = 0; t < steps; ++t) {
    h.observe(stream.sensors());
    h.behaviour(probs);
    const std::size_t a = stream.act(probs);
    h.act(a, probs[a]);
  }
  h.observe(stream.sensors());
  return {h.values().begin(), h.values().end()};
}

std::vector<double> per_demon_values(const HordeSpec& spec, std::size_t steps) {
  Result<std::unique_ptr<PerDemonLearners>> made = PerDemonLearners::create(spec);
  EXPECT_TRUE(made.ok()) << made.status().message();
  if (!made.ok()) return {};
  PerDemonLearners& p = *made.value();
  SyntheticStream stream(spec, 3);
  const std::vector<double>& probs = spec.policies[spec.behaviour].probabilities;
  for (std::size_t t = 0; t < steps; ++t) {
    p.observe(stream.sensors());
    const std::size_t a = stream.act(probs);
    p.act(a, probs[a]);
  }
  p.observe(stream.sensors());
  return {p.values().begin(), p.values().end()};
}

void expect_close(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k)
    ASSERT_NEAR(a[k], b[k], 1e-4 * (1.0 + std::fabs(b[k]))) << "demon " << k;
}

TEST(Workloads, SmallNextingRunsTheSameOnOneAndTwoThreads) {
  const HordeSpec spec = nexting_spec({.cumulants = 5});  // 30 demons
  std::size_t units = 0;
  const std::vector<double> one = engine_values(spec, 1, 100, &units);
  const std::vector<double> two = engine_values(spec, 2, 100);
  EXPECT_EQ(units, 6u);  // one per timescale
  ASSERT_EQ(one.size(), 30u);
  EXPECT_EQ(one, two);
  bool learned = false;
  for (double v : one) learned = learned || v != 0.0;
  EXPECT_TRUE(learned);
  expect_close(one, per_demon_values(spec, 100));
}

TEST(Workloads, SmallScalingRunsTheSameOnOneAndTwoThreads) {
  const HordeSpec spec =
      scaling_spec({.demons = 54, .policies = 2, .sensors = 30, .active = 50, .features = 4096});
  std::size_t units = 0;
  const std::vector<double> one = engine_values(spec, 1, 100, &units);
  const std::vector<double> two = engine_values(spec, 2, 100);
  EXPECT_EQ(units, 2u);  // one per policy
  ASSERT_EQ(one.size(), 54u);
  EXPECT_EQ(one, two);
  expect_close(one, per_demon_values(spec, 100));
}

// `horde bench --quick`: runs in seconds, prints every goal, exits 0 whether
// or not goals are met and writes the same figures as JSON.
TEST(BenchCommand, QuickRunReportsEveryGoal) {
  char path[] = "/tmp/horde_bench_test_XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  std::string out, err;
  const int rc = testing::RunCommand(
      testing::HordeBinary() + " bench --quick --json " + std::string(path), &out, &err);
  EXPECT_EQ(rc, 0) << err;
  EXPECT_NE(out.find("== goals =="), std::string::npos) << out;
  EXPECT_NE(out.find("SCALED DOWN"), std::string::npos) << out;
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  std::remove(path);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_TRUE(j["quick"].get<bool>());
  ASSERT_TRUE(j["goals"].is_array());
  EXPECT_EQ(j["goals"].size(), 14u);  // 7 per workload
  for (const auto& g : j["goals"]) {
    const std::string r = g["result"].get<std::string>();
    EXPECT_TRUE(r == "met" || r == "NOT met") << g.dump();
  }
  for (const char* w : {"nexting", "scaling"}) {
    const auto& wj = j["workloads"][w];
    // The same learners on the same stream: the same values.
    EXPECT_LE(wj["max_value_difference"].get<double>(),
              1e-4 * (1.0 + wj["max_abs_value"].get<double>()))
        << w;
    EXPECT_GT(wj["engine"]["steps_per_s"].get<double>(), 0.0) << w;
    EXPECT_GT(wj["engine"]["bytes_touched_per_step"].get<double>(), 0.0) << w;
  }
  EXPECT_EQ(j["workloads"]["nexting"]["features"].get<int>(), 6065);
  EXPECT_EQ(j["workloads"]["nexting"]["max_active"].get<int>(), 457);
}

TEST(BenchCommand, BadFlagsExitWithUsage) {
  for (const char* flags : {"--threads 0", "--workload nope", "--steps -1", "--quick --full-length",
                            "--constant-cost-steps 5", "--json /nonexistent-dir/x.json"}) {
    std::string out, err;
    EXPECT_EQ(testing::RunCommand(testing::HordeBinary() + " bench " + flags, &out, &err), 2)
        << flags;
    EXPECT_NE(err.find("horde bench"), std::string::npos) << flags << ": " << err;
  }
}

}  // namespace
}  // namespace horde
