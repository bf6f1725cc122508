#include "horde/traces/sparse_trace.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

#include "horde/state/state_visitor.h"

namespace horde {

SparseTrace::SparseTrace(std::size_t n_features, const TraceOptions& options)
    : options_(options), slot_(n_features, -1) {
  assert(validate(options).empty());
  // Room for a full trace plus an addition of up to 4,096 new entries before
  // the cap trims it, so that steady-state steps never allocate.
  entries_.reserve(std::min(n_features, options.max_entries + 4096));
}

void SparseTrace::clear() {
  for (const Entry& e : entries_) slot_[e.index] = -1;
  entries_.clear();
}

void SparseTrace::scale(double f) {
  if (f == 0.0) {
    clear();
    return;
  }
  // Scale and compact in one pass; kept entries keep their relative order.
  const double threshold = options_.threshold;
  std::size_t kept = 0;
  for (std::size_t k = 0; k < entries_.size(); ++k) {
    Entry e = entries_[k];
    e.value *= f;
    if (std::fabs(e.value) < threshold) {
      slot_[e.index] = -1;
      continue;
    }
    slot_[e.index] = static_cast<std::int32_t>(kept);
    entries_[kept++] = e;
  }
  entries_.resize(kept);
}

void SparseTrace::add(SparseView x, double c) {
  if (c == 0.0) return;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const FeatureIndex i = x.indices[k];
    assert(i < slot_.size());
    const double v = c * x.value(k);
    const std::int32_t s = slot_[i];
    if (s >= 0) {
      entries_[static_cast<std::size_t>(s)].value += v;
    } else if (v != 0.0) {
      slot_[i] = static_cast<std::int32_t>(entries_.size());
      entries_.push_back(Entry{i, v});
    }
  }
  if (entries_.size() > options_.max_entries) enforce_cap();
}

void SparseTrace::enforce_cap() {
  const std::size_t keep = options_.max_entries;
  // Move the `keep` entries of largest magnitude to the front.
  std::nth_element(
      entries_.begin(), entries_.begin() + static_cast<std::ptrdiff_t>(keep), entries_.end(),
      [](const Entry& a, const Entry& b) { return std::fabs(a.value) > std::fabs(b.value); });
  for (std::size_t k = keep; k < entries_.size(); ++k) slot_[entries_[k].index] = -1;
  evicted_ += entries_.size() - keep;
  entries_.resize(keep);
  for (std::size_t k = 0; k < keep; ++k) slot_[entries_[k].index] = static_cast<std::int32_t>(k);
}

double SparseTrace::dot(SparseView x) const {
  double s = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) s += x.value(k) * value(x.indices[k]);
  return s;
}

void SparseTrace::assign(std::span<const Entry> entries) {
  clear();
  for (const Entry& e : entries) {
    assert(e.index < slot_.size() && slot_[e.index] < 0);
    slot_[e.index] = static_cast<std::int32_t>(entries_.size());
    entries_.push_back(e);
  }
}

void SparseTrace::visit_state(StateVisitor& v, std::string_view name) {
  const std::string base(name);
  std::vector<std::uint32_t> index;
  std::vector<double> value;
  if (!v.loading()) {
    index.reserve(entries_.size());
    value.reserve(entries_.size());
    for (const Entry& e : entries_) {
      index.push_back(e.index);
      value.push_back(e.value);
    }
  }
  std::uint64_t evicted = evicted_;
  v.visit(base + "/index", index);
  v.visit(base + "/value", value);
  v.visit(base + "/evicted", evicted);
  if (!v.loading() || !v.ok()) return;
  const std::string index_name = base + "/index";
  if (value.size() != index.size()) {
    v.fail(base + "/value",
           fmt::format("{} values for {} trace entries", value.size(), index.size()));
    return;
  }
  if (index.size() > options_.max_entries) {
    v.fail(index_name, fmt::format("{} trace entries, but the trace keeps at most {}", index.size(),
                                   options_.max_entries));
    return;
  }
  for (std::size_t j = 0; j < index.size(); ++j) {
    if (index[j] >= n_features()) {
      v.fail(index_name, fmt::format("entry {} has index {}, but the trace has {} features", j,
                                     index[j], n_features()));
      return;
    }
  }
  std::vector<std::uint32_t> sorted(index);
  std::sort(sorted.begin(), sorted.end());
  if (auto dup = std::adjacent_find(sorted.begin(), sorted.end()); dup != sorted.end()) {
    v.fail(index_name, fmt::format("index {} appears more than once", *dup));
    return;
  }
  std::vector<Entry> entries(index.size());
  for (std::size_t j = 0; j < index.size(); ++j) entries[j] = {index[j], value[j]};
  assign(entries);
  evicted_ = evicted;
}

}  // namespace horde
