// Greedy-ABQ(zeta): the action-dependent bootstrapping of ABQ(zeta) (Mahmood,
// Yu & Sutton 2017) with a greedy target and no gradient correction, as the
// thesis uses it for control (thesis eq. 5.11).
//
//   A*_t    = argmax_a w.phi(S_t, a),   A*_{t+1} = argmax_a w.phi(S_{t+1}, a)
//   pi_t    = 1 if A_t = A*_t, else 0
//   psi     = 2 zeta psi0 + max(0, 2 zeta - 1) (psi_max - 2 psi0)
//   nu_t    = min(psi, 1 / max(pi_t, b(A_t|S_t)))
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.phi(S_{t+1}, A*_{t+1})
//             - w.phi(S_t, A_t)
//   e_t     = gamma_t nu_t pi_t e_{t-1} + phi(S_t, A_t)
//   w      += alpha delta_t e_t
//
// nu_t pi_t takes the place of lambda rho_t, so the trace never grows by more
// than psi per step whatever b is; the transition's lambda is not read (zeta
// sets the bootstrapping). The argmaxes use the weights before the update,
// lowest index on ties. psi0 and psi_max are parameters of the task (Mahmood
// et al. take psi0 = 1 / max_{s,a} max(pi, b) and psi_max = 1 / min_{s,a}
// max(pi, b); with a greedy target psi0 = 1).
#ifndef HORDE_LEARNERS_GREEDY_ABQ_H_
#define HORDE_LEARNERS_GREEDY_ABQ_H_

#include "horde/learners/control_learner.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class GreedyABQ final : public ControlLearner<Real> {
 public:
  // Reads params.alpha, params.zeta, params.psi0 and params.psi_max.
  GreedyABQ(std::size_t n_features, std::size_t n_actions, const LearnerParams& params,
            const TraceOptions& trace);

  void reset_traces() override { e_.clear(); }
  std::string_view name() const override { return "greedy-abq"; }
  double max_abs_touched(const ActionTransition& t) const override;
  // The base's w, then e.
  void visit_state(StateVisitor& v) override;

  // psi = 2 zeta psi0 + max(0, 2 zeta - 1) (psi_max - 2 psi0).
  double psi() const { return psi_; }
  const Trace& trace() const { return e_; }

 private:
  void do_update(const ActionTransition& t, double cumulant, double terminal) override;

  double alpha_, psi_;
  Trace e_;
};

}  // namespace horde

#endif  // HORDE_LEARNERS_GREEDY_ABQ_H_
