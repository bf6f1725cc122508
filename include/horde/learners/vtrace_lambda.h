// V-trace(lambda) for linear state values: off-policy TD whose importance
// sampling ratios are truncated, in the trace at c_bar and in the update at
// rho_bar (Espeholt et al. 2018, IMPALA, section 4.1, eq. 1; in the
// online, linear trace form of Ghiassian, Patterson, White, Sutton & White
// 2018, "Online Off-policy Prediction", arXiv:1811.02597; docs/learners.md).
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   z_t     = gamma_t lambda min(rho_{t-1}, c_bar) z_{t-1} + x_t
//   w      += alpha min(rho_t, rho_bar) delta_t z_t
//
// With rho_bar and c_bar at least every rho this is exactly off-policy
// TD(lambda) (z_TD = rho_t z); with rho = 1 and c_bar, rho_bar >= 1 it is
// on-policy TD(lambda). rho_{t-1} is the previous step's rho_t, kept by the
// learner; it only multiplies a trace emptied by gamma_t = 0 or
// reset_traces() at first, so its initial value does not matter.
//
//   horde::LearnerParams p{.alpha = 0.1, .rho_bar = 1.0, .c_bar = 1.0};
//   horde::VTraceLambda<double, horde::SparseTrace> vtrace(n, 1, p, {});
//   vtrace.update(transition, cumulant);
#ifndef HORDE_LEARNERS_VTRACE_LAMBDA_H_
#define HORDE_LEARNERS_VTRACE_LAMBDA_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class VTraceLambda final : public PredictionLearner<Real> {
 public:
  // Reads params.alpha, params.rho_bar and params.c_bar.
  VTraceLambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
               const TraceOptions& trace);

  void reset_traces() override {
    z_.clear();
    rho_tm1_ = 1.0;
  }
  std::string_view name() const override { return "vtrace"; }
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then z, rho_tm1.
  void visit_state(StateVisitor& v) override;

  const Trace& trace() const { return z_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;

  double alpha_, rho_bar_, c_bar_;
  Trace z_;
  double rho_tm1_ = 1.0;                            // rho_{t-1} of the previous step
  std::vector<double> v_t_, v_tp1_, delta_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_VTRACE_LAMBDA_H_
