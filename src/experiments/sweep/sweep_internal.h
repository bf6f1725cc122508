// The sweep runner's pieces (include/horde/experiments/sweep.h,
// docs/sweeps.md), shared by its files: a cell's rows and its file on disk
// (cells.cc), the per-setting summary and the output files (outputs.cc);
// runner.cc runs the cells on a pool of threads.
#ifndef HORDE_SRC_EXPERIMENTS_SWEEP_SWEEP_INTERNAL_H_
#define HORDE_SRC_EXPERIMENTS_SWEEP_SWEEP_INTERNAL_H_

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "horde/experiments/sweep.h"
#include "horde/util/status.h"

namespace horde::sweep_internal {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// ---- cell files (cells.cc) ------------------------------------------------------

// A cell's rows, flat (a sweep holds millions of them): row i is x then
// the metrics, at values[i * width ...].
struct CellRows {
  std::size_t width = 1;  // 1 + metrics
  std::vector<double> values = {};
  std::size_t size() const { return values.size() / width; }
  double x(std::size_t i) const { return values[i * width]; }
  double metric(std::size_t i, std::size_t m) const { return values[i * width + 1 + m]; }
  std::span<const double> row(std::size_t i) const {
    return std::span<const double>(values).subspan(i * width, width);
  }
};

// A double in its shortest exact form (it reads back bit-exactly); every
// NaN as "nan", as horde::Table writes it.
std::string num(double v);

// Everything a cell's result depends on: the task, quick or full, its seed
// and its setting and run. A change to any of them names another file.
std::string cell_key(const SweepTask& task, bool quick, const SweepCell& cell);
// The cell's file in DIR/cells/: 16 hex digits of a hash of its key.
std::string cell_file_name(const std::string& key);
// The file's text: a first line naming the cell, the header, the rows and
// an end line with the row count.
std::string cell_text(const std::string& key, const SweepTask& task, const CellRows& rows);
// The rows of a cell file, or why it is not exactly what cell_text writes
// for this cell.
Result<CellRows> read_cell(const fs::path& path, const std::string& key, const SweepTask& task);

// ---- the summary and the output files (outputs.cc) --------------------------------

// The settings in the order of their first cell, each with its cells (one
// per run, in run order).
struct Grouped {
  std::vector<SweepSetting> settings;
  std::vector<std::vector<std::size_t>> cells;  // per setting
};
Grouped summarise(const std::vector<SweepCell>& cells, const std::vector<CellRows>& rows,
                  const SweepTask& task);

// Each learner's best setting (per facet value), never a diverged one.
std::vector<SweepResult::Best> choose_best(const SweepSpec& spec, const SweepTask& task,
                                           const std::vector<SweepSetting>& settings);

// DIR/results.csv, settings.csv, best.csv, the plots' CSVs, sweep.toml and
// report.md with its figures.
Status write_outputs(const SweepSpec& spec, const SweepTask& task, const SweepOptions& options,
                     const std::vector<SweepCell>& cells, const std::vector<CellRows>& rows,
                     const Grouped& g, const SweepResult& result);

}  // namespace horde::sweep_internal

#endif  // HORDE_SRC_EXPERIMENTS_SWEEP_SWEEP_INTERNAL_H_
