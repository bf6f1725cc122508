// The online check of the answers: for every prediction demon, the actual
// return from each step is computed as soon as it is known, and the running
// error between the demon's prediction on that step and that return is kept
// per demon (Sutton et al. 2011, "Horde", section 5, figures 2 and 3: the
// prediction on each step against the actual return from that step).
//
// The return of demon k from time t (Horde, eq. 1, in its recursive form with
// a terminal pseudo-reward and a state-dependent gamma):
//
//   G_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} G_{t+1}
//
// A return closes, and is reported, at the first n > t where the product of
// the continuations since t, Gamma_t^n = gamma_{t+1} ... gamma_n, falls below
// epsilon (exactly 0 at a termination, so an episodic return is exact). What is
// left out is Gamma_t^n G_n: the truncation error is at most epsilon times the
// return from the closing step, i.e. about epsilon relative for a stationary
// signal (docs/online-returns.md).
//
// Every step costs O(1) amortised per demon and nothing is allocated after
// construction: each demon keeps at most `horizon` open returns in a
// preallocated ring, organised as a two-stack queue of affine maps (see
// online_return.cc for the algorithm and its numerics).
//
//   OnlineReturnSpec spec{.n_demons = 2,
//                         .horizon = OnlineReturnHorizon(0.99, 1e-3),
//                         .epsilon = 1e-3};
//   OnlineReturns returns(spec);
//   for (each step S_t -> S_{t+1}) {
//     returns.step({.prediction = y_t,      // y_k(S_t), before the update
//                   .cumulant = c_tp1,      // C_{t+1}
//                   .terminal = z_tp1,      // Z_{t+1}
//                   .gamma_tp1 = gamma_tp1, // one shared, or one per demon
//                   .rho_t = rho_t});       // for off-policy demons
//   }
//   std::cout << returns.summary(0) << "\n";  // count, MSE, means, exclusions
//
// Off-policy demons. A return of the behaviour is not a return of the target
// policy. OffPolicyReturn::kMatchedOnly counts a return from t only if every
// action from t until it closed had rho > 0 (with a deterministic target:
// the behaviour did what the target would have done); the others are counted
// as excluded, and the summary says so. OffPolicyReturn::kImportanceSampled
// counts every return, weighted by the product of the rhos over its window,
// truncated at `weight_cap`: min(rho_t ... rho_{n-1}, cap) G_t.
#ifndef HORDE_ENGINE_ONLINE_RETURN_H_
#define HORDE_ENGINE_ONLINE_RETURN_H_

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "horde/questions/horde_spec.h"
#include "horde/util/status.h"

namespace horde {

class StateVisitor;  // horde/state/state_visitor.h

// What an OnlineReturns is asked to do; it does not change after construction.
struct OnlineReturnSpec {
  std::size_t n_demons = 1;
  // The most returns a demon keeps open, i.e. the longest window a return may
  // span before it is given up as unknown (counted in ReturnStats::dropped).
  // OnlineReturnHorizon(gamma_max, epsilon) is enough for a continuation that
  // never exceeds gamma_max < 1; gamma = 1 stretches need a stated bound.
  std::size_t horizon = 0;
  // A return from t closes once gamma_{t+1} ... gamma_n < epsilon.
  double epsilon = 1e-3;
  OffPolicyReturn off_policy = OffPolicyReturn::kOnPolicy;
  // kImportanceSampled: the product of the rhos is truncated at this value.
  double weight_cap = 1.0;
  // The predictions are action values q(S_t, A_t): A_t is given, so rho_t is
  // left out of the return from t (it still weights the returns from before t).
  // False for state values v(S_t), whose return depends on A_t.
  bool action_values = false;
};

// Checks a spec read from user input.
Status ValidateOnlineReturnSpec(const OnlineReturnSpec& spec);

// The smallest horizon that lets every return close with a constant
// continuation gamma: the least h with gamma^h < epsilon, plus one step.
// REQUIRES: 0 <= gamma < 1, 0 < epsilon < 1.
std::size_t OnlineReturnHorizon(double gamma, double epsilon);

// One step S_t -> S_{t+1} as the check sees it; spans are (n_demons) unless
// said otherwise.
struct OnlineReturnStep {
  std::span<const double> prediction;  // y_k(S_t), made before seeing S_{t+1}
  std::span<const double> cumulant;    // C_{t+1}
  std::span<const double> terminal;    // Z_{t+1}; empty means all 0
  std::span<const double> gamma_tp1;   // gamma_{t+1} in [0, 1]: (1) shared or (n_demons)
  std::span<const double> rho_t;       // rho_t >= 0: empty (all 1), (1) shared or (n_demons)
};

// One return that has closed: demon k's prediction on step t against the
// return from t, known at step closed_at (the n of Gamma_t^n < epsilon).
struct CompletedReturn {
  std::size_t demon = 0;
  std::uint64_t t = 0;
  std::uint64_t closed_at = 0;
  double prediction = 0.0;  // y_k(S_t)
  double ret = 0.0;         // G_t, truncated at closed_at
  // The product of the per-step factors over [t, closed_at): 1 on-policy;
  // 0 or 1 for kMatchedOnly; the untruncated product of rhos for
  // kImportanceSampled (the statistics use min(weight, cap) * ret).
  double weight = 1.0;
};

// Receives every completed return, in order of t for each demon. Optional.
class ReturnSink {
 public:
  virtual ~ReturnSink() = default;
  virtual void on_return(const CompletedReturn& r) = 0;
};

// The running error of one demon, over the returns that counted.
struct ReturnStats {
  std::uint64_t count = 0;       // returns that counted
  double mean_return = 0.0;      // mean G (times the truncated weight when IS)
  double mean_prediction = 0.0;  // mean y(S_t) over the same steps
  double mean_error = 0.0;       // mean (y - G): the bias of the prediction
  double mse = 0.0;              // mean (y - G)^2
  double mean_return_sq = 0.0;   // mean G^2: with mean_return, the return's variance,
                                 // which normalises the error (NRMSE, docs/online-returns.md)
  std::uint64_t excluded = 0;    // kMatchedOnly: the behaviour left the target
  std::uint64_t clipped = 0;     // kImportanceSampled: weight above the cap
  std::uint64_t dropped = 0;     // still open after `horizon` steps: unknown
  std::uint64_t nonfinite = 0;   // prediction or return not finite: skipped
};

// The online returns of a group of demons: a structure of arrays over
// (horizon x n_demons) open returns.
class OnlineReturns {
 public:
  // REQUIRES: ValidateOnlineReturnSpec(spec).ok().
  explicit OnlineReturns(const OnlineReturnSpec& spec);

  // Takes step t -> t+1 for every demon, closes the returns that became known
  // and adds them to the statistics (and to *sink when it is not null).
  // REQUIRES: the span sizes above; gamma_tp1 in [0, 1]; rho_t >= 0.
  void step(const OnlineReturnStep& s, ReturnSink* sink = nullptr);

  // The statistics of demon k. REQUIRES: k < n_demons.
  const ReturnStats& stats(std::size_t k) const { return stats_[k]; }
  // One line on demon k: what was counted, and how off-policy returns were
  // treated.
  std::string summary(std::size_t k) const;
  // Forgets the statistics, not the open returns.
  void reset_stats();
  // Gives up every return still open, for every demon: each is counted in
  // ReturnStats::dropped and the queues are emptied, so the next step() opens
  // the first return of a fresh window. Call it where the stream breaks (an
  // observation was skipped), so that no return is closed across the gap.
  // t() goes on counting.
  void abandon_open();

  // Shows the whole state to v, which saves or loads it (state/state_visitor.h):
  // "t", "work", the rings "y", "a", "b", "w" (horizon x n_demons), per demon
  // "oldest", "split", "a_back", "b_back", "w_back", and the statistics as
  // "stats_means" (n_demons x 4 doubles: mean_return, mean_prediction,
  // mean_error, mse) and "stats_counts" (n_demons x 5: count, excluded,
  // clipped, dropped, nonfinite). Load into an OnlineReturns made with the
  // same spec; the spec itself is not saved. Restored mid-stream, it closes
  // the same returns with the same values and statistics as the one saved.
  void visit_state(StateVisitor& v);

  // The number of steps taken so far (the t the next step() is about).
  std::uint64_t t() const { return t_; }
  // Returns of demon k that are still open. REQUIRES: k < n_demons.
  std::size_t open(std::size_t k) const { return static_cast<std::size_t>(t_ - oldest_[k]); }
  // Slot operations done so far (writes, queue flips, closes): the O(1)
  // amortised claim is work() <= 3 n_demons t().
  std::uint64_t work() const { return work_; }
  // Bytes held by the arrays; constant after construction.
  std::size_t memory_bytes() const;
  const OnlineReturnSpec& spec() const { return spec_; }

 private:
  void flip(std::size_t k, std::uint64_t n);
  void record(std::size_t k, std::uint64_t t, std::uint64_t n, double y, double g, double w,
              ReturnSink* sink);

  OnlineReturnSpec spec_;
  std::size_t n_demons_;
  std::size_t horizon_;
  std::uint64_t t_ = 0;
  std::uint64_t work_ = 0;

  // The ring: return t of demon k lives at ((t mod H) * K + k). A slot in the
  // newer part of the queue (t >= split_[k]) holds the raw step
  // (r_{t+1}, gamma_{t+1}, factor_t); one in the older part holds the suffix
  // map of steps t+1 .. split_[k] (see online_return.cc).
  std::vector<double> y_;  // (horizon x n_demons) predictions y_k(S_t)
  std::vector<double> a_;  // (horizon x n_demons) r, then suffix sum A
  std::vector<double> b_;  // (horizon x n_demons) gamma, then suffix product B
  std::vector<double> w_;  // (horizon x n_demons) factor, then suffix product W

  std::vector<std::uint64_t> oldest_;  // (n_demons) oldest open t
  std::vector<std::uint64_t> split_;   // (n_demons) first t of the newer part
  std::vector<double> a_back_;         // (n_demons) the newer part's map: sum
  std::vector<double> b_back_;         // (n_demons) ... gamma product
  std::vector<double> w_back_;         // (n_demons) ... factor product
  std::vector<ReturnStats> stats_;     // (n_demons)
};

}  // namespace horde

#endif  // HORDE_ENGINE_ONLINE_RETURN_H_
