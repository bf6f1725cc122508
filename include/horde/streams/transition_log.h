// Reading a transition log (docs/transition-log.md) into memory: JSON Lines,
// one object per transition S_t -> S_{t+1}, every line validated before any
// learning starts.
//
// The log is held compactly: the feature indices and values of every line in
// two shared pools, and per line one LoggedStep of scalars and offsets.
//
//   horde::cli::TransitionLogOptions options{.n_features = 8};
//   auto log = horde::cli::read_transition_log(in, "log.jsonl", options);
//   if (!log.ok()) { ... log.status().message() is "log.jsonl:3: field ..." }
//   for (std::size_t t = 0; t < log.value().size(); ++t) {
//     const horde::cli::LoggedStep& s = log.value().step(t);
//     horde::SparseView x = log.value().view(s.x);
//   }
#ifndef HORDE_STREAMS_TRANSITION_LOG_H_
#define HORDE_STREAMS_TRANSITION_LOG_H_

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string_view>
#include <vector>

#include "horde/features/sparse_vector.h"
#include "horde/util/status.h"

namespace horde::cli {

// What the reader checks beyond the format itself.
struct TransitionLogOptions {
  // When non-zero, every feature index must be below it (--features).
  std::size_t n_features = 0;
  // Whether every line must give "pi" and "mu" (LearnerInfo::needs_pi_mu);
  // `algorithm` is named in the message when one does not.
  bool require_pi_mu = false;
  std::string_view algorithm;
  // The lambda of a line without a "lambda" field (--lambda).
  double lambda = 0.0;
};

// One feature vector of a line, as offsets into the log's pools.
struct LoggedVector {
  std::size_t index_begin = 0;  // first index in TransitionLog's index pool
  std::size_t value_begin = 0;  // first value in the value pool; unused if binary
  std::uint32_t size = 0;       // number of listed entries
  bool binary = true;           // written as an array of indices
};

// One line of the log, with every default applied.
struct LoggedStep {
  LoggedVector x;         // x(S_t)
  LoggedVector xp;        // x(S_{t+1})
  double r = 0.0;         // C_{t+1}
  double gamma = 0.0;     // gamma_{t+1}
  double rho = 1.0;       // rho_t ("rho", or pi / mu)
  double pi = 1.0;        // pi(A_t|S_t); 1 when the line gives "rho"
  double mu = 1.0;        // b(A_t|S_t); 1 when the line gives "rho"
  double z = 0.0;         // Z_{t+1}
  double lambda = 0.0;    // this step's lambda ("lambda", or the option)
  double interest = 1.0;  // I_t
  std::size_t line = 0;   // 1-based line number in the input
};

// A whole transition log in memory.
class TransitionLog {
 public:
  // The number of transitions (blank lines are not transitions).
  std::size_t size() const { return steps_.size(); }
  // REQUIRES: t < size().
  const LoggedStep& step(std::size_t t) const { return steps_[t]; }
  // A view of one of this log's vectors, valid while the log lives.
  SparseView view(const LoggedVector& v) const;
  // One more than the largest feature index of any line; 0 if none.
  std::size_t extent() const { return extent_; }

 private:
  friend class TransitionLogReader;
  std::vector<LoggedStep> steps_;
  std::vector<FeatureIndex> indices_;  // every line's indices, x then xp
  std::vector<double> values_;         // the values of the real-valued vectors
  std::size_t extent_ = 0;
};

// Reads every line of `in`. On failure the status (InvalidArgument, or
// IOError when the stream cannot be read) has a message of the form
// "<input_name>:<line>: field \"<field>\": <what is wrong>" (no field part for
// a line that is not JSON at all).
Result<TransitionLog> read_transition_log(std::istream& in, std::string_view input_name,
                                          const TransitionLogOptions& options);

}  // namespace horde::cli

#endif  // HORDE_STREAMS_TRANSITION_LOG_H_
