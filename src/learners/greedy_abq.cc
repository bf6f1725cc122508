#include "horde/learners/greedy_abq.h"

#include <algorithm>
#include <cassert>

#include "horde/state/state_visitor.h"
#include "learners/control_kernels.h"

namespace horde {

template <typename Real, typename Trace>
GreedyABQ<Real, Trace>::GreedyABQ(std::size_t n_features, std::size_t n_actions,
                                  const LearnerParams& params, const TraceOptions& trace)
    : ControlLearner<Real>(n_features, n_actions),
      alpha_(params.alpha),
      // Mahmood et al. 2017: psi = 2 zeta psi0 + max(0, 2 zeta - 1) (psi_max - 2 psi0)
      psi_(2.0 * params.zeta * params.psi0 +
           std::max(0.0, 2.0 * params.zeta - 1.0) * (params.psi_max - 2.0 * params.psi0)),
      e_(n_features, trace) {}

template <typename Real, typename Trace>
void GreedyABQ<Real, Trace>::do_update(const ActionTransition& t, double cumulant,
                                       double terminal) {
  auto& w = this->w_;
  [[maybe_unused]] const std::size_t n_actions = this->n_actions_;
  assert(t.phi_t.size() == n_actions && t.a_t < n_actions);
  assert(t.phi_tp1.empty() || t.phi_tp1.size() == n_actions);
  assert(t.b_t > 0.0);

  // The greedy actions and delta_t, from the weights before the update.
  kernels::action_values(w, t.phi_t, this->q_t_.data());
  const std::size_t a_star_t = argmax(this->q_t_);
  double q_star_tp1 = 0.0;
  if (!t.phi_tp1.empty()) {
    kernels::action_values(w, t.phi_tp1, this->q_tp1_.data());
    q_star_tp1 = this->q_tp1_[argmax(this->q_tp1_)];
  }
  // Thesis eq. 5.11: delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w.phi(S_tp1, A*_tp1)
  //                            - w.phi(S_t, A_t)
  const double delta_t =
      cumulant + (1.0 - t.gamma_tp1) * terminal + t.gamma_tp1 * q_star_tp1 - this->q_t_[t.a_t];

  // e_t = gamma_t nu_t pi_t e_{t-1} + phi_t, nu_t = min(psi, 1 / max(pi_t, b_t))
  const double pi_t = t.a_t == a_star_t ? 1.0 : 0.0;
  const double nu_t = std::min(psi_, 1.0 / std::max(pi_t, t.b_t));
  e_.scale(t.gamma_t * nu_t * pi_t);
  e_.add(t.phi_t[t.a_t], 1.0);

  // w += alpha delta_t e_t
  const double c = alpha_ * delta_t;
  kernels::axpy_trace(w, e_, &c);
}

template <typename Real, typename Trace>
double GreedyABQ<Real, Trace>::max_abs_touched(const ActionTransition& t) const {
  return kernels::max_abs_touched_actions(this->w_, e_, t.phi_t, t.phi_tp1);
}

template <typename Real, typename Trace>
void GreedyABQ<Real, Trace>::visit_state(StateVisitor& v) {
  ControlLearner<Real>::visit_state(v);
  e_.visit_state(v, "e");
}

HORDE_INSTANTIATE_CONTROL_LEARNER(GreedyABQ);

}  // namespace horde
