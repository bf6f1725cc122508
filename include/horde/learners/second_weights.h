// Second weights h beside w, for the gradient-TD learners that keep h as a
// plain matrix: GTD, GTD2, HTD, proximal GTD and GTD2, true online GTD
// (prediction) and GQ, Greedy-GQ (control). Such a learner derives from
// WithSecondWeights<PredictionLearner, Real> or
// WithSecondWeights<ControlLearner, Real> instead of the interface itself,
// and has_h, copy_h, set_h and h() come with it: h has the shape of w,
// (n_features x n_demons) feature-major, one column for a control learner,
// and starts at zero. The learner shows h to a StateVisitor with visit_h(),
// where its documented state order puts it.
//
// PTD and TDRC store h scaled (h = s h_tilde) and keep their own copy_h and
// set_h; they derive from the interface directly.
//
//   template <typename Real, typename Trace>
//   class GTDLambda final : public WithSecondWeights<PredictionLearner, Real> { ... };
#ifndef HORDE_LEARNERS_SECOND_WEIGHTS_H_
#define HORDE_LEARNERS_SECOND_WEIGHTS_H_

#include <cstddef>
#include <span>

#include "horde/learners/weights.h"

namespace horde {

class StateVisitor;  // horde/state/state_visitor.h

// Learner is PredictionLearner or ControlLearner.
template <template <typename> class Learner, typename Real>
class WithSecondWeights : public Learner<Real> {
 public:
  bool has_h() const final { return true; }
  void copy_h(std::span<double> out) const final;
  void set_h(std::span<const double> in) final;

  WeightMatrix<Real>& h() { return h_; }
  const WeightMatrix<Real>& h() const { return h_; }

 protected:
  // `n` is the interface's second size: demons (prediction) or actions
  // (control).
  WithSecondWeights(std::size_t n_features, std::size_t n)
      : Learner<Real>(n_features, n), h_(n_features, this->w_.n_demons()) {}

  // Shows h to v, named "h".
  void visit_h(StateVisitor& v);

  WeightMatrix<Real> h_;  // the shape of w
};

}  // namespace horde

#endif  // HORDE_LEARNERS_SECOND_WEIGHTS_H_
