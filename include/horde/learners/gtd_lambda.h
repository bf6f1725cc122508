// GTD(lambda), also called TDC(lambda): TD with a gradient correction that
// makes it follow the gradient of the MSPBE, and so converge off-policy
// (Sutton et al. 2009; Maei 2011; thesis eq. 5.1).
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   z_t     = rho_t (gamma_t lambda z_{t-1} + x_t)
//   w      += alpha   (delta_t z_t - gamma_{t+1} (1 - lambda) (z_t.h) x_{t+1})
//   h      += alpha_h (delta_t z_t - (h.x_t) x_t)
#ifndef HORDE_LEARNERS_GTD_LAMBDA_H_
#define HORDE_LEARNERS_GTD_LAMBDA_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/learners/second_weights.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class GTDLambda final : public WithSecondWeights<PredictionLearner, Real> {
 public:
  // Reads params.alpha and params.alpha_h.
  GTDLambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
            const TraceOptions& trace);

  void reset_traces() override { z_.clear(); }
  std::string_view name() const override { return "gtd"; }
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

#endif  // HORDE_LEARNERS_GTD_LAMBDA_H_
