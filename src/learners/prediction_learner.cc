#include "horde/learners/prediction_learner.h"

#include <cassert>

#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {

template <typename Real>
void PredictionLearner<Real>::predict(SparseView x, std::span<double> out) const {
  assert(out.size() == w_.n_demons());
  kernels::dot(w_, x, out.data());
}

template <typename Real>
double PredictionLearner<Real>::value(SparseView x) const {
  assert(w_.n_demons() == 1);
  double v = 0.0;
  kernels::dot(w_, x, &v);
  return v;
}

template <typename Real>
void PredictionLearner<Real>::visit_state(StateVisitor& v) {
  v.visit("w", w_.data());
}

template class PredictionLearner<float>;
template class PredictionLearner<double>;

}  // namespace horde
