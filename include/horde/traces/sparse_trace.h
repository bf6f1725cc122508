// A sparse eligibility trace with bounded memory.
//
// An eligibility trace z is a decaying sum of past feature vectors. With
// sparse features most of z is zero, so it is stored as a list of (index,
// value) entries plus a slot table for O(1) look-up by index. Every operation
// costs O(entries + non-zeros of its argument), never O(number of features).
//
// Memory is bounded two ways (both in TraceOptions):
//  - after every decay, entries whose magnitude is below `threshold` are
//    dropped (they would contribute less than threshold * |alpha delta|);
//  - when an addition makes the trace hold more than `max_entries`, the
//    entries of smallest magnitude are dropped until `max_entries` remain
//    (ties broken arbitrarily). The newest features are large, so in practice
//    the oldest, most decayed entries go.
//
//   horde::SparseTrace z(n_features, options);
//   z.scale(gamma * lambda * rho);   // z = gamma lambda rho z
//   z.add(x, rho);                   // z += rho x
//   z.for_each([&](FeatureIndex i, double zi) { w[i] += alpha * delta * zi; });
#ifndef HORDE_TRACES_SPARSE_TRACE_H_
#define HORDE_TRACES_SPARSE_TRACE_H_

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "horde/features/sparse_vector.h"
#include "horde/traces/trace_options.h"
#include "horde/util/huge_page_allocator.h"

namespace horde {

class StateVisitor;

class SparseTrace {
 public:
  struct Entry {
    FeatureIndex index;
    double value;
  };

  // REQUIRES: validate(options) is empty.
  SparseTrace(std::size_t n_features, const TraceOptions& options);

  // z = 0.
  void clear();
  // z = f z, then drops entries below the threshold. f = 0 clears.
  void scale(double f);
  // z += c x, then enforces max_entries. REQUIRES: indices of x < n_features.
  void add(SparseView x, double c);
  // Returns z.x.
  double dot(SparseView x) const;
  // Returns z_i (0 when absent).
  double value(FeatureIndex i) const {
    const std::int32_t s = slot_[i];
    return s < 0 ? 0.0 : entries_[static_cast<std::size_t>(s)].value;
  }

  // Calls f(index, value) for every stored entry.
  template <typename F>
  void for_each(F&& f) const {
    for (const Entry& e : entries_) f(e.index, e.value);
  }
  std::span<const Entry> entries() const { return entries_; }
  std::size_t size() const { return entries_.size(); }
  std::size_t n_features() const { return slot_.size(); }
  const TraceOptions& options() const { return options_; }
  // How many entries the cap has dropped since construction.
  std::uint64_t evicted() const { return evicted_; }
  // Sets the eviction counter (for checkpoints).
  void set_evicted(std::uint64_t evicted) { evicted_ = evicted; }

  // Replaces the whole trace with the given entries (for checkpoints and
  // tests). REQUIRES: distinct indices < n_features.
  void assign(std::span<const Entry> entries);

  // Shows the trace to a checkpoint (state/state_visitor.h) as the sections
  // NAME/index (uint32 [m]) and NAME/value (float64 [m]), the entries in
  // their stored order (sums over a trace run in that order, so the order is
  // part of bit-identical resumption), and NAME/evicted. A loader refuses
  // indices that repeat or are not below n_features, more than max_entries
  // entries, and index and value arrays of different lengths.
  void visit_state(StateVisitor& v, std::string_view name);

 private:
  void enforce_cap();

  TraceOptions options_;
  std::vector<Entry> entries_;
  // (n_features): position in entries_, or -1. Huge pages: look-ups are scattered.
  std::vector<std::int32_t, HugePageAllocator<std::int32_t>> slot_;
  std::uint64_t evicted_ = 0;
};

}  // namespace horde

#endif  // HORDE_TRACES_SPARSE_TRACE_H_
