// The sweep's cell files (sweep_internal.h, docs/sweeps.md): DIR/cells/<hash>.csv
// holds one cell: a first line naming it, the header (x_name, metrics), one
// row per evaluation point and an end line with the row count. It is written
// atomically (util/atomic_file.h: a temporary file, flushed to disk and
// renamed), so a cell file is either whole or absent; one that does not read
// back exactly is recomputed, never trusted.
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <optional>
#include <string_view>

#include "experiments/sweep/sweep_internal.h"

namespace horde::sweep_internal {

namespace {

// FNV-1a, 64 bits: a stable name for a cell's file (std::hash may differ
// between builds, and the files outlive the binary).
std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 14695981039346656037ull;
  for (char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

std::string header_line(const SweepTask& task) {
  std::string h = task.x_name;
  for (const std::string& m : task.metrics) h += "," + m;
  return h;
}

std::optional<double> parse_double(std::string_view s) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

}  // namespace

std::string cell_key(const SweepTask& task, bool quick, const SweepCell& cell) {
  // A built-in task's key has no `key` part, so its earlier files stay valid.
  return fmt::format("task={}{} quick={} seed={}: {}", task.name,
                     task.key.empty() ? "" : " key=" + task.key, quick ? 1 : 0, cell.seed,
                     cell.id());
}

std::string cell_file_name(const std::string& key) {
  return fmt::format("{:016x}.csv", fnv1a(key));
}

std::string num(double v) { return std::isnan(v) ? std::string("nan") : fmt::format("{}", v); }

std::string cell_text(const std::string& key, const SweepTask& task, const CellRows& rows) {
  std::string out = fmt::format("# horde sweep cell {}\n{}\n", key, header_line(task));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t k = 0; k < rows.width; ++k) {
      if (k > 0) out += ',';
      out += num(rows.row(i)[k]);
    }
    out += '\n';
  }
  out += fmt::format("# end: {} rows\n", rows.size());
  return out;
}

Result<CellRows> read_cell(const fs::path& path, const std::string& key, const SweepTask& task) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IOError("cannot open it");
  std::string line;
  if (!std::getline(in, line) || line != "# horde sweep cell " + key)
    return Status::Corruption("its first line does not name this cell");
  if (!std::getline(in, line) || line != header_line(task))
    return Status::Corruption(fmt::format("its header is not \"{}\"", header_line(task)));
  CellRows rows{.width = 1 + task.metrics.size()};
  while (std::getline(in, line)) {
    if (line.rfind("# end: ", 0) == 0) {
      if (line != fmt::format("# end: {} rows", rows.size()))
        return Status::Corruption("its end line does not count its rows");
      if (rows.size() == 0) return Status::Corruption("it has no rows");
      if (std::getline(in, line)) return Status::Corruption("it goes on after its end line");
      return rows;
    }
    std::string_view rest = line;
    std::size_t fields = 0;
    for (;;) {
      const std::size_t comma = rest.find(',');
      const std::optional<double> v = parse_double(rest.substr(0, comma));
      if (!v)
        return Status::Corruption(
            fmt::format("row {} is not numbers", rows.values.size() / rows.width + 1));
      rows.values.push_back(*v);
      ++fields;
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
    if (fields != rows.width)
      return Status::Corruption(fmt::format("row {} has {} fields, expected {}",
                                            rows.values.size() / rows.width + 1, fields,
                                            rows.width));
  }
  return Status::Corruption("it has no end line (truncated)");
}

}  // namespace horde::sweep_internal
