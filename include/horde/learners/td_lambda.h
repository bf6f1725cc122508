// Off-policy TD(lambda) with accumulating traces (Sutton & Barto 2018, 12.9;
// thesis eq. 2.x and chapter 5). The baseline every other learner is held
// against; off-policy it can diverge (Baird's counterexample).
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   z_t     = rho_t (gamma_t lambda z_{t-1} + x_t)
//   w      += alpha delta_t z_t
#ifndef HORDE_LEARNERS_TD_LAMBDA_H_
#define HORDE_LEARNERS_TD_LAMBDA_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class TDLambda final : public PredictionLearner<Real> {
 public:
  // Reads params.alpha.
  TDLambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
           const TraceOptions& trace);

  void reset_traces() override { z_.clear(); }
  std::string_view name() const override { return "td"; }
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then z.
  void visit_state(StateVisitor& v) override;

  const Trace& trace() const { return z_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;

  double alpha_;
  Trace z_;
  std::vector<double> v_t_, v_tp1_, delta_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_TD_LAMBDA_H_
