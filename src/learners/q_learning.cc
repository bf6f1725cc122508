#include "horde/learners/q_learning.h"

#include <algorithm>
#include <cassert>

#include "horde/state/state_visitor.h"
#include "learners/control_kernels.h"

namespace horde {

template <typename Real>
QLearning<Real>::QLearning(std::size_t n_features, std::size_t n_actions,
                           const LearnerParams& params)
    : ControlLearner<Real>(n_features, n_actions), alpha_(params.alpha) {}

template <typename Real>
void QLearning<Real>::do_update(const ActionTransition& t, double cumulant, double terminal) {
  auto& w = this->w_;
  assert(t.phi_t.size() == this->n_actions_ && t.a_t < this->n_actions_);
  assert(t.phi_tp1.empty() || t.phi_tp1.size() == this->n_actions_);
  const SparseView phi_t = t.phi_t[t.a_t];

  // Thesis eq. 2.4: delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 max_a w.phi(S_tp1, a) - w.phi_t
  double q_t = 0.0;
  kernels::dot(w, phi_t, &q_t);
  double q_star_tp1 = 0.0;
  if (!t.phi_tp1.empty()) {
    kernels::action_values(w, t.phi_tp1, this->q_tp1_.data());
    q_star_tp1 = this->q_tp1_[argmax(this->q_tp1_)];
  }
  const double delta_t = cumulant + (1.0 - t.gamma_tp1) * terminal + t.gamma_tp1 * q_star_tp1 - q_t;

  // w += alpha delta_t phi_t
  const double c = alpha_ * delta_t;
  kernels::axpy(w, phi_t, &c);
}

template <typename Real>
double QLearning<Real>::max_abs_touched(const ActionTransition& t) const {
  return std::max(kernels::max_abs_actions(this->w_, t.phi_t),
                  kernels::max_abs_actions(this->w_, t.phi_tp1));
}

template <typename Real>
void QLearning<Real>::visit_state(StateVisitor& v) {
  ControlLearner<Real>::visit_state(v);
}

HORDE_INSTANTIATE_ONE_STEP_CONTROL_LEARNER(QLearning);

}  // namespace horde
