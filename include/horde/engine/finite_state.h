// A check that learning state loaded from a checkpoint is finite: a learner
// never saves a NaN or infinite weight, h or trace (a diverging demon is
// frozen and its weights zeroed, docs/horde.md), so one found on loading means
// the file was altered, even when its checksums agree.
//
//   horde::FiniteStateCheck check("learner/");   // only sections with this in their name
//   learner->visit_state(check);                  // after loading it
//   if (!check.status().ok()) ... // names the first section, its index and value
#ifndef HORDE_ENGINE_FINITE_STATE_H_
#define HORDE_ENGINE_FINITE_STATE_H_

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "horde/state/state_visitor.h"
#include "horde/util/status.h"

namespace horde {

class FiniteStateCheck final : public StateVisitor {
 public:
  // Checks the real-valued sections whose name contains `part` (all when
  // empty); integer sections hold no real values and are not looked at.
  explicit FiniteStateCheck(std::string part = {}) : part_(std::move(part)) {}

  void visit(std::string_view name, std::span<float> values) override { check(name, values); }
  void visit(std::string_view name, std::span<double> values) override { check(name, values); }
  void visit(std::string_view, std::span<std::uint64_t>) override {}
  void visit(std::string_view, std::span<std::uint32_t>) override {}
  void visit(std::string_view name, double& value) override {
    check(name, std::span<const double>(&value, 1));
  }
  void visit(std::string_view, std::uint64_t&) override {}
  void visit(std::string_view, std::uint32_t&) override {}
  void visit(std::string_view, bool&) override {}
  void visit(std::string_view name, std::vector<double>& values) override {
    check(name, std::span<const double>(values));
  }
  void visit(std::string_view, std::vector<std::int64_t>&) override {}
  void visit(std::string_view, std::vector<std::uint32_t>&) override {}
  bool loading() const override { return false; }
  bool ok() const override { return status_.ok(); }
  void fail(std::string_view name, std::string_view problem) override;

  // Corruption naming the first section that held a value not finite.
  const Status& status() const { return status_; }

 private:
  template <typename Real>
  void check(std::string_view name, std::span<Real> values);

  std::string part_;
  Status status_;
};

}  // namespace horde

#endif  // HORDE_ENGINE_FINITE_STATE_H_
