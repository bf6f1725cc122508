// GTD2(lambda): a gradient-TD learner that, like GTD(lambda), follows the
// gradient of the MSPBE and so converges off-policy, but estimates that
// gradient differently: w moves only through the second weights h
// (Sutton et al. 2009; Maei 2011; thesis eq. 5.2).
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   z_t     = rho_t (gamma_t lambda z_{t-1} + x_t)
//   w      += alpha   ((h.x_t) x_t - gamma_{t+1} (1 - lambda) (z_t.h) x_{t+1})
//   h      += alpha_h (delta_t z_t - (h.x_t) x_t)
//
//   horde::GTD2Lambda<double, horde::SparseTrace> gtd2(n, 1, {.alpha = 0.01, .alpha_h = 0.1},
//                                                      horde::TraceOptions{});
//   gtd2.update(transition, cumulant);
#ifndef HORDE_LEARNERS_GTD2_LAMBDA_H_
#define HORDE_LEARNERS_GTD2_LAMBDA_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/learners/second_weights.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class GTD2Lambda final : public WithSecondWeights<PredictionLearner, Real> {
 public:
  // Reads params.alpha and params.alpha_h.
  GTD2Lambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
             const TraceOptions& trace);

  void reset_traces() override { z_.clear(); }
  std::string_view name() const override { return "gtd2"; }
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then z, h.
  void visit_state(StateVisitor& v) override;

  const Trace& trace() const { return z_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;

  double alpha_, alpha_h_;
  Trace z_;
  std::vector<double> v_t_, v_tp1_, delta_, zh_, hx_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_GTD2_LAMBDA_H_
