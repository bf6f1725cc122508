// Limits before allocation (docs/robustness.md, "Resources: memory and
// horizons"): the online-return horizon of a constant gamma close to 1 is
// capped at [engine] return_horizon, and a horde whose learning state would
// exceed the memory limit is refused by create(), naming the demon, before
// anything is allocated.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "engine/horde_test_util.h"
#include "horde/engine/horde.h"

namespace horde {
namespace {

using testing::AddDemon;
using testing::BaseSpec;
using testing::Formula;

// y, a, b, w: four doubles per open return and demon (online_return.cc).
constexpr std::size_t kSlotBytes = 4 * sizeof(double);

TEST(HordeMemory, AGammaCloseToOneHasItsHorizonCappedAtReturnHorizon) {
  HordeSpec s = BaseSpec(1, 2);
  // log(1e-3) / log(1 - 1e-8) = 6.9e8 steps: 22 GiB of returns uncapped.
  AddDemon(&s, "long", "td", 0, 1.0 - 1e-8, 0.0, 0, {.alpha = 0.1});
  auto made = Horde::create(s);
  ASSERT_TRUE(made.ok()) << made.status().message();
  const std::size_t bytes = made.value()->units()[0].return_bytes;
  EXPECT_GE(bytes, s.engine.return_horizon * kSlotBytes);
  EXPECT_LE(bytes, s.engine.return_horizon * kSlotBytes + 1024);
  // A gamma whose horizon is below the cap keeps its own: 0.5^11 < 1e-3.
  HordeSpec t = BaseSpec(1, 2);
  AddDemon(&t, "short", "td", 0, 0.5, 0.0, 0, {.alpha = 0.1});
  EXPECT_LE(Horde::create(t).value()->units()[0].return_bytes, 12 * kSlotBytes + 1024);
}

TEST(HordeMemory, AReturnLongerThanTheCapIsCountedAsDropped) {
  HordeSpec s = BaseSpec(1, 2);
  s.engine.return_horizon = 50;
  AddDemon(&s, "long", "td", 0, 0.9999, 0.0, 0, {.alpha = 0.1});
  auto h = Horde::create(s).value();
  testing::RandomStream stream(1, 2, 3);
  for (int t = 0; t < 200; ++t) {
    h->observe(stream.next());
    h->act(stream.action(), stream.b());
  }
  const ReturnStats& r = h->return_stats(0);
  EXPECT_EQ(r.count, 0u);  // 0.9999^50 is far above 1e-3: none closed
  EXPECT_GT(r.dropped, 0u);
}

TEST(HordeMemory, AHordeAboveTheLimitIsRefusedNamingTheDemon) {
  HordeSpec s = BaseSpec(1, 2);
  s.engine.return_horizon = std::size_t{1} << 40;  // 32 TiB of returns for one demon
  AddDemon(&s, "small", "td", 0, 0.5, 0.0, 0, {.alpha = 0.1});
  AddDemon(&s, "huge", "td", 0, 0.5, 0.0, 0, {.alpha = 0.1});
  s.demons[1].gamma = Formula(s, "s0 / 2", {0});
  s.demons[1].where = {.file = "h.toml", .line = 7, .column = 1};
  auto made = Horde::create(s);  // the memory available now: far less than 32 TiB
  ASSERT_FALSE(made.ok());
  const std::string m = made.status().message();
  EXPECT_NE(m.find("h.toml:7:1: demon \"huge\""), std::string::npos) << m;
  EXPECT_NE(m.find("32768.00 GiB"), std::string::npos) << m;
  EXPECT_NE(m.find("online returns over 1099511627776 steps"), std::string::npos) << m;
  EXPECT_NE(m.find("MemAvailable"), std::string::npos) << m;

  // An explicit limit: the same horde with a horizon of 10000 needs about
  // 2 x 320 KB (the second demon's) + weights; refused under 100 KB, built under 1 GB.
  s.engine.return_horizon = 10000;
  s.demons[0].gamma = Expression::constant(0.9999);  // horizon 69075, capped at 10000
  auto refused = Horde::create(s, {.memory_limit = 100 * 1024});
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("more than the limit of 100.0 KiB"), std::string::npos)
      << refused.status().message();
  auto built = Horde::create(s, {.memory_limit = std::size_t{1} << 30});
  ASSERT_TRUE(built.ok()) << built.status().message();
  EXPECT_LE(built.value()->memory_bytes(), std::size_t{1} << 20);
}

}  // namespace
}  // namespace horde
