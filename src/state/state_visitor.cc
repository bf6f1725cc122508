#include "horde/state/state_visitor.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <utility>

namespace horde {

// ---- StateSaver -----------------------------------------------------------------

StateSaver::StateSaver(std::string prefix, CheckpointWriter* writer)
    : prefix_(std::move(prefix)), writer_(writer) {}

std::string StateSaver::section(std::string_view name) const {
  std::string s = prefix_;
  s += name;
  return s;
}

void StateSaver::visit(std::string_view name, std::span<float> values) {
  writer_->add_f32(section(name), values);
}

void StateSaver::visit(std::string_view name, std::span<double> values) {
  writer_->add_f64(section(name), values);
}

void StateSaver::visit(std::string_view name, std::span<std::uint64_t> values) {
  std::vector<std::int64_t>& copy = i64_.emplace_back(values.size());
  std::transform(values.begin(), values.end(), copy.begin(),
                 [](std::uint64_t v) { return std::bit_cast<std::int64_t>(v); });
  writer_->add_i64(section(name), copy);
}

void StateSaver::visit(std::string_view name, std::span<std::uint32_t> values) {
  const std::vector<std::uint32_t>& copy = u32_.emplace_back(values.begin(), values.end());
  writer_->add_u32(section(name), copy);
}

void StateSaver::visit(std::string_view name, double& value) {
  const std::vector<double>& copy = f64_.emplace_back(1, value);
  writer_->add_f64(section(name), copy);
}

void StateSaver::visit(std::string_view name, std::uint64_t& value) {
  const std::vector<std::int64_t>& copy = i64_.emplace_back(1, std::bit_cast<std::int64_t>(value));
  writer_->add_i64(section(name), copy);
}

void StateSaver::visit(std::string_view name, std::uint32_t& value) {
  const std::vector<std::uint32_t>& copy = u32_.emplace_back(1, value);
  writer_->add_u32(section(name), copy);
}

void StateSaver::visit(std::string_view name, bool& value) {
  const std::vector<std::uint32_t>& copy = u32_.emplace_back(1, value ? 1u : 0u);
  writer_->add_u32(section(name), copy);
}

void StateSaver::visit(std::string_view name, std::vector<double>& values) {
  const std::vector<double>& copy = f64_.emplace_back(values);
  writer_->add_f64(section(name), copy);
}

void StateSaver::visit(std::string_view name, std::vector<std::int64_t>& values) {
  const std::vector<std::int64_t>& copy = i64_.emplace_back(values);
  writer_->add_i64(section(name), copy);
}

void StateSaver::visit(std::string_view name, std::vector<std::uint32_t>& values) {
  const std::vector<std::uint32_t>& copy = u32_.emplace_back(values);
  writer_->add_u32(section(name), copy);
}

// ---- StateLoader ----------------------------------------------------------------

StateLoader::StateLoader(std::string prefix, const Checkpoint& checkpoint)
    : prefix_(std::move(prefix)), checkpoint_(&checkpoint) {}

std::string StateLoader::section(std::string_view name) const {
  std::string s = prefix_;
  s += name;
  return s;
}

bool StateLoader::keep(const Status& s) {
  if (s.ok()) return true;
  if (status_.ok()) status_ = s;
  return false;
}

void StateLoader::fail(std::string_view name, std::string_view problem) {
  if (!status_.ok()) return;
  status_ = Status::InvalidArgument(
      fmt::format("{}: section '{}': {}", checkpoint_->path(), section(name), problem));
}

void StateLoader::visit(std::string_view name, std::span<float> values) {
  if (!ok()) return;
  Result<std::span<const float>> r = checkpoint_->f32(section(name), values.size());
  if (!keep(r.status())) return;
  std::copy(r.value().begin(), r.value().end(), values.begin());
}

void StateLoader::visit(std::string_view name, std::span<double> values) {
  if (!ok()) return;
  Result<std::span<const double>> r = checkpoint_->f64(section(name), values.size());
  if (!keep(r.status())) return;
  std::copy(r.value().begin(), r.value().end(), values.begin());
}

void StateLoader::visit(std::string_view name, std::span<std::uint64_t> values) {
  if (!ok()) return;
  Result<std::span<const std::int64_t>> r = checkpoint_->i64(section(name), values.size());
  if (!keep(r.status())) return;
  std::transform(r.value().begin(), r.value().end(), values.begin(),
                 [](std::int64_t v) { return std::bit_cast<std::uint64_t>(v); });
}

void StateLoader::visit(std::string_view name, std::span<std::uint32_t> values) {
  if (!ok()) return;
  Result<std::span<const std::uint32_t>> r = checkpoint_->u32(section(name), values.size());
  if (!keep(r.status())) return;
  std::copy(r.value().begin(), r.value().end(), values.begin());
}

void StateLoader::visit(std::string_view name, double& value) {
  visit(name, std::span<double>(&value, 1));
}

void StateLoader::visit(std::string_view name, std::uint64_t& value) {
  visit(name, std::span<std::uint64_t>(&value, 1));
}

void StateLoader::visit(std::string_view name, std::uint32_t& value) {
  visit(name, std::span<std::uint32_t>(&value, 1));
}

void StateLoader::visit(std::string_view name, bool& value) {
  if (!ok()) return;
  std::uint32_t v = 0;
  visit(name, v);
  if (!ok()) return;
  if (v > 1) {
    fail(name, fmt::format("holds {}, expected a flag (0 or 1)", v));
    return;
  }
  value = v == 1;
}

void StateLoader::visit(std::string_view name, std::vector<double>& values) {
  if (!ok()) return;
  Result<std::span<const double>> r = checkpoint_->f64(section(name));
  if (!keep(r.status())) return;
  values.assign(r.value().begin(), r.value().end());
}

void StateLoader::visit(std::string_view name, std::vector<std::int64_t>& values) {
  if (!ok()) return;
  Result<std::span<const std::int64_t>> r = checkpoint_->i64(section(name));
  if (!keep(r.status())) return;
  values.assign(r.value().begin(), r.value().end());
}

void StateLoader::visit(std::string_view name, std::vector<std::uint32_t>& values) {
  if (!ok()) return;
  Result<std::span<const std::uint32_t>> r = checkpoint_->u32(section(name));
  if (!keep(r.status())) return;
  values.assign(r.value().begin(), r.value().end());
}

// ---- PrefixedVisitor ------------------------------------------------------------

PrefixedVisitor::PrefixedVisitor(std::string prefix, StateVisitor& inner)
    : prefix_(std::move(prefix)), inner_(&inner) {}

std::string PrefixedVisitor::full(std::string_view name) const {
  std::string s = prefix_;
  s += name;
  return s;
}

void PrefixedVisitor::visit(std::string_view name, std::span<float> values) {
  inner_->visit(full(name), values);
}
void PrefixedVisitor::visit(std::string_view name, std::span<double> values) {
  inner_->visit(full(name), values);
}
void PrefixedVisitor::visit(std::string_view name, std::span<std::uint64_t> values) {
  inner_->visit(full(name), values);
}
void PrefixedVisitor::visit(std::string_view name, std::span<std::uint32_t> values) {
  inner_->visit(full(name), values);
}
void PrefixedVisitor::visit(std::string_view name, double& value) {
  inner_->visit(full(name), value);
}
void PrefixedVisitor::visit(std::string_view name, std::uint64_t& value) {
  inner_->visit(full(name), value);
}
void PrefixedVisitor::visit(std::string_view name, std::uint32_t& value) {
  inner_->visit(full(name), value);
}
void PrefixedVisitor::visit(std::string_view name, bool& value) {
  inner_->visit(full(name), value);
}
void PrefixedVisitor::visit(std::string_view name, std::vector<double>& values) {
  inner_->visit(full(name), values);
}
void PrefixedVisitor::visit(std::string_view name, std::vector<std::int64_t>& values) {
  inner_->visit(full(name), values);
}
void PrefixedVisitor::visit(std::string_view name, std::vector<std::uint32_t>& values) {
  inner_->visit(full(name), values);
}
void PrefixedVisitor::fail(std::string_view name, std::string_view problem) {
  inner_->fail(full(name), problem);
}

}  // namespace horde
