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
//   if (!loader.status().ok()) ... // a section missing or of another size: discard fresh_learner
//
// Restoring every array a learner visits makes its next updates bit-identical
// to those of the learner that was saved.
//
// How each kind of visit is stored (section names are prefix + name):
//
//   visit                         section(s)                     saver keeps
//   span<float>                   float32 [n]                    a view
//   span<double>                  float64 [n]                    a view
//   span<uint64_t>                int64 [n], bit-cast            a copy
//   span<uint32_t>                uint32 [n]                     a copy
//   double&                       float64 [1]                    a copy
//   uint64_t&                     int64 [1], bit-cast            a copy
//   uint32_t&                     uint32 [1]                     a copy
//   bool&                         uint32 [1], 0 or 1             a copy
//   vector<double>&               float64 [any]                  a copy
//   vector<int64_t>&              int64 [any]                    a copy
//   vector<uint32_t>&             uint32 [any]                   a copy
//
// Traces visit themselves with these (SparseTrace::visit_state: NAME/index
// uint32 [m], NAME/value float64 [m] in stored order, NAME/evicted int64 [1];
// DenseTrace::visit_state: NAME/dense float64 [n_features]).
//
// A uint64 is stored as the int64 with the same bits (the checkpoint format
// has no unsigned 64-bit type), so every value round-trips exactly; a loader
// fails on a flag other than 0 or 1.
//
// Only float and double spans are views: they are the big arrays (weights, h),
// which the saver must not copy; they must stay alive and unchanged until the
// writer's last write_atomically(). Everything else is copied when visited,
// so a visit_state() may visit temporaries built from its members.
#ifndef HORDE_STATE_STATE_VISITOR_H_
#define HORDE_STATE_STATE_VISITOR_H_

#include <cstdint>
#include <deque>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "horde/state/checkpoint.h"
#include "horde/util/status.h"

namespace horde {

class StateVisitor {
 public:
  virtual ~StateVisitor() = default;
  // Fixed-size arrays: a loader overwrites exactly values.size() elements and
  // fails if the saved array has another size.
  virtual void visit(std::string_view name, std::span<float> values) = 0;
  virtual void visit(std::string_view name, std::span<double> values) = 0;
  virtual void visit(std::string_view name, std::span<std::uint64_t> values) = 0;
  virtual void visit(std::string_view name, std::span<std::uint32_t> values) = 0;
  // Scalars.
  virtual void visit(std::string_view name, double& value) = 0;
  virtual void visit(std::string_view name, std::uint64_t& value) = 0;
  virtual void visit(std::string_view name, std::uint32_t& value) = 0;
  virtual void visit(std::string_view name, bool& value) = 0;
  // Arrays whose size is part of the state: a loader resizes them.
  virtual void visit(std::string_view name, std::vector<double>& values) = 0;
  virtual void visit(std::string_view name, std::vector<std::int64_t>& values) = 0;
  virtual void visit(std::string_view name, std::vector<std::uint32_t>& values) = 0;

  // Whether this visitor overwrites what it visits (a loader). A
  // visit_state() that derives members from what it loaded (an index from a
  // list, say) does so only when loading() and ok().
  virtual bool loading() const = 0;
  // False once a loader has met a problem; a saver is always ok.
  virtual bool ok() const = 0;
  // Reports that the loaded state is inconsistent (a visit_state()'s own
  // checks: an index out of range, a size that does not match another); the
  // loader keeps the first problem. `name` is the section concerned, without
  // the prefix. A saver ignores it.
  virtual void fail(std::string_view name, std::string_view problem) = 0;
};

// Adds every visited array to a CheckpointWriter as a section named
// prefix + name. Scalars, integer arrays, vectors and traces are copied into
// storage the saver owns, so the saver must outlive the writer's last
// write_atomically(); float and double spans are added as views.
class StateSaver final : public StateVisitor {
 public:
  StateSaver(std::string prefix, CheckpointWriter* writer);
  // (the visit overrides)
  void visit(std::string_view name, std::span<float> values) override;
  void visit(std::string_view name, std::span<double> values) override;
  void visit(std::string_view name, std::span<std::uint64_t> values) override;
  void visit(std::string_view name, std::span<std::uint32_t> values) override;
  void visit(std::string_view name, double& value) override;
  void visit(std::string_view name, std::uint64_t& value) override;
  void visit(std::string_view name, std::uint32_t& value) override;
  void visit(std::string_view name, bool& value) override;
  void visit(std::string_view name, std::vector<double>& values) override;
  void visit(std::string_view name, std::vector<std::int64_t>& values) override;
  void visit(std::string_view name, std::vector<std::uint32_t>& values) override;
  bool loading() const override { return false; }
  bool ok() const override { return true; }
  void fail(std::string_view /*name*/, std::string_view /*problem*/) override {}
  // Changes the prefix of the sections visited from now on.
  void set_prefix(std::string prefix) { prefix_ = std::move(prefix); }

 private:
  std::string section(std::string_view name) const;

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
//
// The checkpoint must outlive the loader.
class StateLoader final : public StateVisitor {
 public:
  StateLoader(std::string prefix, const Checkpoint& checkpoint);
  void visit(std::string_view name, std::span<float> values) override;
  void visit(std::string_view name, std::span<double> values) override;
  void visit(std::string_view name, std::span<std::uint64_t> values) override;
  void visit(std::string_view name, std::span<std::uint32_t> values) override;
  void visit(std::string_view name, double& value) override;
  void visit(std::string_view name, std::uint64_t& value) override;
  void visit(std::string_view name, std::uint32_t& value) override;
  void visit(std::string_view name, bool& value) override;
  void visit(std::string_view name, std::vector<double>& values) override;
  void visit(std::string_view name, std::vector<std::int64_t>& values) override;
  void visit(std::string_view name, std::vector<std::uint32_t>& values) override;
  bool loading() const override { return true; }
  bool ok() const override { return status_.ok(); }
  void fail(std::string_view name, std::string_view problem) override;
  void set_prefix(std::string prefix) { prefix_ = std::move(prefix); }
  const Status& status() const { return status_; }

 private:
  std::string section(std::string_view name) const;
  // Keeps s if it is the first problem; returns whether s is ok.
  bool keep(const Status& s);

  std::string prefix_;
  const Checkpoint* checkpoint_;
  Status status_;
};

// Forwards every visit to another visitor with `prefix` put before the name,
// so that a part (a tile coder of a feature set, a learner of a horde) can
// visit its own short names inside a larger whole:
//
//   PrefixedVisitor part("c2/", v);   // "iht_keys" becomes "c2/iht_keys"
//   coder.visit_state(part);
class PrefixedVisitor final : public StateVisitor {
 public:
  // REQUIRES: `inner` outlives this visitor.
  PrefixedVisitor(std::string prefix, StateVisitor& inner);
  void visit(std::string_view name, std::span<float> values) override;
  void visit(std::string_view name, std::span<double> values) override;
  void visit(std::string_view name, std::span<std::uint64_t> values) override;
  void visit(std::string_view name, std::span<std::uint32_t> values) override;
  void visit(std::string_view name, double& value) override;
  void visit(std::string_view name, std::uint64_t& value) override;
  void visit(std::string_view name, std::uint32_t& value) override;
  void visit(std::string_view name, bool& value) override;
  void visit(std::string_view name, std::vector<double>& values) override;
  void visit(std::string_view name, std::vector<std::int64_t>& values) override;
  void visit(std::string_view name, std::vector<std::uint32_t>& values) override;
  bool loading() const override { return inner_->loading(); }
  bool ok() const override { return inner_->ok(); }
  void fail(std::string_view name, std::string_view problem) override;

 private:
  std::string full(std::string_view name) const;

  std::string prefix_;
  StateVisitor* inner_;
};

}  // namespace horde

#endif  // HORDE_STATE_STATE_VISITOR_H_
