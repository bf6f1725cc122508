// The interface of every prediction learner: linear state values v(s) = w.x(s)
// for a group of demons that share features, target policy, continuation and
// lambda, and differ only in cumulant and terminal pseudo-reward.
//
// One virtual call per group per step; inside, each learner runs its update
// over the sparse features and trace with no allocation and no further
// dispatch. A single demon is a group of one.
//
//   auto learner = horde::make_prediction_learner<double>(spec, n, 1).value();
//   horde::Transition t{.x_t = x, .x_tp1 = xp, .gamma_t = 0.9, .gamma_tp1 = 0.9,
//                       .lambda = 0.9, .rho_t = 1.0};
//   learner->update(t, 1.0);          // cumulant C_{t+1} = 1
//   double v = learner->value(xp);    // w.x(S_{t+1})
#ifndef HORDE_LEARNERS_PREDICTION_LEARNER_H_
#define HORDE_LEARNERS_PREDICTION_LEARNER_H_

#include <span>
#include <string_view>
#include <vector>

#include "horde/learners/learner_params.h"
#include "horde/learners/transition.h"
#include "horde/learners/weights.h"

namespace horde {

class StateVisitor;  // horde/state/state_visitor.h

template <typename Real>
class PredictionLearner {
 public:
  PredictionLearner(std::size_t n_features, std::size_t n_demons) : w_(n_features, n_demons) {}
  virtual ~PredictionLearner() = default;
  PredictionLearner(const PredictionLearner&) = delete;
  PredictionLearner& operator=(const PredictionLearner&) = delete;

  // Applies one transition to every demon of the group, with demon k's
  // cumulant C_{t+1} = cumulant[k] and terminal pseudo-reward Z_{t+1} =
  // terminal[k]. REQUIRES: both spans have n_demons() entries; every feature
  // index < n_features().
  void update(const Transition& t, std::span<const double> cumulant,
              std::span<const double> terminal) {
    do_update(t, cumulant, terminal);
  }

  // Single-demon convenience. REQUIRES: n_demons() == 1.
  void update(const Transition& t, double cumulant, double terminal = 0.0) {
    update(t, std::span<const double>(&cumulant, 1), std::span<const double>(&terminal, 1));
  }

  // Forgets traces and every other per-episode quantity; keeps the weights.
  virtual void reset_traces() = 0;

  // The canonical name (as `horde learn --algorithm` takes it).
  virtual std::string_view name() const = 0;

  // The largest |weight| (of w and, if present, h) over the features the last
  // update can have changed: those of x_t, x_tp1 and the traces. The caller
  // passes the same transition; used to detect divergence in O(active) time.
  virtual double max_abs_touched(const Transition& t) const = 0;

  // Shows every array of learning state to v, which saves or loads it
  // (horde/state/state_visitor.h): w here ("w"), and in each learner everything that one
  // update leaves for the next (traces, h, follow-on traces, previous ratios,
  // scale factors). Loading all of it into a learner made with the same spec
  // and sizes makes its next updates bit-identical to the saved one's.
  // Overrides call this first.
  virtual void visit_state(StateVisitor& v);

  // Whether this learner has second weights h.
  virtual bool has_h() const { return false; }
  // Writes h as an (n_features x n_demons) feature-major matrix.
  // REQUIRES: has_h(); out.size() == n_features() * n_demons().
  virtual void copy_h(std::span<double> /*out*/) const {}
  // Sets h. REQUIRES: has_h(); same shape as copy_h.
  virtual void set_h(std::span<const double> /*in*/) {}

  std::size_t n_features() const { return w_.n_features(); }
  std::size_t n_demons() const { return w_.n_demons(); }
  WeightMatrix<Real>& w() { return w_; }
  const WeightMatrix<Real>& w() const { return w_; }

  // out[k] = w_k.x for every demon k. REQUIRES: out.size() == n_demons().
  void predict(SparseView x, std::span<double> out) const;
  // w.x for a group of one. REQUIRES: n_demons() == 1.
  double value(SparseView x) const;

 protected:
  // The learner's update; see update(). Called once per group per step.
  virtual void do_update(const Transition& t, std::span<const double> cumulant,
                         std::span<const double> terminal) = 0;

  WeightMatrix<Real> w_;  // (n_features x n_demons)
};

}  // namespace horde

#endif  // HORDE_LEARNERS_PREDICTION_LEARNER_H_
