// Checks shared by the hand-computed step tests of the thesis learners: the
// three-feature problems compare a learner's w (and h) after each step.
#ifndef HORDE_TESTS_LEARNERS_HAND_STEPS_H_
#define HORDE_TESTS_LEARNERS_HAND_STEPS_H_

#include <gtest/gtest.h>

#include <cstddef>
#include <type_traits>
#include <vector>

#include "horde/features/sparse_vector.h"
#include "horde/learners/learner_params.h"
#include "horde/traces/trace_options.h"
#include "support/test_util.h"

namespace horde::testing {

// The problem of the gradient learners' four steps by hand: alpha = 0.1,
// alpha_h = 0.2, a trace that keeps every non-zero entry, and three features
//   a = [1, 1, 0] (binary), b = [0, 0.5, 2] (real), c = [0, 0, 1] (binary).
struct HandStepProblem {
  LearnerParams params{.alpha = 0.1, .alpha_h = 0.2};
  TraceOptions trace{.threshold = 0.0};
  SparseVector a = Binary({0, 1}), b = Real({{1, 0.5}, {2, 2.0}}), c = Binary({2});
};

// Tolerance of a hand computation for the learner's weight precision.
template <typename L>
double Tolerance(L& l) {
  return std::is_same_v<decltype(l.w()(0, 0)), float&> ? 2e-6 : 1e-12;
}

// w after `step` equals the hand-computed w.
template <typename L>
void ExpectW(const L& l, const double (&w)[3], double tol, int step) {
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_NEAR(l.w()(i, 0), w[i], tol) << "w[" << i << "] after step " << step;
}

// w and h after `step` equal the hand-computed ones.
template <typename L>
void ExpectWH(const L& l, const double (&w)[3], const double (&h)[3], double tol, int step) {
  std::vector<double> h_out(3);
  l.copy_h(h_out);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(l.w()(i, 0), w[i], tol) << "w[" << i << "] after step " << step;
    EXPECT_NEAR(h_out[i], h[i], tol) << "h[" << i << "] after step " << step;
  }
}

}  // namespace horde::testing

#endif  // HORDE_TESTS_LEARNERS_HAND_STEPS_H_
