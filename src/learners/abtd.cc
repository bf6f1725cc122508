#include "horde/learners/abtd.h"

#include <algorithm>

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {

template <typename Real, typename Trace>
ABTD<Real, Trace>::ABTD(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
                        const TraceOptions& trace)
    : PredictionLearner<Real>(n_features, n_demons),
      alpha_(params.alpha),
      // psi = 2 zeta psi0 + max(0, 2 zeta - 1) (psi_max - 2 psi0)   (Mahmood et al. 2017)
      psi_(2.0 * params.zeta * params.psi0 +
           std::max(0.0, 2.0 * params.zeta - 1.0) * (params.psi_max - 2.0 * params.psi0)),
      z_(n_features, trace),
      v_t_(n_demons),
      v_tp1_(n_demons),
      delta_(n_demons),
      coef_(n_demons) {}

template <typename Real, typename Trace>
void ABTD<Real, Trace>::do_update(const Transition& t, std::span<const double> cumulant,
                                  std::span<const double> terminal) {
  auto& w = this->w_;
  const std::size_t K = w.n_demons();
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w.x_tp1 - w.x_t   (thesis eq. 5.8)
  kernels::dot(w, t.x_t, v_t_.data());
  kernels::dot(w, t.x_tp1, v_tp1_.data());
  kernels::td_errors(cumulant, terminal, t.gamma_tp1, v_t_.data(), v_tp1_.data(), delta_.data());
  // z_t = gamma_t nu_{t-1} pi_{t-1} z_{t-1} + x_t   (thesis eq. 5.8)
  z_.scale(t.gamma_t * nu_pi_tm1_);
  z_.add(t.x_t, 1.0);
  // w += alpha rho_t delta_t z_t   (thesis eq. 5.8, rho_t folded into delta_t there)
  for (std::size_t k = 0; k < K; ++k) coef_[k] = alpha_ * t.rho_t * delta_[k];
  kernels::axpy_trace(w, z_, coef_.data());
  // nu_t = min(psi, 1 / max(pi_t, mu_t))   (Mahmood et al. 2017; docs/learners.md)
  const double nu_t = std::min(psi_, 1.0 / std::max(t.pi_t, t.mu_t));
  nu_pi_tm1_ = nu_t * t.pi_t;
}

template <typename Real, typename Trace>
double ABTD<Real, Trace>::max_abs_touched(const Transition& t) const {
  return kernels::max_abs_touched(this->w_, z_, t.x_t, t.x_tp1);
}

template <typename Real, typename Trace>
void ABTD<Real, Trace>::visit_state(StateVisitor& v) {
  PredictionLearner<Real>::visit_state(v);
  z_.visit_state(v, "z");
  v.visit("nu_pi_tm1", nu_pi_tm1_);
}

HORDE_INSTANTIATE_PREDICTION_LEARNER(ABTD);

}  // namespace horde
