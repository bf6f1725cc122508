#include "horde/learners/gq_lambda.h"

#include <algorithm>
#include <cassert>

#include "horde/state/state_visitor.h"
#include "learners/control_kernels.h"

namespace horde {

template <typename Real, typename Trace>
GQLambda<Real, Trace>::GQLambda(std::size_t n_features, std::size_t n_actions,
                                const LearnerParams& params, const TraceOptions& trace)
    : WithSecondWeights<ControlLearner, Real>(n_features, n_actions),
      alpha_(params.alpha),
      alpha_h_(params.alpha_h),
      e_(n_features, trace) {}

template <typename Real, typename Trace>
void GQLambda<Real, Trace>::do_update(const ActionTransition& t, double cumulant, double terminal) {
  auto& w = this->w_;
  auto& h = this->h_;
  const std::size_t n_actions = this->n_actions_;
  assert(t.phi_t.size() == n_actions && t.a_t < n_actions);
  assert(t.phi_tp1.empty() || t.phi_tp1.size() == n_actions);
  assert(t.pi_tp1.empty() || t.pi_tp1.size() == n_actions);
  assert(!t.pi_tp1.empty() || t.gamma_tp1 == 0.0);
  assert(t.b_t > 0.0);
  // The target's terms are skipped when there is no next state to weigh.
  const bool has_next = !t.phi_tp1.empty() && !t.pi_tp1.empty();
  const SparseView phi_t = t.phi_t[t.a_t];

  // Horde section 4: delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w.phibar_tp1 - w.phi_t,
  // with w.phibar_tp1 = sum_a pi(a|S_tp1) w.phi(S_tp1, a).
  double q_t = 0.0;
  kernels::dot(w, phi_t, &q_t);
  double q_bar_tp1 = 0.0;
  if (has_next) {
    for (std::size_t a = 0; a < n_actions; ++a) {
      if (t.pi_tp1[a] == 0.0) continue;
      double q = 0.0;
      kernels::dot(w, t.phi_tp1[a], &q);
      q_bar_tp1 += t.pi_tp1[a] * q;
    }
  }
  const double delta_t = cumulant + (1.0 - t.gamma_tp1) * terminal + t.gamma_tp1 * q_bar_tp1 - q_t;

  // e_t = phi_t + gamma_t lambda rho_t e_{t-1}, rho_t = pi(A_t|S_t) / b(A_t|S_t)
  const double rho_t = t.pi_t / t.b_t;
  e_.scale(t.gamma_t * t.lambda * rho_t);
  e_.add(phi_t, 1.0);

  // Both corrections use the old h.
  double h_e = 0.0, h_phi = 0.0;
  kernels::dot_trace(h, e_, &h_e);  // h.e_t
  kernels::dot(h, phi_t, &h_phi);   // h.phi_t

  // w += alpha (delta_t e_t - gamma_tp1 (1 - lambda) (h.e_t) phibar_tp1)
  double c = alpha_ * delta_t;
  kernels::axpy_trace(w, e_, &c);
  const double c_bar = -alpha_ * t.gamma_tp1 * (1.0 - t.lambda) * h_e;
  if (has_next && c_bar != 0.0) {
    for (std::size_t a = 0; a < n_actions; ++a) {
      if (t.pi_tp1[a] == 0.0) continue;
      c = c_bar * t.pi_tp1[a];
      kernels::axpy(w, t.phi_tp1[a], &c);
    }
  }

  // h += alpha_h (delta_t e_t - (h.phi_t) phi_t)
  c = alpha_h_ * delta_t;
  kernels::axpy_trace(h, e_, &c);
  c = -alpha_h_ * h_phi;
  kernels::axpy(h, phi_t, &c);
}

template <typename Real, typename Trace>
double GQLambda<Real, Trace>::max_abs_touched(const ActionTransition& t) const {
  return kernels::max_abs_touched_actions(this->w_, this->h_, e_, t.phi_t, t.phi_tp1);
}

template <typename Real, typename Trace>
void GQLambda<Real, Trace>::visit_state(StateVisitor& v) {
  ControlLearner<Real>::visit_state(v);
  e_.visit_state(v, "e");
  this->visit_h(v);
}

HORDE_INSTANTIATE_CONTROL_LEARNER(GQLambda);

}  // namespace horde
