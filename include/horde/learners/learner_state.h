// Learning state as named arrays, for checkpoints: every learner, trace and
// engine part that holds state shows it to a StateVisitor, one named array at
// a time, and the same visit_state() method serves both saving and loading
// (the visitor decides whether it reads the arrays or overwrites them).
//
//   horde::CheckpointWriter writer;
//   horde::StateSaver saver("group3/", &writer);   // section names "group3/w", ...
//   learner->visit_state(saver);
//   ... writer.write_atomically(path) while `saver` is alive ...
//
//   horde::StateLoader loader("group3/", checkpoint);
//   fresh_learner->visit_state(loader);
//   if (!loader.status().ok()) ... // a section missing or of another size: nothing swapped in
//
// Restoring every array a learner visits makes its next updates bit-identical
// to those of the learner that was saved.
#ifndef HORDE_LEARNERS_LEARNER_STATE_H_
#define HORDE_LEARNERS_LEARNER_STATE_H_

#include <cstdint>
#include <deque>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "horde/horde/checkpoint.h"
#include "horde/util/status.h"

namespace horde {

class SparseTrace;
class DenseTrace;

class StateVisitor {
 public:
  virtual ~StateVisitor() = default;
  // Fixed-size arrays: a loader overwrites exactly values.size() elements and
  // fails if the saved array has another size.
  virtual void visit(std::string_view name, std::span<float> values) = 0;
  virtual void visit(std::string_view name, std::span<double> values) = 0;
  virtual void visit(std::string_view name, std::span<std::uint64_t> values) = 0;
  // Scalars.
  virtual void visit(std::string_view name, double& value) = 0;
  virtual void visit(std::string_view name, std::uint64_t& value) = 0;
  // Arrays whose size is part of the state: a loader resizes them.
  virtual void visit(std::string_view name, std::vector<double>& values) = 0;
  virtual void visit(std::string_view name, std::vector<std::int64_t>& values) = 0;
  // Traces, entries in their stored order (sums over a trace run in that
  // order, so the order is part of bit-identical resumption).
  virtual void visit(std::string_view name, SparseTrace& trace) = 0;
  virtual void visit(std::string_view name, DenseTrace& trace) = 0;
};

// Adds every visited array to a CheckpointWriter as a section named
// prefix + name. Scalars and traces are copied into storage the saver owns,
// so the saver must outlive the writer's last write_atomically().
class StateSaver final : public StateVisitor {
 public:
  StateSaver(std::string prefix, CheckpointWriter* writer);
  // (the visit overrides)
  void visit(std::string_view name, std::span<float> values) override;
  void visit(std::string_view name, std::span<double> values) override;
  void visit(std::string_view name, std::span<std::uint64_t> values) override;
  void visit(std::string_view name, double& value) override;
  void visit(std::string_view name, std::uint64_t& value) override;
  void visit(std::string_view name, std::vector<double>& values) override;
  void visit(std::string_view name, std::vector<std::int64_t>& values) override;
  void visit(std::string_view name, SparseTrace& trace) override;
  void visit(std::string_view name, DenseTrace& trace) override;
  // Changes the prefix of the sections visited from now on.
  void set_prefix(std::string prefix) { prefix_ = std::move(prefix); }

 private:
  std::string prefix_;
  CheckpointWriter* writer_;
  std::deque<std::vector<double>> f64_;  // owned copies (deque: stable addresses)
  std::deque<std::vector<std::int64_t>> i64_;
  std::deque<std::vector<std::uint32_t>> u32_;
};

// Overwrites every visited array from the sections prefix + name of a
// checkpoint. The first problem (a section missing, of another type or size,
// a trace entry out of range) is kept in status() and later visits do
// nothing; a caller loads into a fresh object and keeps it only when status()
// is ok, so a bad checkpoint is never half-loaded.
class StateLoader final : public StateVisitor {
 public:
  StateLoader(std::string prefix, const Checkpoint& checkpoint);
  void visit(std::string_view name, std::span<float> values) override;
  void visit(std::string_view name, std::span<double> values) override;
  void visit(std::string_view name, std::span<std::uint64_t> values) override;
  void visit(std::string_view name, double& value) override;
  void visit(std::string_view name, std::uint64_t& value) override;
  void visit(std::string_view name, std::vector<double>& values) override;
  void visit(std::string_view name, std::vector<std::int64_t>& values) override;
  void visit(std::string_view name, SparseTrace& trace) override;
  void visit(std::string_view name, DenseTrace& trace) override;
  void set_prefix(std::string prefix) { prefix_ = std::move(prefix); }
  const Status& status() const { return status_; }

 private:
  std::string prefix_;
  const Checkpoint* checkpoint_;
  Status status_;
};

}  // namespace horde

#endif  // HORDE_LEARNERS_LEARNER_STATE_H_
