// The pieces of the thesis-dynamixel experiment (thesis chapter 6, AAMAS 2019
// section 4) that its tests check one at a time: the recorded run (features,
// ratios, cumulants and continuations of every step, learned from offline as
// the thesis did), the evaluation set of section 6.4 and one cell's learning
// curve (data.cc, learn.cc). run_thesis_dynamixel and dynamixel_task()
// (experiments.h) are built from them (experiment.h).
#ifndef HORDE_SRC_EXPERIMENTS_DYNAMIXEL_DYNAMIXEL_H_
#define HORDE_SRC_EXPERIMENTS_DYNAMIXEL_DYNAMIXEL_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "horde/experiments/sweep.h"
#include "horde/features/sparse_vector.h"
#include "horde/util/status.h"

namespace horde::experiments::dynamixel {

// The shipped horde file with the question and the features.
inline constexpr const char* kHordeFile = "thesis_dynamixel.toml";

// How much one run records, and how it is evaluated.
struct RunShape {
  std::size_t steps = 20000;  // "Each run consisted of 20000 steps" (6.3)
  std::size_t samples = 40;   // "we collected 40 sample states" (6.4)
  std::size_t gap_min = 70;   // behaviour steps before a sample: U(70, 140)
  std::size_t gap_max = 140;
  std::size_t horizon = 70;      // target-policy steps of a sample's return
  std::size_t eval_every = 200;  // steps between MSRE evaluations: 100 points
  // Steps between the evaluations a sweep cell keeps: the sweep ranks
  // settings by the final point alone (tail 0.25 %), and the best settings'
  // learning curves are replayed at eval_every, so the grid's ~110,000 cells
  // write 6 rows each instead of 101 (results.csv 36 MB, not ~600 MB).
  std::size_t sweep_eval_every = 4000;
};
// The thesis' shape, or the quick mode's (3,000 steps, 20 samples).
RunShape run_shape(bool quick);

// One evaluation sample: the state's features and its return under the
// target policy, with what the return was computed from.
struct EvalSample {
  std::vector<FeatureIndex> x;    // x(S), binary
  std::vector<double> cumulants;  // C_{k}, k = 1 .. horizon, following pi
  std::vector<double> gammas;     // gamma(S_k), k = 1 .. horizon
  double ret = 0.0;               // G = sum_k (prod_{j<k} gamma_j) C_k
  // Whether S itself is at the target (its cumulant is 1): its return is the
  // next arrival's, a cycle away, though it looks like the state before it.
  bool at_target = false;
};

// G = C_1 + g_1 C_2 + g_1 g_2 C_3 + ... (the return truncated at the end).
// REQUIRES: cumulants.size() == gammas.size().
double truncated_return(std::span<const double> cumulants, std::span<const double> gammas);

// One run of the servo under the behaviour policy, recorded for offline
// learning, and its evaluation set.
struct RunData final : SweepRunData {
  std::size_t n_features = 0;  // the feature set's size (64)
  std::size_t n_active = 0;    // active features per state (8)
  std::size_t steps = 0;       // transitions
  std::size_t eval_every = 0;
  std::size_t sweep_eval_every = 0;
  // x(S_t), t = 0 .. steps, n_active indices each.
  std::vector<FeatureIndex> x;
  // Per transition t = 0 .. steps-1: A_t (index into the horde file's
  // actions), pi(A_t|S_t), b(A_t|S_t), rho_t, C_{t+1}.
  std::vector<std::uint8_t> action;
  std::vector<double> pi, mu, rho, cumulant;
  // gamma(S_t), t = 0 .. steps.
  std::vector<double> gamma;
  std::vector<EvalSample> samples;
  // ABTD's task constants (docs/learners.md): 1 / max_{s,a} max(pi, mu) and
  // 1 / min_{s,a} max(pi, mu) over the two actions.
  double psi0 = 1.0;
  double psi_max = 1.0;

  SparseView features(std::size_t t) const {
    return SparseView{.indices = std::span<const FeatureIndex>(x).subspan(t * n_active, n_active),
                      .values = {}};
  }
};

// Simulates one run from `seed`: the evaluation set on a second servo (its own
// seed), then the learning stream on a fresh one, both read through the
// shipped horde file's signals, features and question.
Result<std::shared_ptr<const RunData>> record_run(std::uint64_t seed, const RunShape& shape);

// The MSRE-hat of the thesis (6.4): mean over the samples of (w.x - G)^2,
// with v(x) given by `value`.
template <typename ValueFn>
double msre(const std::vector<EvalSample>& samples, ValueFn value) {
  double s = 0.0;
  for (const EvalSample& e : samples) {
    const double d = value(SparseView{.indices = e.x, .values = {}}) - e.ret;
    s += d * d;
  }
  return samples.empty() ? 0.0 : s / static_cast<double>(samples.size());
}

// Learns with the cell's learner over the recorded run and evaluates every
// `every` steps (data.eval_every when 0), at step 0 and at the end: rows of
// {msre}. After a non-finite value the remaining rows are NaN.
Result<std::vector<SweepRow>> learn_cell(const SweepCell& cell, const RunData& data,
                                         std::size_t every = 0);

}  // namespace horde::experiments::dynamixel

#endif  // HORDE_SRC_EXPERIMENTS_DYNAMIXEL_DYNAMIXEL_H_
