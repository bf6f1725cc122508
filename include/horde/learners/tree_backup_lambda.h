// Tree Backup(lambda) for state values: off-policy TD without importance
// sampling in the trace. The trace decays by the target probability of the
// action just taken instead of by rho, so no product of ratios builds up in
// it, and only the current step's update is weighted by rho_t (Precup,
// Sutton & Singh 2000; the state-value variant of Ghiassian, Patterson,
// White, Sutton & White 2018, "Online Off-policy Prediction",
// arXiv:1811.02597; docs/learners.md).
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   z_t     = gamma_t lambda pi_{t-1} z_{t-1} + x_t
//   w      += alpha rho_t delta_t z_t
//
// pi_{t-1} = pi(A_{t-1}|S_{t-1}) is the transition's pi_t of the previous
// step, kept by the learner; it only ever multiplies a trace that gamma_t = 0
// (an episode start) or reset_traces() has emptied, so its initial value
// does not matter.
//
//   horde::TreeBackupLambda<double, horde::SparseTrace> tb(n, 1, {.alpha = 0.1}, {});
//   tb.update(horde::Transition{.x_t = x, .x_tp1 = xp, .gamma_t = 0.9, .gamma_tp1 = 0.9,
//                               .lambda = 0.9, .rho_t = pi / mu, .pi_t = pi, .mu_t = mu},
//             cumulant);
#ifndef HORDE_LEARNERS_TREE_BACKUP_LAMBDA_H_
#define HORDE_LEARNERS_TREE_BACKUP_LAMBDA_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class TreeBackupLambda final : public PredictionLearner<Real> {
 public:
  // Reads params.alpha. Each update reads the transition's rho_t and pi_t.
  TreeBackupLambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
                   const TraceOptions& trace);

  void reset_traces() override {
    z_.clear();
    pi_tm1_ = 1.0;
  }
  std::string_view name() const override { return "tb"; }
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then z, pi_tm1.
  void visit_state(StateVisitor& v) override;

  const Trace& trace() const { return z_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;

  double alpha_;
  Trace z_;
  double pi_tm1_ = 1.0;                             // pi(A_{t-1}|S_{t-1}) of the previous step
  std::vector<double> v_t_, v_tp1_, delta_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_TREE_BACKUP_LAMBDA_H_
