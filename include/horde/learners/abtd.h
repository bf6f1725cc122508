// ABTD(zeta): action-dependent bootstrapping for state values, the
// prediction variant of ABQ(zeta) without gradient corrections (Mahmood, Yu &
// Sutton 2017; thesis eq. 5.8). Instead of rho lambda the trace decays with
// nu pi = min(psi pi, pi / max(pi, mu)) <= 1: the importance ratio never
// multiplies the trace, which bounds the variance of the update.
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   psi     = 2 zeta psi0 + max(0, 2 zeta - 1) (psi_max - 2 psi0)
//   nu_t    = min(psi, 1 / max(pi_t, mu_t))
//   z_t     = gamma_t nu_{t-1} pi_{t-1} z_{t-1} + x_t
//   w      += alpha rho_t delta_t z_t
//
// pi_t = pi(A_t|S_t) and mu_t = b(A_t|S_t) come from Transition::pi_t and
// Transition::mu_t; rho_t from Transition::rho_t. psi0 and psi_max are
// properties of the task (Mahmood et al. 2017: psi0 = 1 / max_{s,a} max(pi, mu),
// psi_max = 1 / min_{s,a} max(pi, mu)).
//
//   horde::ABTD<double, horde::SparseTrace> abtd(
//       n, 1, {.alpha = 0.01, .zeta = 0.9, .psi0 = 1.0, .psi_max = 2.0}, horde::TraceOptions{});
//   abtd.update(transition, cumulant);
#ifndef HORDE_LEARNERS_ABTD_H_
#define HORDE_LEARNERS_ABTD_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class ABTD final : public PredictionLearner<Real> {
 public:
  // Reads params.alpha, params.zeta, params.psi0 and params.psi_max.
  // REQUIRES: 0 <= zeta <= 1; 0 < psi0 <= psi_max.
  ABTD(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
       const TraceOptions& trace);

  // Clears z and the stored nu_{t-1} pi_{t-1}.
  void reset_traces() override {
    z_.clear();
    nu_pi_tm1_ = 0.0;
  }
  std::string_view name() const override { return "abtd"; }
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then z, nu_pi_tm1.
  void visit_state(StateVisitor& v) override;

  const Trace& trace() const { return z_; }
  // psi = 2 zeta psi0 + max(0, 2 zeta - 1) (psi_max - 2 psi0).
  double psi() const { return psi_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;

  double alpha_;
  double psi_;
  Trace z_;
  double nu_pi_tm1_ = 0.0;                          // nu_{t-1} pi_{t-1}, from the previous update
  std::vector<double> v_t_, v_tp1_, delta_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_ABTD_H_
