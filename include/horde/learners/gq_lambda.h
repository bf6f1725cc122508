// GQ(lambda): gradient-TD for action values with a given target policy pi,
// the learner of every demon in the Horde paper (Sutton et al. 2011, section
// 4; Maei & Sutton 2010). Converges off-policy with linear features.
//
//   phibar_{t+1} = sum_a pi(a|S_{t+1}) phi(S_{t+1}, a)
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.phibar_{t+1} - w.phi_t
//   e_t     = phi_t + gamma_t lambda rho_t e_{t-1},   rho_t = pi(A_t|S_t) / b(A_t|S_t)
//   w      += alpha   (delta_t e_t - gamma_{t+1} (1 - lambda) (h.e_t) phibar_{t+1})
//   h      += alpha_h (delta_t e_t - (h.phi_t) phi_t)
//
// with phi_t = phi(S_t, A_t). The ratio of the action just taken multiplies
// the old trace: q(S_t, A_t) needs no correction for A_t itself. The caller
// gives pi_t = pi(A_t|S_t), b_t and pi(.|S_{t+1}) in the transition.
#ifndef HORDE_LEARNERS_GQ_LAMBDA_H_
#define HORDE_LEARNERS_GQ_LAMBDA_H_

#include "horde/learners/control_learner.h"
#include "horde/learners/second_weights.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class GQLambda final : public WithSecondWeights<ControlLearner, Real> {
 public:
  // Reads params.alpha and params.alpha_h.
  GQLambda(std::size_t n_features, std::size_t n_actions, const LearnerParams& params,
           const TraceOptions& trace);

  void reset_traces() override { e_.clear(); }
  std::string_view name() const override { return "gq"; }
  double max_abs_touched(const ActionTransition& t) const override;
  // The base's w, then e, h.
  void visit_state(StateVisitor& v) override;

  const Trace& trace() const { return e_; }

 private:
  void do_update(const ActionTransition& t, double cumulant, double terminal) override;

  double alpha_, alpha_h_;
  Trace e_;
};

}  // namespace horde

#endif  // HORDE_LEARNERS_GQ_LAMBDA_H_
