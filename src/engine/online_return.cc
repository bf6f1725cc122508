// The online returns of a group of demons, O(1) amortised per demon per step.
//
// The algorithm. One step j = t+1 of demon k is the affine map
//
//   f_j(g) = r_j + gamma_j g,   r_j = C_j + (1 - gamma_j) Z_j
//
// and the return from t truncated at n is G_t^n = (f_{t+1} o ... o f_n)(0),
// with Gamma_t^n = gamma_{t+1} ... gamma_n the slope of that composition.
// Composing (A, B) o (r, gamma) = (A + B r, B gamma) is associative, so the
// open returns of a demon form a sliding window over a sequence of maps, and a
// two-stack queue answers every window in O(1) amortised time without ever
// subtracting (the way a sliding-window aggregate is kept for a non-invertible
// operator):
//
//   older part  t in [oldest, split): slot t holds the suffix map
//               (A_t, B_t) = f_{t+1} o ... o f_split, computed once, backwards
//               (A_t = r_{t+1} + gamma_{t+1} A_{t+1}, B_t = gamma_{t+1} B_{t+1});
//   newer part  t in [split, n]: slot t holds the raw step (r_{t+1}, gamma_{t+1}),
//               and (a_back, b_back) = f_{split+1} o ... o f_{n+1} is extended
//               forwards by one map per step.
//
// Then for an older-part t,  G_t = A_t + B_t a_back  and  Gamma_t = B_t b_back:
// two multiplications and an addition. Returns close oldest first (Gamma is
// non-increasing in the window), so only the oldest is tested; when the older
// part is empty, the newer part is turned into suffix maps in one backward pass
// (a "flip") and becomes the older part. Every return is written once, flipped
// once and closed once: at most 3 slot operations per demon per step.
// The importance-sampling factors (1, 1[rho > 0] or rho) ride along as a third
// product W composed the same way.
//
// The numerics. The textbook alternative keeps prefix sums
// S_n = sum_j Gamma_0^{j-1} r_j and prefix products P_n = Gamma_0^n and takes
// G_t^n = (S_n - S_t) / P_t. It subtracts two numbers of the size of the whole
// prefix to get one of the size of a return, and divides by a product that
// underflows (0.99^n is below 1e-308 after 70,000 steps), so it must be
// re-based every so often and still loses about log10(P_base / P_t) digits
// (up to log10(1 / epsilon) = 3 digits at epsilon = 1e-3, and the constant
// gamma form S_t - gamma^H S_{t+H} loses the same). The two-stack form does
// neither: A_t is the backward recursion of the return itself, a_back the
// forward sum of the same discounted terms, each a sum of at most `horizon`
// terms with non-negative weights (B and b_back are products of gammas in
// [0, 1]), so the rounding error of G_t is at most about
// 2 horizon u sum_j Gamma_t^{j-1} |r_j| (u = 2^-53) whatever the length of the
// stream: there is no state that grows with t, hence nothing to re-base.
// B_t b_back >= epsilon while a return is open, so no open product is near
// underflow; after a termination the products are exactly 0 and the return is
// exact. Nothing is carried from one window to the next except the ring, so
// 10^6 or 10^9 steps behave alike (tests/engine/online_return_test.cc checks
// 10^6 steps at gamma 0.99 and 0.999 against long-double brute force).
#include "horde/engine/online_return.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "horde/state/state_visitor.h"

namespace horde {

Status ValidateOnlineReturnSpec(const OnlineReturnSpec& spec) {
  if (spec.n_demons == 0) return Status::InvalidArgument("online returns: n_demons must be >= 1");
  if (spec.horizon == 0) return Status::InvalidArgument("online returns: horizon must be >= 1");
  if (spec.n_demons > std::numeric_limits<std::size_t>::max() / 4 / sizeof(double) / spec.horizon) {
    return Status::InvalidArgument(fmt::format(
        "online returns: horizon {} x n_demons {} is too large", spec.horizon, spec.n_demons));
  }
  if (!(spec.epsilon > 0.0 && spec.epsilon < 1.0)) {
    return Status::InvalidArgument(
        fmt::format("online returns: epsilon must be in (0, 1), got {}", spec.epsilon));
  }
  if (spec.off_policy == OffPolicyReturn::kImportanceSampled &&
      !(spec.weight_cap > 0.0 && std::isfinite(spec.weight_cap))) {
    return Status::InvalidArgument(
        fmt::format("online returns: weight_cap must be finite and > 0, got {}", spec.weight_cap));
  }
  return Status::Ok();
}

std::size_t OnlineReturnHorizon(double gamma, double epsilon) {
  assert(gamma >= 0.0 && gamma < 1.0);
  assert(epsilon > 0.0 && epsilon < 1.0);
  if (gamma == 0.0) return 2;
  // The least h with gamma^h < epsilon; the estimate from logarithms is
  // corrected against the product as the queue forms it.
  auto h = static_cast<std::size_t>(std::floor(std::log(epsilon) / std::log(gamma))) + 1;
  while (h > 1 && std::pow(gamma, static_cast<double>(h - 1)) < epsilon) --h;
  while (std::pow(gamma, static_cast<double>(h)) >= epsilon) ++h;
  return h + 1;
}

OnlineReturns::OnlineReturns(const OnlineReturnSpec& spec)
    : spec_(spec), n_demons_(spec.n_demons), horizon_(spec.horizon) {
  assert(ValidateOnlineReturnSpec(spec).ok());
  const std::size_t slots = n_demons_ * horizon_;
  y_.assign(slots, 0.0);
  a_.assign(slots, 0.0);
  b_.assign(slots, 0.0);
  w_.assign(slots, 0.0);
  oldest_.assign(n_demons_, 0);
  split_.assign(n_demons_, 0);
  a_back_.assign(n_demons_, 0.0);
  b_back_.assign(n_demons_, 1.0);
  w_back_.assign(n_demons_, 1.0);
  stats_.assign(n_demons_, ReturnStats{});
}

std::size_t OnlineReturns::memory_bytes() const {
  return (y_.capacity() + a_.capacity() + b_.capacity() + w_.capacity() + a_back_.capacity() +
          b_back_.capacity() + w_back_.capacity()) *
             sizeof(double) +
         (oldest_.capacity() + split_.capacity()) * sizeof(std::uint64_t) +
         stats_.capacity() * sizeof(ReturnStats);
}

void OnlineReturns::reset_stats() { std::fill(stats_.begin(), stats_.end(), ReturnStats{}); }

void OnlineReturns::abandon_open() {
  for (std::size_t k = 0; k < n_demons_; ++k) {
    stats_[k].dropped += t_ - oldest_[k];
    // Empty queue, as at construction: no open return, an identity newer part.
    oldest_[k] = t_;
    split_[k] = t_;
    a_back_[k] = 0.0;
    b_back_[k] = 1.0;
    w_back_[k] = 1.0;
  }
}

void OnlineReturns::visit_state(StateVisitor& v) {
  constexpr std::size_t kMeans = 5, kCounts = 5;
  const std::size_t kd = n_demons_;
  v.visit("t", t_);
  v.visit("work", work_);
  v.visit("y", std::span<double>(y_));
  v.visit("a", std::span<double>(a_));
  v.visit("b", std::span<double>(b_));
  v.visit("w", std::span<double>(w_));
  v.visit("oldest", std::span<std::uint64_t>(oldest_));
  v.visit("split", std::span<std::uint64_t>(split_));
  v.visit("a_back", std::span<double>(a_back_));
  v.visit("b_back", std::span<double>(b_back_));
  v.visit("w_back", std::span<double>(w_back_));
  // The statistics, as copies (visited as copied arrays, then written back).
  std::vector<double> means(kd * kMeans);
  std::vector<std::uint64_t> counts(kd * kCounts);
  for (std::size_t k = 0; k < kd; ++k) {
    const ReturnStats& st = stats_[k];
    double* m = &means[k * kMeans];
    m[0] = st.mean_return;
    m[1] = st.mean_prediction;
    m[2] = st.mean_error;
    m[3] = st.mse;
    m[4] = st.mean_return_sq;
    std::uint64_t* n = &counts[k * kCounts];
    n[0] = st.count;
    n[1] = st.excluded;
    n[2] = st.clipped;
    n[3] = st.dropped;
    n[4] = st.nonfinite;
  }
  v.visit("stats_means", means);
  v.visit("stats_counts", std::span<std::uint64_t>(counts));
  if (!v.loading() || !v.ok()) return;
  if (means.size() != kd * kMeans) {
    v.fail("stats_means",
           fmt::format("has {} values, expected {} (5 per demon)", means.size(), kd * kMeans));
    return;
  }
  for (std::size_t k = 0; k < kd; ++k) {
    if (!(oldest_[k] <= split_[k] && split_[k] <= t_ && t_ - oldest_[k] < horizon_)) {
      v.fail("oldest", fmt::format("demon {}: oldest {}, split {} and t {} are not a queue of at "
                                   "most {} open returns",
                                   k, oldest_[k], split_[k], t_, horizon_ - 1));
      return;
    }
  }
  for (std::size_t k = 0; k < kd; ++k) {
    ReturnStats& st = stats_[k];
    const double* m = &means[k * kMeans];
    st.mean_return = m[0];
    st.mean_prediction = m[1];
    st.mean_error = m[2];
    st.mse = m[3];
    st.mean_return_sq = m[4];
    const std::uint64_t* n = &counts[k * kCounts];
    st.count = n[0];
    st.excluded = n[1];
    st.clipped = n[2];
    st.dropped = n[3];
    st.nonfinite = n[4];
  }
}

// Turns the newer part [split, n] of demon k into suffix maps ending at n+1,
// newest first, and empties the newer part.
void OnlineReturns::flip(std::size_t k, std::uint64_t n) {
  const std::size_t kd = n_demons_;
  std::size_t pos = static_cast<std::size_t>(n % horizon_);
  double a = 0.0, b = 1.0, w = 1.0;
  const bool exclude_own = spec_.action_values;
  for (std::uint64_t t = n + 1; t-- > split_[k];) {
    const std::size_t i = pos * kd + k;
    // A_t = r_{t+1} + gamma_{t+1} A_{t+1};  B_t = gamma_{t+1} B_{t+1}.
    a = a_[i] + b_[i] * a;
    b = b_[i] * b;
    a_[i] = a;
    b_[i] = b;
    // W_t = factor_t W_{t+1}, or W_{t+1} alone for action values.
    const double factor = w_[i];
    if (exclude_own) {
      w_[i] = w;
      w *= factor;
    } else {
      w *= factor;
      w_[i] = w;
    }
    pos = pos == 0 ? horizon_ - 1 : pos - 1;
    ++work_;
  }
  split_[k] = n + 1;
  a_back_[k] = 0.0;
  b_back_[k] = 1.0;
  w_back_[k] = 1.0;
}

void OnlineReturns::record(std::size_t k, std::uint64_t t, std::uint64_t n, double y, double g,
                           double w, ReturnSink* sink) {
  if (sink != nullptr) {
    sink->on_return(CompletedReturn{
        .demon = k, .t = t, .closed_at = n, .prediction = y, .ret = g, .weight = w});
  }
  ReturnStats& st = stats_[k];
  double target = g;
  switch (spec_.off_policy) {
    case OffPolicyReturn::kOnPolicy:
      break;
    case OffPolicyReturn::kMatchedOnly:
      if (w == 0.0) {
        ++st.excluded;
        return;
      }
      break;
    case OffPolicyReturn::kImportanceSampled:
      if (w > spec_.weight_cap) ++st.clipped;
      target = std::min(w, spec_.weight_cap) * g;
      break;
  }
  if (!std::isfinite(y) || !std::isfinite(target)) {
    ++st.nonfinite;
    return;
  }
  // Running means, m += (x - m) / count: no sums that grow with the stream.
  ++st.count;
  const double inv = 1.0 / static_cast<double>(st.count);
  const double e = y - target;
  st.mean_return += (target - st.mean_return) * inv;
  st.mean_prediction += (y - st.mean_prediction) * inv;
  st.mean_error += (e - st.mean_error) * inv;
  st.mse += (e * e - st.mse) * inv;
  st.mean_return_sq += (target * target - st.mean_return_sq) * inv;
}

void OnlineReturns::step(const OnlineReturnStep& s, ReturnSink* sink) {
  const std::size_t kd = n_demons_;
  assert(s.prediction.size() == kd);
  assert(s.cumulant.size() == kd);
  assert(s.terminal.empty() || s.terminal.size() == kd);
  assert(s.gamma_tp1.size() == 1 || s.gamma_tp1.size() == kd);
  assert(s.rho_t.empty() || s.rho_t.size() == 1 || s.rho_t.size() == kd);
  const std::uint64_t n = t_;
  const std::size_t row = static_cast<std::size_t>(n % horizon_) * kd;
  const bool shared_gamma = s.gamma_tp1.size() == 1;
  const bool shared_rho = s.rho_t.size() == 1;
  const double eps = spec_.epsilon;

  for (std::size_t k = 0; k < kd; ++k) {
    const double gamma_tp1 = s.gamma_tp1[shared_gamma ? 0 : k];
    assert(gamma_tp1 >= 0.0 && gamma_tp1 <= 1.0);
    const double z_tp1 = s.terminal.empty() ? 0.0 : s.terminal[k];
    // r_{t+1} = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1}  (Horde, eq. 1).
    const double r_tp1 = s.cumulant[k] + (1.0 - gamma_tp1) * z_tp1;
    double factor = 1.0;
    if (spec_.off_policy != OffPolicyReturn::kOnPolicy && !s.rho_t.empty()) {
      const double rho_t = s.rho_t[shared_rho ? 0 : k];
      assert(rho_t >= 0.0);
      factor =
          spec_.off_policy == OffPolicyReturn::kMatchedOnly ? (rho_t > 0.0 ? 1.0 : 0.0) : rho_t;
    }

    // Open the return from t = n and append f_{n+1} to the newer part.
    const std::size_t i = row + k;
    y_[i] = s.prediction[k];
    a_[i] = r_tp1;
    b_[i] = gamma_tp1;
    w_[i] = factor;
    a_back_[k] += b_back_[k] * r_tp1;
    b_back_[k] *= gamma_tp1;
    w_back_[k] *= factor;
    ++work_;

    // Close, oldest first, every return with Gamma_t^{n+1} < epsilon.
    while (oldest_[k] <= n) {
      if (oldest_[k] == split_[k]) flip(k, n);
      const std::uint64_t t = oldest_[k];
      const std::size_t j = static_cast<std::size_t>(t % horizon_) * kd + k;
      if (!(b_[j] * b_back_[k] < eps)) break;
      record(k, t, n + 1, y_[j], a_[j] + b_[j] * a_back_[k], w_[j] * w_back_[k], sink);
      ++oldest_[k];
      ++work_;
    }
    // The ring is full: the oldest return (in the older part, since the loop
    // above stopped on it) is given up so that the next step has a slot.
    if (n + 1 - oldest_[k] >= horizon_) {
      ++stats_[k].dropped;
      ++oldest_[k];
    }
  }
  t_ = n + 1;
}

std::string OnlineReturns::summary(std::size_t k) const {
  const ReturnStats& st = stats_[k];
  std::string counted;
  switch (spec_.off_policy) {
    case OffPolicyReturn::kOnPolicy:
      counted = "on-policy returns";
      break;
    case OffPolicyReturn::kMatchedOnly:
      counted = fmt::format(
          "matched stretches only: a return from t counts only if every action from t{} until "
          "it closed followed the target (rho > 0); {} excluded",
          spec_.action_values ? "+1" : "", st.excluded);
      break;
    case OffPolicyReturn::kImportanceSampled:
      counted = fmt::format(
          "importance-sampled returns: G times the product of rho over its window, truncated at "
          "{}; {} truncated",
          spec_.weight_cap, st.clipped);
      break;
  }
  return fmt::format(
      "demon {}: {} returns ({}), mse {:.6g}, bias {:.6g}, mean return {:.6g}, mean prediction "
      "{:.6g}; a return closes when the product of gammas < {:g} or at termination; {} dropped "
      "at horizon {}, {} not finite",
      k, st.count, counted, st.mse, st.mean_error, st.mean_return, st.mean_prediction,
      spec_.epsilon, st.dropped, horizon_, st.nonfinite);
}

}  // namespace horde
