// Greedy-GQ(lambda): GQ(lambda) whose target is the greedy policy of its own
// weights, for off-policy control with gradient-TD stability (Maei et al.
// 2010; thesis eq. 5.10, with the correction term as in GQ(lambda)).
//
//   A*_{t+1} = argmax_a w.phi(S_{t+1}, a),   phibar_{t+1} = phi(S_{t+1}, A*_{t+1})
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.phibar_{t+1} - w.phi_t
//   rho_t   = 1 / b(A_t|S_t) if A_t = argmax_a w.phi(S_t, a), else 0
//   e_t     = phi_t + gamma_t lambda rho_t e_{t-1}
//   w      += alpha   (delta_t e_t - gamma_{t+1} (1 - lambda) (h.e_t) phibar_{t+1})
//   h      += alpha_h (delta_t e_t - (h.phi_t) phi_t)
//
// with phi_t = phi(S_t, A_t). Both argmaxes use the weights before the update
// and break ties at the lowest action index. The thesis prints (x_t.h) in the
// correction of w; that is GQ(lambda)'s (h.e_t) only at lambda = 0, and the
// gradient derivation (Maei et al. 2010) gives (h.e_t), which is used here.
#ifndef HORDE_LEARNERS_GREEDY_GQ_LAMBDA_H_
#define HORDE_LEARNERS_GREEDY_GQ_LAMBDA_H_

#include "horde/learners/control_learner.h"
#include "horde/learners/second_weights.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class GreedyGQLambda final : public WithSecondWeights<ControlLearner, Real> {
 public:
  // Reads params.alpha and params.alpha_h.
  GreedyGQLambda(std::size_t n_features, std::size_t n_actions, const LearnerParams& params,
                 const TraceOptions& trace);

  void reset_traces() override { e_.clear(); }
  std::string_view name() const override { return "greedy-gq"; }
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

#endif  // HORDE_LEARNERS_GREEDY_GQ_LAMBDA_H_
