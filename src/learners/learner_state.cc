#include "horde/learners/learner_state.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <utility>

#include "horde/traces/dense_trace.h"
#include "horde/traces/sparse_trace.h"

namespace horde {
namespace {

std::string trace_part(std::string_view name, std::string_view part) {
  std::string s(name);
  s += '/';
  s += part;
  return s;
}

}  // namespace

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
  const std::vector<std::int64_t>& copy =
      i64_.emplace_back(1, std::bit_cast<std::int64_t>(value));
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

void StateSaver::visit(std::string_view name, SparseTrace& trace) {
  const std::span<const SparseTrace::Entry> entries = trace.entries();
  std::vector<std::uint32_t>& index = u32_.emplace_back(entries.size());
  std::vector<double>& value = f64_.emplace_back(entries.size());
  for (std::size_t j = 0; j < entries.size(); ++j) {
    index[j] = entries[j].index;
    value[j] = entries[j].value;
  }
  writer_->add_u32(section(trace_part(name, "index")), index);
  writer_->add_f64(section(trace_part(name, "value")), value);
  std::uint64_t evicted = trace.evicted();
  visit(trace_part(name, "evicted"), evicted);
}

void StateSaver::visit(std::string_view name, DenseTrace& trace) {
  const std::span<const double> z = trace.values();
  const std::vector<double>& copy = f64_.emplace_back(z.begin(), z.end());
  writer_->add_f64(section(trace_part(name, "dense")), copy);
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

void StateLoader::visit(std::string_view name, SparseTrace& trace) {
  if (!ok()) return;
  const std::string index_name = trace_part(name, "index");
  const std::string value_name = trace_part(name, "value");
  Result<std::span<const std::uint32_t>> index = checkpoint_->u32(section(index_name));
  if (!keep(index.status())) return;
  const std::span<const std::uint32_t> ix = index.value();
  Result<std::span<const double>> value = checkpoint_->f64(section(value_name), ix.size());
  if (!keep(value.status())) return;
  std::uint64_t evicted = 0;
  visit(trace_part(name, "evicted"), evicted);
  if (!ok()) return;
  if (ix.size() > trace.options().max_entries) {
    fail(index_name, fmt::format("{} trace entries, but the trace keeps at most {}", ix.size(),
                                 trace.options().max_entries));
    return;
  }
  for (std::size_t j = 0; j < ix.size(); ++j) {
    if (ix[j] >= trace.n_features()) {
      fail(index_name, fmt::format("entry {} has index {}, but the trace has {} features", j,
                                   ix[j], trace.n_features()));
      return;
    }
  }
  std::vector<std::uint32_t> sorted(ix.begin(), ix.end());
  std::sort(sorted.begin(), sorted.end());
  if (auto dup = std::adjacent_find(sorted.begin(), sorted.end()); dup != sorted.end()) {
    fail(index_name, fmt::format("index {} appears more than once", *dup));
    return;
  }
  std::vector<SparseTrace::Entry> entries(ix.size());
  for (std::size_t j = 0; j < ix.size(); ++j) entries[j] = {ix[j], value.value()[j]};
  trace.assign(entries);
  trace.set_evicted(evicted);
}

void StateLoader::visit(std::string_view name, DenseTrace& trace) {
  if (!ok()) return;
  Result<std::span<const double>> r =
      checkpoint_->f64(section(trace_part(name, "dense")), trace.n_features());
  if (!keep(r.status())) return;
  trace.assign(r.value());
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
void PrefixedVisitor::visit(std::string_view name, SparseTrace& trace) {
  inner_->visit(full(name), trace);
}
void PrefixedVisitor::visit(std::string_view name, DenseTrace& trace) {
  inner_->visit(full(name), trace);
}
void PrefixedVisitor::fail(std::string_view name, std::string_view problem) {
  inner_->fail(full(name), problem);
}

}  // namespace horde
