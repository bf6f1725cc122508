#include "horde/learners/watkins_q_lambda.h"

#include <cassert>

#include "horde/state/state_visitor.h"
#include "learners/control_kernels.h"

namespace horde {

template <typename Real, typename Trace>
WatkinsQLambda<Real, Trace>::WatkinsQLambda(std::size_t n_features, std::size_t n_actions,
                                            const LearnerParams& params, const TraceOptions& trace)
    : ControlLearner<Real>(n_features, n_actions), alpha_(params.alpha), e_(n_features, trace) {}

template <typename Real, typename Trace>
void WatkinsQLambda<Real, Trace>::do_update(const ActionTransition& t, double cumulant,
                                            double terminal) {
  auto& w = this->w_;
  [[maybe_unused]] const std::size_t n_actions = this->n_actions_;
  assert(t.phi_t.size() == n_actions && t.a_t < n_actions);
  assert(t.phi_tp1.empty() || t.phi_tp1.size() == n_actions);

  // (1) The greedy actions and delta_t, from the weights before the update.
  kernels::action_values(w, t.phi_t, this->q_t_.data());
  const std::size_t a_star_t = argmax(this->q_t_);
  double q_star_tp1 = 0.0;
  if (!t.phi_tp1.empty()) {
    kernels::action_values(w, t.phi_tp1, this->q_tp1_.data());
    q_star_tp1 = this->q_tp1_[argmax(this->q_tp1_)];
  }
  // delta_t = C + (1 - gamma_tp1) Z + gamma_tp1 max_a w.phi(S_tp1, a) - w.phi(S_t, A_t)
  const double delta_t =
      cumulant + (1.0 - t.gamma_tp1) * terminal + t.gamma_tp1 * q_star_tp1 - this->q_t_[t.a_t];

  // (2, 3) e_t = gamma_t lambda 1[A_t = A*_t] e_{t-1} + phi(S_t, A_t)
  const double greedy_t = t.a_t == a_star_t ? 1.0 : 0.0;
  e_.scale(t.gamma_t * t.lambda * greedy_t);
  e_.add(t.phi_t[t.a_t], 1.0);

  // (4) w += alpha delta_t e_t
  const double c = alpha_ * delta_t;
  kernels::axpy_trace(w, e_, &c);
}

template <typename Real, typename Trace>
double WatkinsQLambda<Real, Trace>::max_abs_touched(const ActionTransition& t) const {
  return kernels::max_abs_touched_actions(this->w_, e_, t.phi_t, t.phi_tp1);
}

template <typename Real, typename Trace>
void WatkinsQLambda<Real, Trace>::visit_state(StateVisitor& v) {
  ControlLearner<Real>::visit_state(v);
  e_.visit_state(v, "e");
}

HORDE_INSTANTIATE_CONTROL_LEARNER(WatkinsQLambda);

}  // namespace horde
