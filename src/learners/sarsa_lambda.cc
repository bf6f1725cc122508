#include "horde/learners/sarsa_lambda.h"

#include <cassert>

#include "horde/state/state_visitor.h"
#include "learners/control_kernels.h"

namespace horde {

template <typename Real, typename Trace>
SarsaLambda<Real, Trace>::SarsaLambda(std::size_t n_features, std::size_t n_actions,
                                      const LearnerParams& params, const TraceOptions& trace)
    : ControlLearner<Real>(n_features, n_actions), alpha_(params.alpha), e_(n_features, trace) {}

template <typename Real, typename Trace>
void SarsaLambda<Real, Trace>::do_update(const ActionTransition& t, double cumulant,
                                         double terminal) {
  auto& w = this->w_;
  assert(t.phi_t.size() == this->n_actions_ && t.a_t < this->n_actions_);
  assert(t.phi_tp1.empty() || (t.phi_tp1.size() == this->n_actions_ && t.a_tp1 < this->n_actions_));
  const SparseView phi_t = t.phi_t[t.a_t];

  // Sutton & Barto 2018, 12.7:
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 w.phi(S_tp1, A_tp1) - w.phi(S_t, A_t)
  double q_t = 0.0, q_tp1 = 0.0;
  kernels::dot(w, phi_t, &q_t);
  if (!t.phi_tp1.empty()) kernels::dot(w, t.phi_tp1[t.a_tp1], &q_tp1);
  const double delta_t = cumulant + (1.0 - t.gamma_tp1) * terminal + t.gamma_tp1 * q_tp1 - q_t;

  // e_t = gamma_t lambda e_{t-1} + phi_t
  e_.scale(t.gamma_t * t.lambda);
  e_.add(phi_t, 1.0);

  // w += alpha delta_t e_t
  const double c = alpha_ * delta_t;
  kernels::axpy_trace(w, e_, &c);
}

template <typename Real, typename Trace>
double SarsaLambda<Real, Trace>::max_abs_touched(const ActionTransition& t) const {
  return kernels::max_abs_touched_actions(this->w_, e_, t.phi_t, t.phi_tp1);
}

template <typename Real, typename Trace>
void SarsaLambda<Real, Trace>::visit_state(StateVisitor& v) {
  ControlLearner<Real>::visit_state(v);
  e_.visit_state(v, "e");
}

HORDE_INSTANTIATE_CONTROL_LEARNER(SarsaLambda);

}  // namespace horde
