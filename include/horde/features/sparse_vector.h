// Sparse feature vectors: the currency between feature sets and learners.
//
// A feature vector x(s) is a list of (index, value) pairs. Tile coders produce
// binary vectors, where every listed index has value 1; that common case stores
// no values at all, so learners can skip a multiply per feature. Real-valued
// vectors (Baird's counterexample, light readings) list their values.
//
//   horde::SparseVector x(/*capacity=*/8);
//   x.push_back(3);            // binary: x[3] = 1
//   x.push_back(7, 0.5);       // becomes real-valued: x[7] = 0.5
//   horde::SparseView v = x;   // a non-owning view for learners
//   double s = v.dot(weights); // sum_i x_i w_i
//
// Indices in one vector are distinct; order carries no meaning.
#ifndef HORDE_FEATURES_SPARSE_VECTOR_H_
#define HORDE_FEATURES_SPARSE_VECTOR_H_

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace horde {

// The integer type of a feature index. 32 bits address 4e9 features, which is
// more than the memory of any machine horde runs on can hold weights for.
using FeatureIndex = std::uint32_t;

// A non-owning view of a sparse vector. When `values` is empty the vector is
// binary: each index has value 1.
struct SparseView {
  std::span<const FeatureIndex> indices;
  std::span<const double> values;  // empty, or one value per index

  bool binary() const { return values.empty(); }
  std::size_t size() const { return indices.size(); }
  bool empty() const { return indices.empty(); }
  // The value of the k-th listed entry (not of feature k).
  double value(std::size_t k) const { return values.empty() ? 1.0 : values[k]; }

  // Returns sum_i x_i w[i]. REQUIRES: every index < w.size().
  template <typename Real>
  double dot(std::span<const Real> w) const {
    double s = 0.0;
    if (binary()) {
      for (FeatureIndex i : indices) s += static_cast<double>(w[i]);
    } else {
      for (std::size_t k = 0; k < indices.size(); ++k)
        s += values[k] * static_cast<double>(w[indices[k]]);
    }
    return s;
  }

  // Returns sum_i x_i^2.
  double squared_norm() const;
  // Returns the largest index plus one, or 0 for an empty vector.
  std::size_t extent() const;
};

// An owning sparse vector with preallocated capacity. push_back never
// allocates while size() < capacity(), so a vector reused every step costs
// nothing after the first one.
class SparseVector {
 public:
  SparseVector() = default;
  explicit SparseVector(std::size_t capacity) { reserve(capacity); }

  void reserve(std::size_t capacity);
  // Empties the vector and marks it binary again; keeps the capacity.
  void clear() {
    indices_.clear();
    values_.clear();
    binary_ = true;
  }
  // Appends x[i] = 1.
  void push_back(FeatureIndex i);
  // Appends x[i] = v. The first non-unit value makes the vector real-valued.
  void push_back(FeatureIndex i, double v);

  std::size_t size() const { return indices_.size(); }
  std::size_t capacity() const { return indices_.capacity(); }
  bool empty() const { return indices_.empty(); }
  bool binary() const { return binary_; }
  std::span<const FeatureIndex> indices() const { return indices_; }

  SparseView view() const {
    return SparseView{indices_,
                      binary_ ? std::span<const double>{} : std::span<const double>{values_}};
  }
  operator SparseView() const { return view(); }  // NOLINT: a view is cheap

 private:
  std::vector<FeatureIndex> indices_;
  std::vector<double> values_;  // kept in step with indices_ once !binary_
  bool binary_ = true;
};

}  // namespace horde

#endif  // HORDE_FEATURES_SPARSE_VECTOR_H_
