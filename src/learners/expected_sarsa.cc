#include "horde/learners/expected_sarsa.h"

#include <algorithm>
#include <cassert>

#include "horde/state/state_visitor.h"
#include "learners/control_kernels.h"

namespace horde {

template <typename Real>
ExpectedSarsa<Real>::ExpectedSarsa(std::size_t n_features, std::size_t n_actions,
                                   const LearnerParams& params)
    : ControlLearner<Real>(n_features, n_actions), alpha_(params.alpha), epsilon_(params.epsilon) {}

template <typename Real>
void ExpectedSarsa<Real>::do_update(const ActionTransition& t, double cumulant, double terminal) {
  auto& w = this->w_;
  const std::size_t n_actions = this->n_actions_;
  assert(t.phi_t.size() == n_actions && t.a_t < n_actions);
  assert(t.phi_tp1.empty() || t.phi_tp1.size() == n_actions);
  const SparseView phi_t = t.phi_t[t.a_t];

  double q_t = 0.0;
  kernels::dot(w, phi_t, &q_t);
  // sum_a pi(a|S_tp1) w.phi(S_tp1, a) with pi epsilon-greedy in the old weights:
  // epsilon mean_a q(S_tp1, a) + (1 - epsilon) q(S_tp1, A*_tp1).
  double q_bar_tp1 = 0.0;
  if (!t.phi_tp1.empty()) {
    kernels::action_values(w, t.phi_tp1, this->q_tp1_.data());
    const std::size_t a_star_tp1 = argmax(this->q_tp1_);
    double sum = 0.0;
    for (std::size_t a = 0; a < n_actions; ++a) sum += this->q_tp1_[a];
    q_bar_tp1 = epsilon_ * sum / static_cast<double>(n_actions) +
                (1.0 - epsilon_) * this->q_tp1_[a_star_tp1];
  }
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 sum_a pi(a|S_tp1) q(S_tp1, a) - w.phi_t
  const double delta_t = cumulant + (1.0 - t.gamma_tp1) * terminal + t.gamma_tp1 * q_bar_tp1 - q_t;

  // w += alpha delta_t phi_t
  const double c = alpha_ * delta_t;
  kernels::axpy(w, phi_t, &c);
}

template <typename Real>
double ExpectedSarsa<Real>::max_abs_touched(const ActionTransition& t) const {
  return std::max(kernels::max_abs_actions(this->w_, t.phi_t),
                  kernels::max_abs_actions(this->w_, t.phi_tp1));
}

template <typename Real>
void ExpectedSarsa<Real>::visit_state(StateVisitor& v) {
  ControlLearner<Real>::visit_state(v);
}

HORDE_INSTANTIATE_ONE_STEP_CONTROL_LEARNER(ExpectedSarsa);

}  // namespace horde
