// The state of OnlineReturns: saved mid-stream to a checkpoint file and
// restored into a fresh object, it closes the same returns with the same
// values and keeps the same statistics as the object saved, in every
// off-policy mode; a bad checkpoint fails naming its section. abandon_open()
// gives up every open return (counted as dropped) so that none closes across
// a gap in the stream.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "horde/engine/online_return.h"
#include "horde/state/checkpoint.h"
#include "horde/state/state_visitor.h"

namespace horde {
namespace {

using ::testing::HasSubstr;

constexpr std::size_t kDemons = 3;

std::string TempPath(const std::string& tag) {
  return ::testing::TempDir() + "online_return_state_" + tag + ".ckpt";
}

class Collect final : public ReturnSink {
 public:
  void on_return(const CompletedReturn& r) override { all.push_back(r); }
  std::vector<CompletedReturn> all;
};

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void ExpectSameReturns(const std::vector<CompletedReturn>& a,
                       const std::vector<CompletedReturn>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t j = 0; j < a.size(); ++j) {
    EXPECT_EQ(a[j].demon, b[j].demon) << j;
    EXPECT_EQ(a[j].t, b[j].t) << j;
    EXPECT_EQ(a[j].closed_at, b[j].closed_at) << j;
    EXPECT_TRUE(SameBits(a[j].prediction, b[j].prediction)) << j;
    EXPECT_TRUE(SameBits(a[j].ret, b[j].ret)) << j;
    EXPECT_TRUE(SameBits(a[j].weight, b[j].weight)) << j;
  }
}

void ExpectSameStats(const ReturnStats& a, const ReturnStats& b) {
  EXPECT_EQ(a.count, b.count);
  EXPECT_TRUE(SameBits(a.mean_return, b.mean_return));
  EXPECT_TRUE(SameBits(a.mean_prediction, b.mean_prediction));
  EXPECT_TRUE(SameBits(a.mean_error, b.mean_error));
  EXPECT_TRUE(SameBits(a.mse, b.mse));
  EXPECT_EQ(a.excluded, b.excluded);
  EXPECT_EQ(a.clipped, b.clipped);
  EXPECT_EQ(a.dropped, b.dropped);
  EXPECT_EQ(a.nonfinite, b.nonfinite);
}

// A random stream: per-demon gamma with terminations and stretches of
// gamma 1 (so that some returns reach the horizon and are dropped), random
// cumulants, terminal rewards, predictions and ratios (some 0).
class RandomStream {
 public:
  explicit RandomStream(unsigned seed) : rng_(seed) {}
  OnlineReturnStep next() {
    for (std::size_t k = 0; k < kDemons; ++k) {
      y_[k] = U(-1, 3);
      c_[k] = U(-0.5, 1.5);
      z_[k] = U(-1, 3);
      const double r = U(0, 1);
      g_[k] = r < 0.05 ? 0.0 : r < 0.25 ? 1.0 : U(0.5, 0.95);
      const double q = U(0, 1);
      rho_[k] = q < 0.15 ? 0.0 : U(0.2, 2.5);
    }
    return {.prediction = y_, .cumulant = c_, .terminal = z_, .gamma_tp1 = g_, .rho_t = rho_};
  }

 private:
  double U(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  std::mt19937 rng_;
  std::vector<double> y_ = std::vector<double>(kDemons), c_ = y_, z_ = y_, g_ = y_, rho_ = y_;
};

OnlineReturnSpec Spec(OffPolicyReturn mode, bool action_values) {
  return {.n_demons = kDemons,
          .horizon = 12,
          .epsilon = 1e-2,
          .off_policy = mode,
          .weight_cap = 1.5,
          .action_values = action_values};
}

Checkpoint Save(OnlineReturns& r, const std::string& tag) {
  CheckpointWriter writer;
  StateSaver saver("ret/", &writer);
  r.visit_state(saver);
  EXPECT_TRUE(writer.write_atomically(TempPath(tag)).ok());
  Result<Checkpoint> c = Checkpoint::read(TempPath(tag));
  EXPECT_TRUE(c.ok()) << c.status().message();
  return std::move(c).value();
}

struct Mode {
  OffPolicyReturn off_policy;
  bool action_values;
};

class OnlineReturnStateTest : public ::testing::TestWithParam<Mode> {};

TEST_P(OnlineReturnStateTest, RestoredMidStreamContinuesWithIdenticalReturnsAndStats) {
  const OnlineReturnSpec spec = Spec(GetParam().off_policy, GetParam().action_values);
  for (std::size_t before : {0u, 1u, 7u, 200u}) {
    OnlineReturns a(spec);
    RandomStream stream(static_cast<unsigned>(before) + 1);
    Collect sink_before;
    for (std::size_t t = 0; t < before; ++t) a.step(stream.next(), &sink_before);

    const std::string tag = "mode" + std::to_string(static_cast<int>(GetParam().off_policy)) +
                            (GetParam().action_values ? "q" : "v") + std::to_string(before);
    const Checkpoint c = Save(a, tag);
    OnlineReturns b(spec);
    StateLoader loader("ret/", c);
    b.visit_state(loader);
    ASSERT_TRUE(loader.status().ok()) << loader.status().message();
    EXPECT_EQ(b.t(), a.t());
    EXPECT_EQ(b.work(), a.work());
    for (std::size_t k = 0; k < kDemons; ++k) {
      EXPECT_EQ(b.open(k), a.open(k));
      ExpectSameStats(a.stats(k), b.stats(k));
      EXPECT_EQ(b.summary(k), a.summary(k));
    }

    Collect sink_a, sink_b;
    for (std::size_t t = 0; t < 300; ++t) {
      const OnlineReturnStep s = stream.next();
      a.step(s, &sink_a);
      b.step(s, &sink_b);
    }
    EXPECT_FALSE(sink_a.all.empty());
    ExpectSameReturns(sink_a.all, sink_b.all);
    EXPECT_EQ(b.t(), a.t());
    EXPECT_EQ(b.work(), a.work());
    for (std::size_t k = 0; k < kDemons; ++k) {
      EXPECT_EQ(b.open(k), a.open(k));
      ExpectSameStats(a.stats(k), b.stats(k));
    }
    // The stream reaches the horizon, and (off-policy) excludes or clips.
    EXPECT_GT(a.stats(0).dropped, 0u);
    if (GetParam().off_policy == OffPolicyReturn::kMatchedOnly) {
      EXPECT_GT(a.stats(0).excluded, 0u);
    }
    if (GetParam().off_policy == OffPolicyReturn::kImportanceSampled) {
      EXPECT_GT(a.stats(0).clipped, 0u);
    }
  }
}

std::string ModeName(const ::testing::TestParamInfo<Mode>& info) {
  const char* const names[] = {"OnPolicy", "MatchedOnly", "ImportanceSampled"};
  return std::string(names[static_cast<int>(info.param.off_policy)]) +
         (info.param.action_values ? "ActionValues" : "StateValues");
}

INSTANTIATE_TEST_SUITE_P(AllModes, OnlineReturnStateTest,
                         ::testing::Values(Mode{OffPolicyReturn::kOnPolicy, false},
                                           Mode{OffPolicyReturn::kMatchedOnly, false},
                                           Mode{OffPolicyReturn::kMatchedOnly, true},
                                           Mode{OffPolicyReturn::kImportanceSampled, false},
                                           Mode{OffPolicyReturn::kImportanceSampled, true}),
                         ModeName);

// Without its state (a fresh object fed the rest of the stream) the returns
// differ: the test above would catch state that was not restored.
TEST(OnlineReturnStateHarnessTest, AFreshObjectDiffers) {
  const OnlineReturnSpec spec = Spec(OffPolicyReturn::kImportanceSampled, false);
  OnlineReturns a(spec), fresh(spec);
  RandomStream stream(9);
  for (int t = 0; t < 50; ++t) a.step(stream.next());
  Collect sink_a, sink_fresh;
  for (int t = 0; t < 50; ++t) {
    const OnlineReturnStep s = stream.next();
    a.step(s, &sink_a);
    fresh.step(s, &sink_fresh);
  }
  EXPECT_NE(sink_a.all.size() > 0 ? sink_a.all.front().t : 0,
            sink_fresh.all.size() > 0 ? sink_fresh.all.front().t : 0);
  EXPECT_NE(a.stats(0).count, fresh.stats(0).count);
}

TEST(OnlineReturnStateErrorsTest, MissingOrWrongSizedSectionsFailNamingThem) {
  const OnlineReturnSpec spec = Spec(OffPolicyReturn::kOnPolicy, false);
  OnlineReturns a(spec);
  RandomStream stream(2);
  for (int t = 0; t < 20; ++t) a.step(stream.next());
  const Checkpoint c = Save(a, "errors");

  // Another horizon: the rings have another size.
  OnlineReturnSpec longer = spec;
  longer.horizon = 13;
  OnlineReturns b(longer);
  StateLoader loader("ret/", c);
  b.visit_state(loader);
  ASSERT_FALSE(loader.status().ok());
  EXPECT_THAT(loader.status().message(), HasSubstr("'ret/y'"));
  EXPECT_THAT(loader.status().message(), HasSubstr("expected 39"));

  // Another number of demons: the statistics too.
  OnlineReturnSpec more = spec;
  more.n_demons = 4;
  OnlineReturns d(more);
  StateLoader more_loader("ret/", c);
  d.visit_state(more_loader);
  ASSERT_FALSE(more_loader.status().ok());
  EXPECT_THAT(more_loader.status().message(), HasSubstr("'ret/y'"));

  // A missing section.
  OnlineReturns e(spec);
  StateLoader wrong_prefix("other/", c);
  e.visit_state(wrong_prefix);
  ASSERT_FALSE(wrong_prefix.status().ok());
  EXPECT_EQ(wrong_prefix.status().code(), Status::Code::kNotFound);
  EXPECT_THAT(wrong_prefix.status().message(), HasSubstr("no section 'other/t'"));
}

// Forwards to a saver, but replaces the "oldest" array with its own.
class TamperOldest final : public StateVisitor {
 public:
  explicit TamperOldest(StateVisitor& inner) : inner_(&inner) {}
  void visit(std::string_view n, std::span<float> v) override { inner_->visit(n, v); }
  void visit(std::string_view n, std::span<double> v) override { inner_->visit(n, v); }
  void visit(std::string_view n, std::span<std::uint64_t> v) override {
    if (n != "oldest") return inner_->visit(n, v);
    std::vector<std::uint64_t> bad(v.begin(), v.end());
    bad[1] += 1000;  // after t: not a queue
    inner_->visit(n, std::span<std::uint64_t>(bad));
  }
  void visit(std::string_view n, std::span<std::uint32_t> v) override { inner_->visit(n, v); }
  void visit(std::string_view n, double& v) override { inner_->visit(n, v); }
  void visit(std::string_view n, std::uint64_t& v) override { inner_->visit(n, v); }
  void visit(std::string_view n, std::uint32_t& v) override { inner_->visit(n, v); }
  void visit(std::string_view n, bool& v) override { inner_->visit(n, v); }
  void visit(std::string_view n, std::vector<double>& v) override { inner_->visit(n, v); }
  void visit(std::string_view n, std::vector<std::int64_t>& v) override { inner_->visit(n, v); }
  void visit(std::string_view n, std::vector<std::uint32_t>& v) override { inner_->visit(n, v); }
  bool loading() const override { return inner_->loading(); }
  bool ok() const override { return inner_->ok(); }
  void fail(std::string_view n, std::string_view p) override { inner_->fail(n, p); }

 private:
  StateVisitor* inner_;
};

TEST(OnlineReturnStateErrorsTest, AnInconsistentQueueFails) {
  const OnlineReturnSpec spec = Spec(OffPolicyReturn::kOnPolicy, false);
  OnlineReturns a(spec);
  RandomStream stream(2);
  for (int t = 0; t < 20; ++t) a.step(stream.next());
  CheckpointWriter writer;
  StateSaver saver("", &writer);
  TamperOldest tamper(saver);
  a.visit_state(tamper);
  ASSERT_TRUE(writer.write_atomically(TempPath("queue")).ok());
  Result<Checkpoint> c = Checkpoint::read(TempPath("queue"));
  ASSERT_TRUE(c.ok());
  OnlineReturns b(spec);
  StateLoader loader("", c.value());
  b.visit_state(loader);
  ASSERT_FALSE(loader.status().ok());
  EXPECT_THAT(loader.status().message(), HasSubstr("'oldest'"));
  EXPECT_THAT(loader.status().message(), HasSubstr("demon 1"));
}

// ---- abandon_open -----------------------------------------------------------------

// Every open return is counted as dropped, and afterwards the object closes
// exactly the returns a fresh object fed only the steps after the gap would
// close (shifted by the steps before it): nothing closes across the gap.
TEST(OnlineReturnAbandonTest, DropsEveryOpenReturnAndClosesNoneAcrossTheGap) {
  for (OffPolicyReturn mode : {OffPolicyReturn::kOnPolicy, OffPolicyReturn::kMatchedOnly,
                               OffPolicyReturn::kImportanceSampled}) {
    const OnlineReturnSpec spec = Spec(mode, false);
    OnlineReturns a(spec), after(spec);
    RandomStream stream(21);
    Collect before_gap;
    for (int t = 0; t < 40; ++t) a.step(stream.next(), &before_gap);
    std::uint64_t open_total = 0;
    std::vector<ReturnStats> stats_before;
    std::vector<std::size_t> open_before;
    for (std::size_t k = 0; k < kDemons; ++k) {
      open_total += a.open(k);
      open_before.push_back(a.open(k));
      stats_before.push_back(a.stats(k));
    }
    ASSERT_GT(open_total, 0u);
    const std::uint64_t gap_t = a.t();

    a.abandon_open();
    EXPECT_EQ(a.t(), gap_t);
    for (std::size_t k = 0; k < kDemons; ++k) {
      EXPECT_EQ(a.open(k), 0u);
      EXPECT_EQ(a.stats(k).dropped, stats_before[k].dropped + open_before[k]);
      EXPECT_EQ(a.stats(k).count, stats_before[k].count);
    }

    Collect sink_a, sink_after;
    for (int t = 0; t < 200; ++t) {
      const OnlineReturnStep s = stream.next();
      a.step(s, &sink_a);
      after.step(s, &sink_after);
    }
    ASSERT_EQ(sink_a.all.size(), sink_after.all.size());
    for (std::size_t j = 0; j < sink_a.all.size(); ++j) {
      const CompletedReturn& x = sink_a.all[j];
      const CompletedReturn& y = sink_after.all[j];
      EXPECT_GE(x.t, gap_t);
      EXPECT_EQ(x.demon, y.demon);
      EXPECT_EQ(x.t, y.t + gap_t);
      EXPECT_EQ(x.closed_at, y.closed_at + gap_t);
      EXPECT_TRUE(SameBits(x.ret, y.ret));
      EXPECT_TRUE(SameBits(x.weight, y.weight));
      EXPECT_TRUE(SameBits(x.prediction, y.prediction));
    }
    for (std::size_t k = 0; k < kDemons; ++k) {
      EXPECT_EQ(a.stats(k).count, stats_before[k].count + after.stats(k).count);
      EXPECT_EQ(a.open(k), after.open(k));
    }
    // Abandoning with nothing open changes nothing.
    OnlineReturns empty(spec);
    empty.abandon_open();
    EXPECT_EQ(empty.stats(0).dropped, 0u);
  }
}

}  // namespace
}  // namespace horde
