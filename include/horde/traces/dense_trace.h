// A dense eligibility trace: one double per feature, exact.
//
// Every decay touches all n entries, so use it only for small feature spaces
// (the random MDPs and counterexamples of the tests, small robots). It has the
// same interface as SparseTrace, so a learner works with either.
#ifndef HORDE_TRACES_DENSE_TRACE_H_
#define HORDE_TRACES_DENSE_TRACE_H_

#include <span>
#include <string_view>
#include <vector>

#include "horde/features/sparse_vector.h"
#include "horde/traces/trace_options.h"

namespace horde {

class StateVisitor;

class DenseTrace {
 public:
  DenseTrace(std::size_t n_features, const TraceOptions& options);

  void clear();
  void scale(double f);
  void add(SparseView x, double c);
  double dot(SparseView x) const;
  double value(FeatureIndex i) const { return z_[i]; }

  // Calls f(index, value) for every non-zero entry.
  template <typename F>
  void for_each(F&& f) const {
    if (zero_) return;
    for (std::size_t i = 0; i < z_.size(); ++i)
      if (z_[i] != 0.0) f(static_cast<FeatureIndex>(i), z_[i]);
  }
  // The number of non-zero entries.
  std::size_t size() const;
  std::size_t n_features() const { return z_.size(); }
  std::span<const double> values() const { return z_; }
  const TraceOptions& options() const { return options_; }

  // Replaces the whole trace with `values` (for checkpoints and tests), and
  // knows it to be zero again when every value is. REQUIRES: values.size() ==
  // n_features().
  void assign(std::span<const double> values);

  // Shows the trace to a checkpoint (state/state_visitor.h) as the section
  // NAME/dense (float64 [n_features]); a loader refuses another length.
  void visit_state(StateVisitor& v, std::string_view name);

 private:
  TraceOptions options_;
  std::vector<double> z_;  // (n_features)
  bool zero_ = true;       // known to be all zero: lets clear() and scale() skip work
};

}  // namespace horde

#endif  // HORDE_TRACES_DENSE_TRACE_H_
