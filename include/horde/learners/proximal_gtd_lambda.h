// Proximal GTD(lambda): GTD(lambda) with an extragradient ("mirror-prox")
// half step for acceleration (Mahadevan et al. 2014; Liu et al. 2015;
// thesis eq. 5.4). A GTD(lambda) step from (w, h) gives the half-step weights
// (w_mid, h_mid); the TD error is recomputed with w_mid; the full step is then
// taken from the old (w, h) with delta_mid and h_mid.
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   z_t     = rho_t (gamma_t lambda z_{t-1} + x_t)
//   h_mid   = h + alpha_h (delta_t z_t - (x_t.h) x_t)
//   w_mid   = w + alpha   (delta_t z_t - gamma_{t+1} (1 - lambda) (z_t.h) x_{t+1})
//   delta_mid = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w_mid.x_{t+1} - w_mid.x_t
//   w      += alpha   (delta_mid z_t - gamma_{t+1} (1 - lambda) (z_t.h_mid) x_{t+1})
//   h      += alpha_h (delta_mid z_t - (x_t.h_mid) x_t)
//
// The half-step weights are never stored: the four dot products the full step
// needs (w_mid.x_t, w_mid.x_{t+1}, z_t.h_mid, x_t.h_mid) are computed exactly
// from the old weights, so a step costs O(non-zeros of x_t, x_{t+1} and z_t).
//
//   horde::ProximalGTDLambda<double, horde::SparseTrace> pgtd(
//       n, 1, {.alpha = 0.01, .alpha_h = 0.1}, horde::TraceOptions{});
//   pgtd.update(transition, cumulant);
#ifndef HORDE_LEARNERS_PROXIMAL_GTD_LAMBDA_H_
#define HORDE_LEARNERS_PROXIMAL_GTD_LAMBDA_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/learners/second_weights.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class ProximalGTDLambda final : public WithSecondWeights<PredictionLearner, Real> {
 public:
  // Reads params.alpha and params.alpha_h.
  ProximalGTDLambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
                    const TraceOptions& trace);

  void reset_traces() override { z_.clear(); }
  std::string_view name() const override { return "pgtd"; }
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then z, h (scatter_ is all zero between updates: not state).
  void visit_state(StateVisitor& v) override;

  const Trace& trace() const { return z_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;

  double alpha_, alpha_h_;
  Trace z_;
  std::vector<double> scatter_;  // (n_features) all zero between calls: x_t.x_tp1 scratch
  std::vector<double> v_t_, v_tp1_, delta_, zh_, hx_;       // (n_demons) scratch
  std::vector<double> delta_mid_, zh_mid_, hx_mid_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_PROXIMAL_GTD_LAMBDA_H_
