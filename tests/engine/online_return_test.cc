// OnlineReturns against returns re-summed by brute force in the test, on
// random streams with terminations, state-dependent gamma, terminal
// pseudo-rewards and several demons; its cost, memory and numerics over 10^6
// steps; the off-policy masking and importance sampling; the statistics.
#include "horde/engine/online_return.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace horde {
namespace {

// Collects every completed return.
class Collect final : public ReturnSink {
 public:
  void on_return(const CompletedReturn& r) override { all.push_back(r); }
  std::vector<CompletedReturn> of(std::size_t k) const {
    std::vector<CompletedReturn> out;
    for (const CompletedReturn& r : all)
      if (r.demon == k) out.push_back(r);
    return out;
  }
  std::vector<CompletedReturn> all;
};

// One demon's stream, indexed by t: r[t] = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1},
// gamma[t] = gamma_{t+1}, factor[t] = the off-policy factor of A_t.
struct Stream {
  std::vector<double> r, gamma, factor;
};

// The return from t re-summed forward, closed at the first n with
// gamma_{t+1} ... gamma_n < epsilon, and the product of the factors over
// [t, n) (or (t, n) for action values). False if it does not close within the
// stream.
struct Brute {
  bool closed = false;
  std::uint64_t closed_at = 0;
  double ret = 0.0;
  double weight = 1.0;
};
Brute BruteReturn(const Stream& s, std::size_t t, double epsilon, bool action_values) {
  Brute b;
  long double g = 0.0L, discount = 1.0L;
  double product = 1.0;  // in double, as the closing test is in double
  double w = 1.0;
  for (std::size_t j = t; j < s.r.size(); ++j) {
    g += discount * s.r[j];
    discount *= s.gamma[j];
    product *= s.gamma[j];
    if (!(action_values && j == t)) w *= s.factor[j];
    if (product < epsilon) {
      b.closed = true;
      b.closed_at = j + 1;
      b.ret = static_cast<double>(g);
      b.weight = w;
      return b;
    }
  }
  return b;
}

// A random walk over 12 states; demon k has its own gamma(s), C(s) and Z(s),
// with states of gamma 0 (terminations) and some of gamma 1.
struct RandomProblem {
  static constexpr int kStates = 12;
  explicit RandomProblem(std::size_t n_demons, unsigned seed) : rng(seed), n(n_demons) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t k = 0; k < n; ++k) {
      for (int s = 0; s < kStates; ++s) {
        double g = 0.5 + 0.45 * u(rng);
        if (s == static_cast<int>(k % kStates)) g = 0.0;  // a termination per demon
        if (s == 5) g = 0.0;
        if (s == 7 && k % 2 == 0) g = 1.0;
        gamma.push_back(g);
        cumulant.push_back(2.0 * u(rng) - 0.5);
        terminal.push_back(4.0 * u(rng) - 1.0);
      }
    }
  }
  double gamma_of(std::size_t k, int s) const { return gamma[k * kStates + s]; }
  double c_of(std::size_t k, int s) const { return cumulant[k * kStates + s]; }
  double z_of(std::size_t k, int s) const { return terminal[k * kStates + s]; }
  int next(int s) {
    std::uniform_int_distribution<int> step(-2, 3);
    return ((s + step(rng)) % kStates + kStates) % kStates;
  }
  std::mt19937_64 rng;
  std::size_t n;  // demons
  std::vector<double> gamma, cumulant, terminal;
};

// Runs a random problem through OnlineReturns and records the streams.
void RunRandom(OnlineReturns& returns, RandomProblem& p, std::size_t steps,
               std::vector<Stream>& streams, std::vector<std::vector<double>>& predictions,
               Collect& sink, bool shared_gamma, std::vector<double>* rho_choices) {
  const std::size_t K = p.n;
  streams.assign(K, Stream{});
  predictions.assign(K, {});
  std::vector<double> y(K), c(K), z(K), g(K), rho(K);
  std::uniform_real_distribution<double> u(-1.0, 3.0);
  int s = 0;
  for (std::size_t t = 0; t < steps; ++t) {
    const int s_tp1 = p.next(s);
    for (std::size_t k = 0; k < K; ++k) {
      y[k] = u(p.rng);
      c[k] = p.c_of(k, s_tp1);
      z[k] = p.z_of(k, s_tp1);
      g[k] = p.gamma_of(shared_gamma ? 0 : k, s_tp1);
      rho[k] = 1.0;
      if (rho_choices != nullptr) {
        std::uniform_int_distribution<std::size_t> pick(0, rho_choices->size() - 1);
        rho[k] = (*rho_choices)[pick(p.rng)];
      }
      predictions[k].push_back(y[k]);
      streams[k].r.push_back(c[k] + (1.0 - g[k]) * z[k]);
      streams[k].gamma.push_back(g[k]);
      const OffPolicyReturn mode = returns.spec().off_policy;
      streams[k].factor.push_back(mode == OffPolicyReturn::kOnPolicy      ? 1.0
                                  : mode == OffPolicyReturn::kMatchedOnly ? (rho[k] > 0 ? 1.0 : 0.0)
                                                                          : rho[k]);
    }
    const std::span<const double> gamma_span =
        shared_gamma ? std::span<const double>(g.data(), 1) : std::span<const double>(g);
    returns.step(
        {.prediction = y, .cumulant = c, .terminal = z, .gamma_tp1 = gamma_span, .rho_t = rho},
        &sink);
    s = s_tp1;
  }
}

// Every return that closes within the stream is reported once, in order of t,
// with the brute-force return, closing step and weight.
void ExpectMatchesBruteForce(const OnlineReturns& returns, const std::vector<Stream>& streams,
                             const std::vector<std::vector<double>>& predictions,
                             const Collect& sink) {
  const double eps = returns.spec().epsilon;
  for (std::size_t k = 0; k < streams.size(); ++k) {
    const std::vector<CompletedReturn> got = sink.of(k);
    std::size_t i = 0;
    for (std::size_t t = 0; t < streams[k].r.size(); ++t) {
      const Brute b = BruteReturn(streams[k], t, eps, returns.spec().action_values);
      if (!b.closed) continue;
      ASSERT_LT(i, got.size()) << "demon " << k << " t " << t;
      const CompletedReturn& r = got[i++];
      ASSERT_EQ(r.t, t) << "demon " << k;
      EXPECT_EQ(r.closed_at, b.closed_at) << "demon " << k << " t " << t;
      EXPECT_EQ(r.prediction, predictions[k][t]);
      EXPECT_NEAR(r.ret, b.ret, 1e-12 * (1.0 + std::abs(b.ret))) << "demon " << k << " t " << t;
      EXPECT_NEAR(r.weight, b.weight, 1e-12 * (1.0 + b.weight)) << "demon " << k << " t " << t;
    }
    EXPECT_EQ(i, got.size()) << "demon " << k;
    EXPECT_EQ(returns.stats(k).dropped, 0u);
  }
}

TEST(OnlineReturn, HorizonIsTheLeastPowerBelowEpsilon) {
  for (double gamma : {0.5, 0.9, 0.99, 0.999}) {
    for (double eps : {1e-2, 1e-3, 1e-6}) {
      const std::size_t h = OnlineReturnHorizon(gamma, eps) - 1;
      EXPECT_LT(std::pow(gamma, static_cast<double>(h)), eps);
      EXPECT_GE(std::pow(gamma, static_cast<double>(h - 1)), eps);
    }
  }
  EXPECT_EQ(OnlineReturnHorizon(0.99, 1e-3), 689u);  // 0.99^688 < 1e-3 <= 0.99^687
  EXPECT_EQ(OnlineReturnHorizon(0.0, 1e-3), 2u);
}

TEST(OnlineReturn, ValidatesTheSpec) {
  EXPECT_TRUE(ValidateOnlineReturnSpec({.n_demons = 2, .horizon = 10}).ok());
  EXPECT_FALSE(ValidateOnlineReturnSpec({.n_demons = 0, .horizon = 10}).ok());
  EXPECT_FALSE(ValidateOnlineReturnSpec({.n_demons = 1, .horizon = 0}).ok());
  EXPECT_FALSE(ValidateOnlineReturnSpec({.n_demons = 1, .horizon = 5, .epsilon = 0.0}).ok());
  EXPECT_FALSE(ValidateOnlineReturnSpec({.n_demons = 1, .horizon = 5, .epsilon = 1.0}).ok());
  const Status s = ValidateOnlineReturnSpec({.n_demons = 1,
                                             .horizon = 5,
                                             .off_policy = OffPolicyReturn::kImportanceSampled,
                                             .weight_cap = 0.0});
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find("weight_cap"), std::string::npos);
}

// Four steps by hand: gamma 0.5, 0.5, 0 (termination with Z = 10), epsilon 0.3.
TEST(OnlineReturn, FourStepsByHand) {
  OnlineReturns returns({.n_demons = 1, .horizon = 4, .epsilon = 0.3});
  Collect sink;
  const double y[] = {1.0}, c[] = {1.0}, z0[] = {0.0}, z10[] = {10.0};
  const double half[] = {0.5}, zero[] = {0.0};
  returns.step({.prediction = y, .cumulant = c, .terminal = z0, .gamma_tp1 = half}, &sink);
  EXPECT_TRUE(sink.all.empty());  // Gamma_0^1 = 0.5
  returns.step({.prediction = y, .cumulant = c, .terminal = z0, .gamma_tp1 = half}, &sink);
  ASSERT_EQ(sink.all.size(), 1u);  // Gamma_0^2 = 0.25 < 0.3: G_0 = 1 + 0.5 * 1
  EXPECT_EQ(sink.all[0].t, 0u);
  EXPECT_EQ(sink.all[0].closed_at, 2u);
  EXPECT_DOUBLE_EQ(sink.all[0].ret, 1.5);
  returns.step({.prediction = y, .cumulant = c, .terminal = z10, .gamma_tp1 = zero}, &sink);
  // The termination closes t = 1 (1 + 0.5 (1 + 10)) and t = 2 (1 + 10) exactly.
  ASSERT_EQ(sink.all.size(), 3u);
  EXPECT_EQ(sink.all[1].t, 1u);
  EXPECT_DOUBLE_EQ(sink.all[1].ret, 6.5);
  EXPECT_EQ(sink.all[2].t, 2u);
  EXPECT_DOUBLE_EQ(sink.all[2].ret, 11.0);
  EXPECT_EQ(returns.open(0), 0u);
  const ReturnStats& st = returns.stats(0);
  EXPECT_EQ(st.count, 3u);
  EXPECT_DOUBLE_EQ(st.mean_return, (1.5 + 6.5 + 11.0) / 3);
  EXPECT_DOUBLE_EQ(st.mean_prediction, 1.0);
  EXPECT_DOUBLE_EQ(st.mse, (0.25 + 5.5 * 5.5 + 10.0 * 10.0) / 3);
}

TEST(OnlineReturn, RandomStreamsMatchBruteForce) {
  for (unsigned seed : {1u, 2u, 3u}) {
    RandomProblem p(5, seed);
    OnlineReturns returns({.n_demons = 5,
                           .horizon = 2000,  // gamma 1 stretches end at a gamma 0 state
                           .epsilon = 1e-3});
    Collect sink;
    std::vector<Stream> streams;
    std::vector<std::vector<double>> predictions;
    RunRandom(returns, p, 20000, streams, predictions, sink, false, nullptr);
    ExpectMatchesBruteForce(returns, streams, predictions, sink);
    EXPECT_GT(sink.all.size(), 5u * 19000u);
  }
}

TEST(OnlineReturn, SharedGammaSpanEqualsPerDemonGammas) {
  RandomProblem p1(3, 7), p2(3, 7);
  const OnlineReturnSpec spec{.n_demons = 3, .horizon = 2000, .epsilon = 1e-4};
  OnlineReturns shared(spec), separate(spec);
  Collect sink1, sink2;
  std::vector<Stream> streams1, streams2;
  std::vector<std::vector<double>> pred1, pred2;
  RunRandom(shared, p1, 5000, streams1, pred1, sink1, true, nullptr);
  // The same problem with every demon given demon 0's gamma, one span each.
  for (std::size_t k = 1; k < 3; ++k)
    for (int s = 0; s < RandomProblem::kStates; ++s)
      p2.gamma[k * RandomProblem::kStates + s] = p2.gamma_of(0, s);
  RunRandom(separate, p2, 5000, streams2, pred2, sink2, false, nullptr);
  ASSERT_EQ(sink1.all.size(), sink2.all.size());
  for (std::size_t i = 0; i < sink1.all.size(); ++i) {
    EXPECT_EQ(sink1.all[i].t, sink2.all[i].t);
    EXPECT_EQ(sink1.all[i].ret, sink2.all[i].ret);
  }
  ExpectMatchesBruteForce(shared, streams1, pred1, sink1);
}

// Horde figure 2: "time to obstacle", C = 1, gamma = 1 until the event, where
// gamma = 0. The return is the exact number of steps to the event.
TEST(OnlineReturn, EpisodicTimeToEventIsExact) {
  OnlineReturns returns({.n_demons = 1, .horizon = 64});
  Collect sink;
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> length(1, 60);
  const double c[] = {1.0};
  std::vector<int> expected;
  for (int episode = 0; episode < 200; ++episode) {
    const int n = length(rng);
    for (int i = 0; i < n; ++i) {
      const double y[] = {static_cast<double>(n - i)};  // a perfect prediction
      const double g[] = {i + 1 == n ? 0.0 : 1.0};
      returns.step({.prediction = y, .cumulant = c, .gamma_tp1 = g}, &sink);
      expected.push_back(n - i);
    }
  }
  ASSERT_EQ(sink.all.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(sink.all[i].ret, expected[i]);
  EXPECT_EQ(returns.stats(0).mse, 0.0);
  EXPECT_EQ(returns.stats(0).dropped, 0u);
}

// A return still open after `horizon` steps is unknown: it is dropped and
// counted, never reported; the returns inside the horizon stay exact.
TEST(OnlineReturn, DropsReturnsLongerThanTheHorizon) {
  OnlineReturns returns({.n_demons = 1, .horizon = 10});
  Collect sink;
  const double y[] = {0.0}, c[] = {1.0}, one[] = {1.0}, zero[] = {0.0};
  for (int i = 0; i < 100; ++i)
    returns.step({.prediction = y, .cumulant = c, .gamma_tp1 = one}, &sink);
  EXPECT_TRUE(sink.all.empty());
  EXPECT_EQ(returns.open(0), 9u);
  EXPECT_EQ(returns.stats(0).dropped, 91u);
  returns.step({.prediction = y, .cumulant = c, .gamma_tp1 = zero}, &sink);
  ASSERT_EQ(sink.all.size(), 10u);
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(sink.all[i].t, 91u + i);
    EXPECT_EQ(sink.all[i].ret, 10.0 - static_cast<double>(i));
  }
}

// 10^6 steps at gamma 0.99 and 0.999: demon 0 has C = 1 (closed form
// (1 - gamma^h) / (1 - gamma)), demon 1 a random signed cumulant checked
// against a long-double re-summation on every 997th t. Also: the work is at
// most 3 slot operations per demon per step and the memory never changes.
class StabilitySink final : public ReturnSink {
 public:
  StabilitySink(const std::vector<double>& r, double gamma) : r_(r), gamma_(gamma) {}
  void on_return(const CompletedReturn& c) override {
    ++count[c.demon];
    const double h = static_cast<double>(c.closed_at - c.t);
    if (c.demon == 0) {
      const double exact = (1.0 - std::pow(gamma_, h)) / (1.0 - gamma_);
      max_rel[0] = std::max(max_rel[0], std::abs(c.ret - exact) / exact);
    } else if (c.t % 997 == 0) {
      long double g = 0.0L, d = 1.0L, scale = 0.0L;
      for (std::uint64_t j = c.t; j < c.closed_at; ++j) {
        g += d * r_[j];
        scale += d * std::abs(r_[j]);
        d *= gamma_;
      }
      max_rel[1] = std::max(max_rel[1], static_cast<double>(std::abs(c.ret - g) / scale));
    }
  }
  std::uint64_t count[2] = {0, 0};
  double max_rel[2] = {0.0, 0.0};

 private:
  const std::vector<double>& r_;
  double gamma_;
};

TEST(OnlineReturn, StableAndConstantOverAMillionSteps) {
  constexpr std::size_t kSteps = 1000000;
  for (double gamma : {0.99, 0.999}) {
    const std::size_t horizon = OnlineReturnHorizon(gamma, 1e-3);
    OnlineReturns returns({.n_demons = 2, .horizon = horizon, .epsilon = 1e-3});
    const std::size_t bytes = returns.memory_bytes();
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 2.0);
    std::vector<double> r(kSteps);
    for (double& x : r) x = u(rng);
    StabilitySink sink(r, gamma);
    double y[2] = {1.0 / (1.0 - gamma), 0.5 / (1.0 - gamma)};
    double c[2], g[1] = {gamma};
    for (std::size_t t = 0; t < kSteps; ++t) {
      c[0] = 1.0;
      c[1] = r[t];
      returns.step({.prediction = y, .cumulant = c, .gamma_tp1 = g}, &sink);
    }
    EXPECT_EQ(returns.memory_bytes(), bytes);
    EXPECT_LE(returns.work(), 3u * 2u * kSteps);
    for (std::size_t k = 0; k < 2; ++k) {
      EXPECT_EQ(returns.stats(k).dropped, 0u);
      EXPECT_EQ(sink.count[k] + returns.open(k), kSteps);
      EXPECT_EQ(returns.open(k), horizon - 2);  // h - 1 returns wait for their h-th step
    }
    EXPECT_LT(sink.max_rel[0], 1e-13) << "gamma " << gamma;
    EXPECT_LT(sink.max_rel[1], 1e-13) << "gamma " << gamma;
    // The truncation bias is epsilon relative: mean return of C = 1 is
    // (1 - ~epsilon) / (1 - gamma).
    const double mean = returns.stats(0).mean_return * (1.0 - gamma);
    EXPECT_GT(mean, 1.0 - 1e-3);
    EXPECT_LT(mean, 1.0);
  }
}

// Work stays O(1) per step when the horizon grows 100-fold: a ring that adds
// each step into every open return would do horizon times as much.
TEST(OnlineReturn, WorkDoesNotGrowWithTheHorizon) {
  for (double gamma : {0.9, 0.999, 0.99999}) {
    const std::size_t horizon = OnlineReturnHorizon(gamma, 1e-3);
    OnlineReturns returns({.n_demons = 1, .horizon = horizon});
    const double y[] = {0.0}, c[] = {1.0}, g[] = {gamma};
    constexpr std::size_t kSteps = 3000000;
    for (std::size_t t = 0; t < kSteps; ++t)
      returns.step({.prediction = y, .cumulant = c, .gamma_tp1 = g});
    EXPECT_LE(returns.work(), 3u * kSteps) << "horizon " << horizon;
    EXPECT_GE(returns.work(), 2u * (kSteps - horizon)) << "horizon " << horizon;
  }
}

TEST(OnlineReturn, MatchedOnlyCountsStretchesWhereTheBehaviourFollowedTheTarget) {
  for (bool action_values : {false, true}) {
    RandomProblem p(3, 21);
    OnlineReturns returns({.n_demons = 3,
                           .horizon = 2000,
                           .epsilon = 1e-2,
                           .off_policy = OffPolicyReturn::kMatchedOnly,
                           .action_values = action_values});
    Collect sink;
    std::vector<Stream> streams;
    std::vector<std::vector<double>> predictions;
    std::vector<double> rho = {0.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0};
    RunRandom(returns, p, 20000, streams, predictions, sink, false, &rho);
    ExpectMatchesBruteForce(returns, streams, predictions, sink);
    for (std::size_t k = 0; k < 3; ++k) {
      std::uint64_t matched = 0, excluded = 0;
      double sum_sq = 0.0;
      for (const CompletedReturn& r : sink.of(k)) {
        if (r.weight == 1.0) {
          ++matched;
          sum_sq += (r.prediction - r.ret) * (r.prediction - r.ret);
        } else {
          EXPECT_EQ(r.weight, 0.0);
          ++excluded;
        }
      }
      const ReturnStats& st = returns.stats(k);
      EXPECT_EQ(st.count, matched);
      EXPECT_EQ(st.excluded, excluded);
      EXPECT_GT(matched, 1000u);
      EXPECT_GT(excluded, 1000u);
      EXPECT_NEAR(st.mse, sum_sq / static_cast<double>(matched), 1e-9 * st.mse);
      const std::string summary = returns.summary(k);
      EXPECT_NE(summary.find("matched stretches only"), std::string::npos) << summary;
      EXPECT_NE(summary.find(std::to_string(excluded) + " excluded"), std::string::npos) << summary;
    }
  }
}

// With action values q(S_t, A_t), an off-target A_t does not exclude the
// return from t, only those from before t.
TEST(OnlineReturn, ActionValuesLeaveOutTheFirstAction) {
  for (bool action_values : {false, true}) {
    OnlineReturns returns({.n_demons = 1,
                           .horizon = 8,
                           .off_policy = OffPolicyReturn::kMatchedOnly,
                           .action_values = action_values});
    Collect sink;
    const double y[] = {0.0}, c[] = {1.0}, one[] = {1.0}, zero[] = {0.0};
    const double on[] = {1.0}, off[] = {0.0};
    returns.step({.prediction = y, .cumulant = c, .gamma_tp1 = one, .rho_t = on}, &sink);
    returns.step({.prediction = y, .cumulant = c, .gamma_tp1 = zero, .rho_t = off}, &sink);
    ASSERT_EQ(sink.all.size(), 2u);
    EXPECT_EQ(sink.all[0].weight, 0.0);  // A_1 left the target inside the return from 0
    EXPECT_EQ(sink.all[1].weight, action_values ? 1.0 : 0.0);
    EXPECT_EQ(returns.stats(0).count, action_values ? 1u : 0u);
  }
}

TEST(OnlineReturn, ImportanceSampledReturnsAreTruncatedAtTheCap) {
  RandomProblem p(2, 33);
  OnlineReturns returns({.n_demons = 2,
                         .horizon = 2000,
                         .epsilon = 1e-2,
                         .off_policy = OffPolicyReturn::kImportanceSampled,
                         .weight_cap = 3.0});
  Collect sink;
  std::vector<Stream> streams;
  std::vector<std::vector<double>> predictions;
  std::vector<double> rho = {0.5, 1.5, 1.25, 0.0, 0.8};
  RunRandom(returns, p, 20000, streams, predictions, sink, false, &rho);
  ExpectMatchesBruteForce(returns, streams, predictions, sink);
  for (std::size_t k = 0; k < 2; ++k) {
    std::uint64_t clipped = 0;
    double mean_return = 0.0, mean_error = 0.0, mse = 0.0;
    const std::vector<CompletedReturn> got = sink.of(k);
    for (const CompletedReturn& r : got) {
      if (r.weight > 3.0) ++clipped;
      const double target = std::min(r.weight, 3.0) * r.ret;
      mean_return += target;
      mean_error += r.prediction - target;
      mse += (r.prediction - target) * (r.prediction - target);
    }
    const double n = static_cast<double>(got.size());
    const ReturnStats& st = returns.stats(k);
    EXPECT_EQ(st.count, got.size());
    EXPECT_EQ(st.clipped, clipped);
    EXPECT_GT(clipped, 0u);
    EXPECT_NEAR(st.mean_return, mean_return / n, 1e-9);
    EXPECT_NEAR(st.mean_error, mean_error / n, 1e-9);
    EXPECT_NEAR(st.mse, mse / n, 1e-9 * mse / n);
    EXPECT_NE(returns.summary(k).find("truncated at 3"), std::string::npos) << returns.summary(k);
  }
}

TEST(OnlineReturn, RunningStatisticsMatchTheCompletedReturns) {
  RandomProblem p(4, 44);
  OnlineReturns returns({.n_demons = 4, .horizon = 2000});
  Collect sink;
  std::vector<Stream> streams;
  std::vector<std::vector<double>> predictions;
  RunRandom(returns, p, 30000, streams, predictions, sink, false, nullptr);
  for (std::size_t k = 0; k < 4; ++k) {
    const std::vector<CompletedReturn> got = sink.of(k);
    double mr = 0.0, mp = 0.0, me = 0.0, mse = 0.0;
    for (const CompletedReturn& r : got) {
      mr += r.ret;
      mp += r.prediction;
      me += r.prediction - r.ret;
      mse += (r.prediction - r.ret) * (r.prediction - r.ret);
    }
    const double n = static_cast<double>(got.size());
    const ReturnStats& st = returns.stats(k);
    EXPECT_EQ(st.count, got.size());
    EXPECT_NEAR(st.mean_return, mr / n, 1e-9);
    EXPECT_NEAR(st.mean_prediction, mp / n, 1e-9);
    EXPECT_NEAR(st.mean_error, me / n, 1e-9);
    EXPECT_NEAR(st.mse, mse / n, 1e-9 * mse / n);
    EXPECT_EQ(st.excluded + st.clipped + st.dropped + st.nonfinite, 0u);
    EXPECT_NE(returns.summary(k).find("on-policy returns"), std::string::npos);
  }
  returns.reset_stats();
  EXPECT_EQ(returns.stats(0).count, 0u);
  EXPECT_GT(returns.open(0), 0u);  // open returns survive a reset of the statistics
}

// A diverged demon's NaN prediction is counted, not averaged in.
TEST(OnlineReturn, NonFinitePredictionsAreCountedAndSkipped) {
  OnlineReturns returns({.n_demons = 2, .horizon = 4});
  const double y[] = {std::nan(""), 2.0}, c[] = {1.0, 1.0}, zero[] = {0.0};
  for (int i = 0; i < 5; ++i) returns.step({.prediction = y, .cumulant = c, .gamma_tp1 = zero});
  EXPECT_EQ(returns.stats(0).nonfinite, 5u);
  EXPECT_EQ(returns.stats(0).count, 0u);
  EXPECT_EQ(returns.stats(1).count, 5u);
  EXPECT_DOUBLE_EQ(returns.stats(1).mse, 1.0);
}

}  // namespace
}  // namespace horde
