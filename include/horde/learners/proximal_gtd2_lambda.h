// Proximal GTD2(lambda): GTD2(lambda) with an extragradient ("mirror-prox")
// half step (Mahadevan et al. 2014; Liu et al. 2015; thesis eq. 5.5). Same
// pattern as proximal GTD(lambda): a GTD2(lambda) half step gives (w_mid,
// h_mid), the TD error is recomputed with w_mid, and the full step is taken
// from the old (w, h) with delta_mid and h_mid.
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   z_t     = rho_t (gamma_t lambda z_{t-1} + x_t)
//   h_mid   = h + alpha_h (delta_t z_t - (x_t.h) x_t)
//   w_mid   = w + alpha   ((x_t.h) x_t - gamma_{t+1} (1 - lambda) (z_t.h) x_{t+1})
//   delta_mid = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w_mid.x_{t+1} - w_mid.x_t
//   w      += alpha   ((h_mid.x_t) x_t - gamma_{t+1} (1 - lambda) (z_t.h_mid) x_{t+1})
//   h      += alpha_h (delta_mid z_t - (x_t.h_mid) x_t)
//
// As in proximal GTD(lambda) the half-step weights are never stored; their
// dot products are computed exactly from the old weights in O(non-zeros).
//
//   horde::ProximalGTD2Lambda<double, horde::SparseTrace> pgtd2(
//       n, 1, {.alpha = 0.01, .alpha_h = 0.1}, horde::TraceOptions{});
//   pgtd2.update(transition, cumulant);
#ifndef HORDE_LEARNERS_PROXIMAL_GTD2_LAMBDA_H_
#define HORDE_LEARNERS_PROXIMAL_GTD2_LAMBDA_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/learners/second_weights.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class ProximalGTD2Lambda final : public WithSecondWeights<PredictionLearner, Real> {
 public:
  // Reads params.alpha and params.alpha_h.
  ProximalGTD2Lambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
                     const TraceOptions& trace);

  void reset_traces() override { z_.clear(); }
  std::string_view name() const override { return "pgtd2"; }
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

#endif  // HORDE_LEARNERS_PROXIMAL_GTD2_LAMBDA_H_
