// The interface of every control learner: linear action values
// q(s, a) = w.phi(s, a) for one demon, learned from transitions S_t, A_t ->
// S_{t+1} that a behaviour policy b generated.
//
// Action features are passed per action, as one SparseView per action: the
// caller builds phi(s, a) however it likes (x(s) stacked in block a of a
// longer vector, shared features plus an action block, tiles of state and
// action together), and n_features() is the size of the weight vector those
// views index. The learner never assumes a layout.
//
// The greedy policy of every learner is deterministic: the action of largest
// q, the lowest action index among exact ties (greedy_action()). Learners
// whose target is greedy (Greedy-GQ, Q-learning, Watkins Q, Greedy-ABQ,
// Expected Sarsa's greedy part) use this same rule, at S_t and at S_{t+1},
// with the weights before the update.
//
//   auto learner = horde::make_control_learner<double>(spec, n, 2).value();
//   const horde::SparseView phi_t[] = {x_s0, x_s1}, phi_tp1[] = {xp_s0, xp_s1};
//   std::size_t a = learner->greedy_action(phi_t);
//   horde::ActionTransition t{.phi_t = phi_t, .a_t = a, .b_t = 0.9, .phi_tp1 = phi_tp1,
//                             .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5};
//   learner->update(t, 1.0);           // cumulant C_{t+1} = 1
//   double q[2];
//   learner->action_values(phi_tp1, q);  // q[a] = w.phi(S_{t+1}, a)
#ifndef HORDE_LEARNERS_CONTROL_LEARNER_H_
#define HORDE_LEARNERS_CONTROL_LEARNER_H_

#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

#include "horde/features/sparse_vector.h"
#include "horde/learners/learner_params.h"
#include "horde/learners/weights.h"

namespace horde {

// One step of experience, S_t, A_t -> S_{t+1}, as a control learner sees it.
// Names follow the papers; see transition.h for the episode convention (a
// step with gamma_tp1 = 0 ends an episode, the next one has gamma_t = 0).
struct ActionTransition {
  // phi(S_t, a) for every action a: n_actions views.
  std::span<const SparseView> phi_t{};
  // A_t, the action the behaviour took. REQUIRES: a_t < n_actions.
  std::size_t a_t = 0;
  // b(A_t|S_t), the behaviour's probability of A_t. REQUIRES: b_t > 0 for
  // the learners that read it (GQ, Greedy-GQ, Greedy-ABQ).
  double b_t = 1.0;
  // pi(A_t|S_t) for GQ(lambda), whose target policy the caller gives; the
  // learners with a greedy target compute it themselves and ignore this.
  double pi_t = 1.0;
  // phi(S_{t+1}, a) for every action a: n_actions views, which may all be
  // empty at termination; the whole span may also be empty there.
  std::span<const SparseView> phi_tp1{};
  // A_{t+1}, the next action the behaviour took (Sarsa only).
  std::size_t a_tp1 = 0;
  // pi(.|S_{t+1}), n_actions probabilities, for GQ(lambda). May be empty,
  // which means phibar_{t+1} = 0: allowed only when gamma_tp1 = 0.
  std::span<const double> pi_tp1{};
  double gamma_t = 0.0;    // gamma(S_t); 0 starts a new episode
  double gamma_tp1 = 0.0;  // gamma(S_{t+1}); 0 ends the episode
  double lambda = 0.0;     // this step's trace-decay parameter
};

class StateVisitor;  // horde/state/state_visitor.h

template <typename Real>
class ControlLearner {
 public:
  // REQUIRES: n_features > 0; n_actions > 0.
  ControlLearner(std::size_t n_features, std::size_t n_actions)
      : w_(n_features, 1), n_actions_(n_actions), q_t_(n_actions), q_tp1_(n_actions) {}
  virtual ~ControlLearner() = default;
  ControlLearner(const ControlLearner&) = delete;
  ControlLearner& operator=(const ControlLearner&) = delete;

  // Applies one transition with cumulant C_{t+1} = cumulant and terminal
  // pseudo-reward Z_{t+1} = terminal. Never allocates.
  // REQUIRES: t.phi_t.size() == n_actions(); t.phi_tp1.size() is
  // n_actions() or 0; every feature index < n_features(); t.a_t and
  // t.a_tp1 < n_actions().
  void update(const ActionTransition& t, double cumulant, double terminal = 0.0) {
    do_update(t, cumulant, terminal);
  }

  // Forgets traces and every other per-episode quantity; keeps the weights.
  virtual void reset_traces() = 0;

  // The canonical name (as `horde learn --algorithm` takes it).
  virtual std::string_view name() const = 0;

  // The largest |weight| (of w and, if present, h) over the features the last
  // update can have changed: those of phi(S_t, a) and phi(S_{t+1}, a) for
  // every a, and of the trace. The caller passes the same transition; used to
  // detect divergence in O(active) time.
  virtual double max_abs_touched(const ActionTransition& t) const = 0;

  // Shows every array of learning state to v, which saves or loads it
  // (horde/state/state_visitor.h): w here ("w"), and in each learner its trace and h.
  // Loading all of it into a learner made with the same spec and sizes makes
  // its next updates bit-identical to the saved one's. Overrides call this
  // first.
  virtual void visit_state(StateVisitor& v);

  // Whether this learner has second weights h.
  virtual bool has_h() const { return false; }
  // Writes h (n_features x 1). REQUIRES: has_h(); out.size() == n_features().
  virtual void copy_h(std::span<double> /*out*/) const {}
  // Sets h. REQUIRES: has_h(); in.size() == n_features().
  virtual void set_h(std::span<const double> /*in*/) {}

  std::size_t n_features() const { return w_.n_features(); }
  std::size_t n_actions() const { return n_actions_; }
  // The weights of q(s, a) = w.phi(s, a): an (n_features x 1) matrix.
  WeightMatrix<Real>& w() { return w_; }
  const WeightMatrix<Real>& w() const { return w_; }

  // q[a] = w.phi[a] for every action a.
  // REQUIRES: phi.size() == q.size() == n_actions().
  void action_values(std::span<const SparseView> phi, std::span<double> q) const;
  // The action of largest w.phi[a]; the lowest index wins exact ties (and a
  // NaN value never wins). REQUIRES: phi.size() == n_actions().
  std::size_t greedy_action(std::span<const SparseView> phi) const;

 protected:
  // The learner's update; see update().
  virtual void do_update(const ActionTransition& t, double cumulant, double terminal) = 0;

  WeightMatrix<Real> w_;  // (n_features x 1)
  std::size_t n_actions_;
  // Scratch for the learners, preallocated so that do_update never allocates.
  std::vector<double> q_t_;    // (n_actions): w.phi(S_t, a)
  std::vector<double> q_tp1_;  // (n_actions): w.phi(S_{t+1}, a)
};

}  // namespace horde

#endif  // HORDE_LEARNERS_CONTROL_LEARNER_H_
