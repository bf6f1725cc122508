// The sparse linear-algebra kernels every learner is built from, over a
// feature-major WeightMatrix (n_features x K demons). Per active feature each
// kernel runs one contiguous loop over the K demons of the group.
//
// Internal to the learners: not a public header.
#ifndef HORDE_SRC_LEARNERS_KERNELS_H_
#define HORDE_SRC_LEARNERS_KERNELS_H_

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "horde/features/sparse_vector.h"
#include "horde/learners/weights.h"
#include "horde/traces/dense_trace.h"
#include "horde/traces/sparse_trace.h"

namespace horde::kernels {

// out[k] = sum_i x_i w(i, k).
template <typename Real>
void dot(const WeightMatrix<Real>& w, SparseView x, double* out) {
  const std::size_t K = w.n_demons();
  if (K == 1) {
    double s = 0.0;
    const Real* d = w.data().data();
    if (x.binary()) {
      for (FeatureIndex i : x.indices) s += static_cast<double>(d[i]);
    } else {
      for (std::size_t j = 0; j < x.size(); ++j)
        s += x.values[j] * static_cast<double>(d[x.indices[j]]);
    }
    out[0] = s;
    return;
  }
  std::fill(out, out + K, 0.0);
  for (std::size_t j = 0; j < x.size(); ++j) {
    const Real* r = w.row(x.indices[j]);
    const double v = x.value(j);
    for (std::size_t k = 0; k < K; ++k) out[k] += v * static_cast<double>(r[k]);
  }
}

// w(i, k) += c[k] * v for one feature i.
template <typename Real>
inline void axpy_row(WeightMatrix<Real>& w, FeatureIndex i, double v, const double* c) {
  const std::size_t K = w.n_demons();
  Real* r = w.row(i);
  for (std::size_t k = 0; k < K; ++k) r[k] += static_cast<Real>(c[k] * v);
}

// w(i, k) += c[k] * x_i.
template <typename Real>
void axpy(WeightMatrix<Real>& w, SparseView x, const double* c) {
  for (std::size_t j = 0; j < x.size(); ++j) axpy_row(w, x.indices[j], x.value(j), c);
}

// w(i, k) += c[k] * z_i over the entries of a trace.
template <typename Real, typename Trace>
void axpy_trace(WeightMatrix<Real>& w, const Trace& z, const double* c) {
  z.for_each([&](FeatureIndex i, double zi) { axpy_row(w, i, zi, c); });
}

// out[k] = sum_i z_i w(i, k) over the entries of a trace.
template <typename Real, typename Trace>
void dot_trace(const WeightMatrix<Real>& w, const Trace& z, double* out) {
  const std::size_t K = w.n_demons();
  std::fill(out, out + K, 0.0);
  z.for_each([&](FeatureIndex i, double zi) {
    const Real* r = w.row(i);
    for (std::size_t k = 0; k < K; ++k) out[k] += zi * static_cast<double>(r[k]);
  });
}

// The largest |r[k]| over one row; +infinity if any entry is NaN or
// infinite. Written on the bit patterns with the sign cleared: for IEEE
// floats these order like the magnitudes, NaN and infinity above every
// finite value, and an integer max reduction vectorises (the branchy
// floating-point version with isnan did not, and it dominated the engine's
// per-step profile).
template <typename Real>
inline double max_abs_row(const Real* r, std::size_t K) {
  if constexpr (sizeof(Real) == 4) {
    std::int32_t m = 0;
    for (std::size_t k = 0; k < K; ++k) {
      const std::int32_t b = std::bit_cast<std::int32_t>(r[k]) & 0x7fffffff;
      m = b > m ? b : m;
    }
    if (m >= 0x7f800000) return INFINITY;
    return static_cast<double>(std::bit_cast<float>(m));
  } else {
    std::int64_t m = 0;
    for (std::size_t k = 0; k < K; ++k) {
      const std::int64_t b = std::bit_cast<std::int64_t>(r[k]) & 0x7fffffffffffffffLL;
      m = b > m ? b : m;
    }
    if (m >= 0x7ff0000000000000LL) return INFINITY;
    return std::bit_cast<double>(m);
  }
}

// max_{i in x, k} |w(i, k)|; NaN propagates as +infinity.
template <typename Real>
double max_abs(const WeightMatrix<Real>& w, SparseView x) {
  const std::size_t K = w.n_demons();
  double m = 0.0;
  for (FeatureIndex i : x.indices) m = std::max(m, max_abs_row(w.row(i), K));
  return m;
}

// max |w(i, k)| over the entries of a trace.
template <typename Real, typename Trace>
double max_abs_trace(const WeightMatrix<Real>& w, const Trace& z) {
  const std::size_t K = w.n_demons();
  double m = 0.0;
  z.for_each([&](FeatureIndex i, double) { m = std::max(m, max_abs_row(w.row(i), K)); });
  return m;
}

// max over x_t, x_tp1 and the trace: every place an update of w can reach.
template <typename Real, typename Trace>
double max_abs_touched(const WeightMatrix<Real>& w, const Trace& z, SparseView x_t,
                       SparseView x_tp1) {
  return std::max({max_abs(w, x_t), max_abs(w, x_tp1), max_abs_trace(w, z)});
}

// The same over w and the second weights h, for the learners whose updates of
// both reach only x_t, x_tp1 and the trace z.
template <typename Real, typename Trace>
double max_abs_touched(const WeightMatrix<Real>& w, const WeightMatrix<Real>& h, const Trace& z,
                       SparseView x_t, SparseView x_tp1) {
  return std::max(max_abs_touched(w, z, x_t, x_tp1), max_abs_touched(h, z, x_t, x_tp1));
}

}  // namespace horde::kernels

namespace horde::kernels {

// The TD errors of a group, from values computed with the weights before the
// update: delta[k] = C[k] + (1 - gamma_tp1) Z[k] + gamma_tp1 v_tp1[k] - v_t[k].
inline void td_errors(std::span<const double> cumulant, std::span<const double> terminal,
                      double gamma_tp1, const double* v_t, const double* v_tp1, double* delta) {
  const std::size_t K = cumulant.size();
  for (std::size_t k = 0; k < K; ++k)
    delta[k] = cumulant[k] + (1.0 - gamma_tp1) * terminal[k] + gamma_tp1 * v_tp1[k] - v_t[k];
}

// Returns x.y for two sparse vectors in O(non-zeros): scatters x into
// `scatter` (all zero on entry, n_features long), gathers y, and zeroes
// `scatter` again.
inline double sparse_dot(SparseView x, SparseView y, std::vector<double>& scatter) {
  for (std::size_t j = 0; j < x.size(); ++j) scatter[x.indices[j]] = x.value(j);
  double s = 0.0;
  for (std::size_t j = 0; j < y.size(); ++j) s += y.value(j) * scatter[y.indices[j]];
  for (FeatureIndex i : x.indices) scatter[i] = 0.0;
  return s;
}

// Returns z.z over the entries of a trace.
template <typename Trace>
double trace_squared_norm(const Trace& z) {
  double s = 0.0;
  z.for_each([&](FeatureIndex, double zi) { s += zi * zi; });
  return s;
}

// out = m as doubles, feature-major. REQUIRES: out.size() == n_features * n_demons.
template <typename Real>
void copy_matrix(const WeightMatrix<Real>& m, std::span<double> out) {
  auto d = m.data();
  for (std::size_t j = 0; j < d.size(); ++j) out[j] = static_cast<double>(d[j]);
}

// m = in. REQUIRES: in.size() == n_features * n_demons.
template <typename Real>
void set_matrix(WeightMatrix<Real>& m, std::span<const double> in) {
  auto d = m.data();
  for (std::size_t j = 0; j < d.size(); ++j) d[j] = static_cast<Real>(in[j]);
}

}  // namespace horde::kernels

// Every prediction learner is compiled for single and double precision
// weights and for sparse and dense traces.
#define HORDE_INSTANTIATE_PREDICTION_LEARNER(Class)   \
  template class Class<float, ::horde::SparseTrace>;  \
  template class Class<double, ::horde::SparseTrace>; \
  template class Class<float, ::horde::DenseTrace>;   \
  template class Class<double, ::horde::DenseTrace>

#endif  // HORDE_SRC_LEARNERS_KERNELS_H_
