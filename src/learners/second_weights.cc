#include "horde/learners/second_weights.h"

#include "horde/learners/control_learner.h"
#include "horde/learners/prediction_learner.h"
#include "horde/state/state_visitor.h"
#include "learners/kernels.h"

namespace horde {

template <template <typename> class Learner, typename Real>
void WithSecondWeights<Learner, Real>::copy_h(std::span<double> out) const {
  kernels::copy_matrix(h_, out);
}

template <template <typename> class Learner, typename Real>
void WithSecondWeights<Learner, Real>::set_h(std::span<const double> in) {
  kernels::set_matrix(h_, in);
}

template <template <typename> class Learner, typename Real>
void WithSecondWeights<Learner, Real>::visit_h(StateVisitor& v) {
  v.visit("h", h_.data());
}

template class WithSecondWeights<PredictionLearner, float>;
template class WithSecondWeights<PredictionLearner, double>;
template class WithSecondWeights<ControlLearner, float>;
template class WithSecondWeights<ControlLearner, double>;

}  // namespace horde
