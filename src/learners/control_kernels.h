// The kernels the control learners share, on top of kernels.h: action values
// over one view per action, the deterministic greedy rule, the bound on the
// weights an update can reach, and the instantiation macros.
//
// Internal to the learners: not a public header.
#ifndef HORDE_SRC_LEARNERS_CONTROL_KERNELS_H_
#define HORDE_SRC_LEARNERS_CONTROL_KERNELS_H_

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <span>

#include "horde/features/sparse_vector.h"
#include "horde/learners/weights.h"
#include "horde/traces/dense_trace.h"
#include "horde/traces/sparse_trace.h"
#include "horde/util/argmax.h"
#include "learners/kernels.h"

namespace horde::kernels {

// q[a] = w.phi[a] for every action a of a one-demon weight matrix.
// REQUIRES: w.n_demons() == 1; q has phi.size() entries.
template <typename Real>
void action_values(const WeightMatrix<Real>& w, std::span<const SparseView> phi, double* q) {
  for (std::size_t a = 0; a < phi.size(); ++a) dot(w, phi[a], q + a);
}

// max |w(i, 0)| over the features of phi[a] for every action a.
template <typename Real>
double max_abs_actions(const WeightMatrix<Real>& w, std::span<const SparseView> phi) {
  double m = 0.0;
  for (const SparseView& x : phi) m = std::max(m, max_abs(w, x));
  return m;
}

// max over every action's features at S_t and S_{t+1} and over the trace:
// every place an update of w can reach.
template <typename Real, typename Trace>
double max_abs_touched_actions(const WeightMatrix<Real>& w, const Trace& e,
                               std::span<const SparseView> phi_t,
                               std::span<const SparseView> phi_tp1) {
  return std::max({max_abs_actions(w, phi_t), max_abs_actions(w, phi_tp1), max_abs_trace(w, e)});
}

// The same over w and the second weights h, for the learners whose updates of
// both reach only those rows (GQ, Greedy-GQ).
template <typename Real, typename Trace>
double max_abs_touched_actions(const WeightMatrix<Real>& w, const WeightMatrix<Real>& h,
                               const Trace& e, std::span<const SparseView> phi_t,
                               std::span<const SparseView> phi_tp1) {
  return std::max(max_abs_touched_actions(w, e, phi_t, phi_tp1),
                  max_abs_touched_actions(h, e, phi_t, phi_tp1));
}

}  // namespace horde::kernels

// Every control learner with a trace is compiled for single and double
// precision weights and for sparse and dense traces.
#define HORDE_INSTANTIATE_CONTROL_LEARNER(Class)      \
  template class Class<float, ::horde::SparseTrace>;  \
  template class Class<double, ::horde::SparseTrace>; \
  template class Class<float, ::horde::DenseTrace>;   \
  template class Class<double, ::horde::DenseTrace>

// Every one-step control learner (no trace) for both precisions.
#define HORDE_INSTANTIATE_ONE_STEP_CONTROL_LEARNER(Class) \
  template class Class<float>;                            \
  template class Class<double>

#endif  // HORDE_SRC_LEARNERS_CONTROL_KERNELS_H_
