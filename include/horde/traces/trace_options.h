// How an eligibility trace is stored: sparse and bounded, or dense and exact.
#ifndef HORDE_TRACES_TRACE_OPTIONS_H_
#define HORDE_TRACES_TRACE_OPTIONS_H_

#include <cstddef>
#include <string>

namespace horde {

struct TraceOptions {
  enum class Kind {
    kSparse,  // bounded: entries below `threshold` dropped, at most `max_entries`
    kDense,   // one double per feature, exact, O(n) per step: for small n only
  };
  Kind kind = Kind::kSparse;
  // A sparse trace drops every entry whose magnitude falls below this after a
  // decay. 0 keeps every non-zero entry.
  double threshold = 1e-8;
  // A sparse trace holds at most this many entries; when an addition makes it
  // larger, the entries of smallest magnitude are dropped until it fits.
  std::size_t max_entries = std::size_t{1} << 20;

  // Field by field, by value: demons share a trace only when it is stored
  // the same way (docs/horde.md).
  bool operator==(const TraceOptions&) const = default;
};

// Returns "" when the options are usable, else what is wrong with them.
std::string validate(const TraceOptions& options);

}  // namespace horde

#endif  // HORDE_TRACES_TRACE_OPTIONS_H_
