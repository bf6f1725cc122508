// The probe (engine/probe.h): at the horde's own state it gives the horde's
// values and policies to the bit; at a state the horde did not reach it
// gives what the horde would compute there with its weights unchanged; and
// it never changes the horde, whatever tiles it sees.
#include "horde/engine/probe.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "horde/features/feature_set.h"
#include "horde/questions/horde_file.h"

namespace horde {
namespace {

// A held and a skipping sensor, a formula behaviour, on- and off-policy
// state values, a GQ demon, a control demon and a greedy policy of it, and a
// demon whose cumulant reads another demon (a later stage).
constexpr const char* kProbeHorde = R"(
[clock]
step = 0.1
[actions]
names = ["left", "right", "stay"]
[engine]
precision = "double"
[[signal]]
name = "a"
[[signal]]
name = "c"
missing = "hold"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "a", min = 0, max = 1, tiles = 6 }, { signal = "c", min = 0, max = 1, tiles = 6 }]
  tilings = 4
  memory = 64
  [[feature_set.component]]
  type = "bias"
[[policy]]
name = "lean"
weights = { left = "1 + a", right = "2 - c", stay = 0.5 }
[[policy]]
name = "go_left"
action = "left"
[[policy]]
name = "best"
greedy = "ctl"
[behaviour]
policy = "lean"
[[demon]]
name = "td_a"
policy = "lean"
features = "f"
cumulant = "a"
gamma = 0.9
lambda = 0.8
learner = { algorithm = "td", alpha = 0.05 }
[[demon]]
name = "gtd_c"
policy = "go_left"
features = "f"
cumulant = "c"
gamma = 0.8
lambda = 0.5
learner = { algorithm = "gtd", alpha = 0.05, alpha_h = 0.005 }
[[demon]]
name = "gq_a"
policy = "best"
features = "f"
values = "action"
cumulant = "a"
gamma = 0.7
lambda = 0.3
learner = { algorithm = "gq", alpha = 0.05, alpha_h = 0.005 }
[[demon]]
name = "echo"
policy = "lean"
features = "f"
cumulant = "2 * td_a"
gamma = 0.5
lambda = 0.5
learner = { algorithm = "td", alpha = 0.05 }
[[control]]
name = "ctl"
features = "f"
cumulant = "c"
gamma = 0.9
lambda = 0.4
learner = { algorithm = "greedy-gq", alpha = 0.05, alpha_h = 0.005 }
)";

std::unique_ptr<Horde> Make() {
  auto spec = parse_horde_file(kProbeHorde, "probe.toml");
  EXPECT_TRUE(spec.ok()) << spec.status().message();
  auto h = Horde::create(spec.value());
  EXPECT_TRUE(h.ok()) << h.status().message();
  return std::move(h).value();
}

struct Row {
  double a, c;
  std::size_t action;
};

// A random walk of readings; every 7th `c` missing (held).
std::vector<Row> Walk(std::size_t n, unsigned seed, double lo = 0.0, double hi = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<Row> out;
  for (std::size_t t = 0; t < n; ++t)
    out.push_back({u(rng), t % 7 == 3 ? std::nan("") : u(rng), t % 3});
  return out;
}

void Feed(Horde& h, const std::vector<Row>& rows) {
  for (const Row& r : rows) {
    const double obs[2] = {r.a, r.c};
    h.observe(obs);
    h.act(r.action, 1.0 / 3);
  }
}

std::string Checkpoint(const Horde& h, const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name;
  EXPECT_TRUE(h.save(path).ok());
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  std::remove(path.c_str());
  return s.str();
}

bool Same(std::span<const double> x, std::span<const double> y) {
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
}

TEST(HordeProbe, AtTheHordesOwnStateItGivesTheHordesValuesAndPolicies) {
  auto h = Make();
  Feed(*h, Walk(300, 1));
  auto probe = HordeProbe::create(*h).value();
  probe->reset(*h);
  EXPECT_TRUE(Same(probe->values(), h->values()));
  std::vector<double> p(3), q(3);
  for (std::size_t k = 0; k < h->spec().policies.size(); ++k) {
    probe->policy(k, p);
    h->policy(k, q);
    EXPECT_TRUE(Same(p, q)) << h->spec().policies[k].name;
  }
  const std::size_t ctl = h->spec().find_demon("ctl");
  const auto qv = probe->action_values(ctl);
  ASSERT_EQ(qv.size(), 3u);
  EXPECT_EQ(h->values()[ctl], *std::max_element(qv.begin(), qv.end()));
  EXPECT_TRUE(probe->action_values(h->spec().find_demon("td_a")).empty());
}

TEST(HordeProbe, AtANewStateItGivesWhatTheHordeComputesThereWithoutLearning) {
  const std::vector<Row> rows = Walk(200, 2);
  auto h = Make();
  Feed(*h, std::vector<Row>(rows.begin(), rows.end() - 1));
  const double last[2] = {rows.back().a, rows.back().c};
  h->observe(last);  // S_t, no action yet: as the runner's state hook sees it
  auto probe = HordeProbe::create(*h).value();
  probe->reset(*h);
  const double next[2] = {0.37, 0.81};
  ASSERT_TRUE(probe->observe(next, kNoAction));
  // A twin with h's learning state observes the same next state: with no
  // action recorded it learns nothing, so its values there come from the
  // weights the probe used.
  auto twin = Make();
  const std::string path = ::testing::TempDir() + "/probe_h.ckpt";
  ASSERT_TRUE(h->save(path).ok());
  ASSERT_TRUE(twin->restore(path).ok());
  std::remove(path.c_str());
  twin->observe(next);
  EXPECT_EQ(twin->counters().updates, h->counters().updates);
  EXPECT_TRUE(Same(probe->values(), twin->values()));
  std::vector<double> p(3), q(3);
  for (std::size_t k = 0; k < h->spec().policies.size(); ++k) {
    probe->policy(k, p);
    twin->policy(k, q);
    EXPECT_TRUE(Same(p, q)) << h->spec().policies[k].name;
  }
}

TEST(HordeProbe, NeverChangesTheHorde) {
  auto h = Make();
  Feed(*h, Walk(100, 3, 0.0, 0.5));  // half the tiles unseen
  const std::string before = Checkpoint(*h, "before.ckpt");
  auto probe = HordeProbe::create(*h).value();
  probe->reset(*h);
  for (const Row& r : Walk(200, 4, 0.0, 1.0)) {
    const double obs[2] = {r.a, r.c};
    probe->observe(obs, static_cast<int>(r.action));
  }
  const double missing[2] = {std::nan(""), 0.5};
  EXPECT_FALSE(probe->observe(missing, kNoAction));  // `a` skips: the state is unusable
  EXPECT_EQ(before, Checkpoint(*h, "after.ckpt"));
}

}  // namespace
}  // namespace horde
