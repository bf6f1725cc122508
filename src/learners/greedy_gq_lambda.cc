#include "horde/learners/greedy_gq_lambda.h"

#include <algorithm>
#include <cassert>

#include "horde/state/state_visitor.h"
#include "learners/control_kernels.h"

namespace horde {

template <typename Real, typename Trace>
GreedyGQLambda<Real, Trace>::GreedyGQLambda(std::size_t n_features, std::size_t n_actions,
                                            const LearnerParams& params, const TraceOptions& trace)
    : WithSecondWeights<ControlLearner, Real>(n_features, n_actions),
      alpha_(params.alpha),
      alpha_h_(params.alpha_h),
      e_(n_features, trace) {}

template <typename Real, typename Trace>
void GreedyGQLambda<Real, Trace>::do_update(const ActionTransition& t, double cumulant,
                                            double terminal) {
  auto& w = this->w_;
  auto& h = this->h_;
  [[maybe_unused]] const std::size_t n_actions = this->n_actions_;
  assert(t.phi_t.size() == n_actions && t.a_t < n_actions);
  assert(t.phi_tp1.empty() || t.phi_tp1.size() == n_actions);
  assert(t.b_t > 0.0);
  const SparseView phi_t = t.phi_t[t.a_t];

  // The greedy actions at S_t and S_{t+1}, from the weights before the update.
  kernels::action_values(w, t.phi_t, this->q_t_.data());
  const std::size_t a_star_t = argmax(this->q_t_);
  const bool has_next = !t.phi_tp1.empty();
  std::size_t a_star_tp1 = 0;
  double q_star_tp1 = 0.0;
  if (has_next) {
    kernels::action_values(w, t.phi_tp1, this->q_tp1_.data());
    a_star_tp1 = argmax(this->q_tp1_);
    q_star_tp1 = this->q_tp1_[a_star_tp1];
  }

  // Thesis eq. 5.10: delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w.phibar_tp1 - w.phi_t,
  // phibar_tp1 = phi(S_tp1, A*_tp1).
  const double delta_t =
      cumulant + (1.0 - t.gamma_tp1) * terminal + t.gamma_tp1 * q_star_tp1 - this->q_t_[t.a_t];

  // e_t = phi_t + gamma_t lambda rho_t e_{t-1}, rho_t = 1[A_t = A*_t] / b(A_t|S_t)
  const double rho_t = t.a_t == a_star_t ? 1.0 / t.b_t : 0.0;
  e_.scale(t.gamma_t * t.lambda * rho_t);
  e_.add(phi_t, 1.0);

  // Both corrections use the old h.
  double h_e = 0.0, h_phi = 0.0;
  kernels::dot_trace(h, e_, &h_e);  // h.e_t
  kernels::dot(h, phi_t, &h_phi);   // h.phi_t

  // w += alpha (delta_t e_t - gamma_tp1 (1 - lambda) (h.e_t) phibar_tp1)
  double c = alpha_ * delta_t;
  kernels::axpy_trace(w, e_, &c);
  c = -alpha_ * t.gamma_tp1 * (1.0 - t.lambda) * h_e;
  if (has_next && c != 0.0) kernels::axpy(w, t.phi_tp1[a_star_tp1], &c);

  // h += alpha_h (delta_t e_t - (h.phi_t) phi_t)
  c = alpha_h_ * delta_t;
  kernels::axpy_trace(h, e_, &c);
  c = -alpha_h_ * h_phi;
  kernels::axpy(h, phi_t, &c);
}

template <typename Real, typename Trace>
double GreedyGQLambda<Real, Trace>::max_abs_touched(const ActionTransition& t) const {
  return kernels::max_abs_touched_actions(this->w_, this->h_, e_, t.phi_t, t.phi_tp1);
}

template <typename Real, typename Trace>
void GreedyGQLambda<Real, Trace>::visit_state(StateVisitor& v) {
  ControlLearner<Real>::visit_state(v);
  e_.visit_state(v, "e");
  this->visit_h(v);
}

HORDE_INSTANTIATE_CONTROL_LEARNER(GreedyGQLambda);

}  // namespace horde
