#include "horde/traces/dense_trace.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <string>

#include "horde/state/state_visitor.h"

namespace horde {

DenseTrace::DenseTrace(std::size_t n_features, const TraceOptions& options)
    : options_(options), z_(n_features, 0.0) {}

void DenseTrace::clear() {
  if (zero_) return;
  std::fill(z_.begin(), z_.end(), 0.0);
  zero_ = true;
}

void DenseTrace::scale(double f) {
  if (zero_) return;
  if (f == 0.0) {
    clear();
    return;
  }
  for (double& v : z_) v *= f;
}

void DenseTrace::add(SparseView x, double c) {
  if (c == 0.0 || x.empty()) return;
  for (std::size_t k = 0; k < x.size(); ++k) z_[x.indices[k]] += c * x.value(k);
  zero_ = false;
}

double DenseTrace::dot(SparseView x) const {
  if (zero_) return 0.0;
  double s = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) s += x.value(k) * z_[x.indices[k]];
  return s;
}

void DenseTrace::assign(std::span<const double> values) {
  assert(values.size() == z_.size());
  std::copy(values.begin(), values.end(), z_.begin());
  zero_ = std::all_of(z_.begin(), z_.end(), [](double v) { return v == 0.0; });
}

std::size_t DenseTrace::size() const {
  if (zero_) return 0;
  return static_cast<std::size_t>(
      std::count_if(z_.begin(), z_.end(), [](double v) { return v != 0.0; }));
}

void DenseTrace::visit_state(StateVisitor& v, std::string_view name) {
  const std::string section = std::string(name) + "/dense";
  std::vector<double> values;
  if (!v.loading()) values.assign(z_.begin(), z_.end());
  v.visit(section, values);
  if (!v.loading() || !v.ok()) return;
  if (values.size() != z_.size()) {
    v.fail(section,
           fmt::format("{} values, but the trace has {} features", values.size(), z_.size()));
    return;
  }
  assign(values);
}

}  // namespace horde
