// The sweep runner (include/horde/experiments/sweep.h, docs/sweeps.md): runs
// the cells of a sweep on a pool of threads, keeps each finished cell on disk
// so that a restarted sweep resumes (cells.cc), and writes the tidy results,
// the per-setting summary and the standard plots (outputs.cc).
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "experiments/sweep/sweep_internal.h"
#include "horde/experiments/sweep.h"
#include "horde/util/atomic_file.h"

namespace horde {
namespace {

using namespace sweep_internal;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- the progress bar ----------------------------------------------------------------

std::string duration(double s) {
  if (!std::isfinite(s)) return "?";
  const long t = std::lround(s);
  if (t >= 3600) return fmt::format("{}h{:02}m", t / 3600, t / 60 % 60);
  if (t >= 60) return fmt::format("{}m{:02}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}

// One line on stderr: rewritten in place with \r on a terminal at most 5
// times a second, else printed anew every 10 s (a log stays short).
class ProgressBar {
 public:
  ProgressBar(bool enabled, std::string name, std::size_t total, std::size_t reused,
              std::size_t pending)
      : enabled_(enabled && total > 0),
        tty_(isatty(fileno(stderr)) != 0),
        name_(std::move(name)),
        total_(total),
        reused_(reused),
        pending_(pending),
        t0_(Clock::now()) {}

  void update(std::size_t computed, bool last) {
    if (!enabled_) return;
    const double elapsed = seconds_since(t0_);
    const double every = tty_ ? 0.2 : 10.0;
    if (!last && elapsed - printed_at_ < every) return;
    printed_at_ = elapsed;
    const std::size_t done = reused_ + computed;
    const double fraction = static_cast<double>(done) / static_cast<double>(total_);
    constexpr int kWidth = 24;
    const int filled = static_cast<int>(fraction * kWidth);
    // The rate of this call's computed cells: reused ones cost nothing.
    const double left = computed == 0 ? kNaN
                                      : elapsed / static_cast<double>(computed) *
                                            static_cast<double>(pending_ - computed);
    const std::string line =
        fmt::format("horde sweep {}: [{}{}] {}/{} cells ({:.0f}%), {} elapsed, {}", name_,
                    std::string(static_cast<std::size_t>(filled), '#'),
                    std::string(static_cast<std::size_t>(kWidth - filled), '.'), done, total_,
                    100.0 * fraction, duration(elapsed),
                    last            ? std::string("done")
                    : computed == 0 ? std::string("estimating the time left")
                                    : fmt::format("~{} left", duration(left)));
    if (tty_)
      std::cerr << "\r" << line << "\x1b[K" << (last ? "\n" : "") << std::flush;
    else
      std::cerr << line << "\n";
  }

 private:
  bool enabled_;
  bool tty_;
  std::string name_;
  std::size_t total_, reused_, pending_;
  Clock::time_point t0_;
  double printed_at_ = -1e9;
};

// ---- running the cells -----------------------------------------------------------------

// What the cells of one run share: prepared once, by whichever of its cells
// comes first (or ahead of time, by a thread that would otherwise wait), and
// freed when its last pending cell is done. Each run has its own mutex, so
// different runs prepare at the same time.
struct RunSlot {
  std::mutex mu;
  std::atomic<bool> preparing{false};  // prepare() is running (read without mu)
  bool prepared = false;               // guarded by mu, as is what follows
  Status failed = Status::Ok();
  std::shared_ptr<const SweepRunData> data;
  std::size_t pending = 0;  // cells of this run still to compute
  std::uint64_t seed = 0;
};

Status with_cell(const SweepCell& cell, const Status& s, std::string_view doing) {
  const std::string m = fmt::format("cell \"{}\": {}{}", cell.id(), doing, s.message());
  switch (s.code()) {
    case Status::Code::kNotFound:
      return Status::NotFound(m);
    case Status::Code::kCorruption:
      return Status::Corruption(m);
    case Status::Code::kIOError:
      return Status::IOError(m);
    case Status::Code::kDiverged:
      return Status::Diverged(m);
    default:
      return Status::InvalidArgument(m);
  }
}

class CellRunner {
 public:
  CellRunner(const SweepTask& task, const SweepOptions& options,
             const std::vector<SweepCell>& cells, std::size_t runs, const fs::path& cells_dir)
      : task_(task), options_(options), cells_(cells), cells_dir_(cells_dir), slots_(runs) {}

  // Reads back every cell already on disk into rows; returns the indices of
  // the rest, in cell (run-major) order.
  std::vector<std::size_t> resume(std::vector<CellRows>* rows) {
    std::vector<std::size_t> pending;
    for (std::size_t i = 0; i < cells_.size(); ++i) {
      const std::string key = cell_key(task_, options_.quick, cells_[i]);
      const fs::path path = cells_dir_ / cell_file_name(key);
      std::error_code ec;
      if (fs::exists(path, ec)) {
        Result<CellRows> r = read_cell(path, key, task_);
        if (r.ok()) {
          (*rows)[i] = std::move(r).value();
          continue;
        }
        std::cerr << fmt::format("horde sweep: warning: {} is malformed ({}); recomputing \"{}\"\n",
                                 path.string(), r.status().message(), cells_[i].id());
      }
      pending.push_back(i);
      ++slots_[cells_[i].run].pending;
      slots_[cells_[i].run].seed = cells_[i].seed;
    }
    return pending;
  }

  // Computes the pending cells on `threads` threads while this thread draws
  // the progress bar. Stops handing out cells at the first failure; the
  // cells in flight finish and are kept.
  Status run(const std::vector<std::size_t>& pending, std::size_t threads,
             std::vector<CellRows>* rows, ProgressBar* bar) {
    std::atomic<std::size_t> next{0};
    auto work = [&] {
      for (;;) {
        if (stop_.load()) return;
        const std::size_t k = next++;
        if (k >= pending.size()) return;
        const std::size_t i = pending[k];
        Status s = compute(cells_[i], &(*rows)[i]);
        std::lock_guard<std::mutex> lock(mu_);
        if (!s.ok()) {
          if (first_failure_.ok()) first_failure_ = std::move(s);
          stop_ = true;
        } else {
          ++computed_;
        }
        cv_.notify_all();
      }
    };
    std::vector<std::thread> pool;
    for (std::size_t t = 0; t < threads; ++t) pool.emplace_back(work);
    {
      std::unique_lock<std::mutex> lock(mu_);
      while (computed_ < pending.size() && !stop_) {
        cv_.wait_for(lock, std::chrono::milliseconds(200));
        const std::size_t c = computed_;
        lock.unlock();
        bar->update(c, false);
        lock.lock();
      }
    }
    for (std::thread& t : pool) t.join();
    bar->update(computed_, true);
    return first_failure_;
  }

  std::size_t computed() const { return computed_; }

 private:
  // Prepares run `run` into its slot. REQUIRES: slot.mu held, !slot.prepared.
  void prepare(RunSlot& slot, std::size_t run) {
    slot.preparing = true;
    slot.prepared = true;
    try {
      Result<std::shared_ptr<const SweepRunData>> r = task_.prepare(run, slot.seed, options_.quick);
      if (!r.ok())
        slot.failed = r.status();
      else if (r.value() == nullptr)
        slot.failed = Status::InvalidArgument("prepare returned no data");
      else
        slot.data = std::move(r).value();
    } catch (const std::exception& e) {
      slot.failed = Status::InvalidArgument(fmt::format("internal error: {}", e.what()));
    }
    slot.preparing = false;
  }

  // Instead of waiting for another thread to prepare run `run`, prepares
  // the next later run that nobody has: at a run's start the threads would
  // otherwise all wait for one prepare().
  void prepare_ahead(std::size_t run) {
    for (std::size_t r = run + 1; r < slots_.size() && !stop_; ++r) {
      RunSlot& slot = slots_[r];
      std::unique_lock<std::mutex> lock(slot.mu, std::try_to_lock);
      if (!lock.owns_lock() || slot.prepared || slot.pending == 0) continue;
      prepare(slot, r);
      return;
    }
  }

  // The run's shared data, prepared by the first of its cells to ask.
  Result<std::shared_ptr<const SweepRunData>> data_for(const SweepCell& cell) {
    RunSlot& slot = slots_[cell.run];
    if (slot.preparing) prepare_ahead(cell.run);
    std::lock_guard<std::mutex> lock(slot.mu);
    if (!slot.prepared) prepare(slot, cell.run);
    if (!slot.failed.ok()) return slot.failed;
    return slot.data;
  }

  void done_with_run(std::size_t run) {
    RunSlot& slot = slots_[run];
    std::lock_guard<std::mutex> lock(slot.mu);
    if (--slot.pending == 0) slot.data.reset();
  }

  Status compute(const SweepCell& cell, CellRows* out) {
    Status s = compute_unguarded(cell, out);
    done_with_run(cell.run);
    return s;
  }

  Status compute_unguarded(const SweepCell& cell, CellRows* out) {
    try {
      Result<std::shared_ptr<const SweepRunData>> data = data_for(cell);
      if (!data.ok())
        return with_cell(cell, data.status(), fmt::format("preparing run {}: ", cell.run));
      Result<std::vector<SweepRow>> rows = task_.evaluate(cell, *data.value(), options_.quick);
      if (!rows.ok()) return with_cell(cell, rows.status(), "");
      if (rows.value().empty())
        return with_cell(cell, Status::InvalidArgument("the task evaluated no rows"), "");
      CellRows flat{.width = 1 + task_.metrics.size()};
      flat.values.reserve(rows.value().size() * flat.width);
      for (const SweepRow& r : rows.value()) {
        if (r.metrics.size() != task_.metrics.size())
          return with_cell(cell,
                           Status::InvalidArgument(
                               fmt::format("the task returned a row of {} metrics, expected {}",
                                           r.metrics.size(), task_.metrics.size())),
                           "");
        flat.values.push_back(r.x);
        flat.values.insert(flat.values.end(), r.metrics.begin(), r.metrics.end());
      }
      const std::string key = cell_key(task_, options_.quick, cell);
      if (Status w = write_file_atomically((cells_dir_ / cell_file_name(key)).string(),
                                           cell_text(key, task_, flat));
          !w.ok())
        return with_cell(cell, w, "");
      *out = std::move(flat);
      return Status::Ok();
    } catch (const std::exception& e) {
      // A worker thread must not let an exception escape (std::terminate).
      return with_cell(cell, Status::InvalidArgument(fmt::format("internal error: {}", e.what())),
                       "");
    }
  }

  const SweepTask& task_;
  const SweepOptions& options_;
  const std::vector<SweepCell>& cells_;
  fs::path cells_dir_;
  std::vector<RunSlot> slots_;
  std::mutex mu_;  // guards what follows
  std::condition_variable cv_;
  std::atomic<bool> stop_{false};
  std::size_t computed_ = 0;
  Status first_failure_ = Status::Ok();
};

}  // namespace

Result<SweepResult> run_sweep(const SweepSpec& spec, const SweepTask& task,
                              const SweepOptions& options) {
  const Clock::time_point t0 = Clock::now();
  if (!task.prepare || !task.evaluate || task.metrics.empty())
    return Status::InvalidArgument(
        fmt::format("sweep task \"{}\" has no prepare, evaluate or metrics", task.name));
  if (options.out_dir.empty())
    return Status::InvalidArgument("the sweep needs an output directory");
  SweepSpec run_spec = spec;
  if (options.max_runs > 0) run_spec.runs = std::min(spec.runs, options.max_runs);
  const std::vector<SweepCell> cells = run_spec.cells();
  if (cells.empty())
    return Status::InvalidArgument(fmt::format("{}: the sweep has no cells", spec.file));

  const fs::path cells_dir = fs::path(options.out_dir) / "cells";
  std::error_code ec;
  fs::create_directories(cells_dir, ec);
  if (ec)
    return Status::IOError(fmt::format("{}: cannot create: {}", cells_dir.string(), ec.message()));

  std::vector<CellRows> rows(cells.size());
  CellRunner runner(task, options, cells, run_spec.runs, cells_dir);
  const std::vector<std::size_t> pending = runner.resume(&rows);
  SweepResult result;
  result.cells = cells.size();
  result.reused = cells.size() - pending.size();
  const std::size_t hw = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t threads = std::max<std::size_t>(
      1, std::min(options.threads > 0 ? options.threads : hw, pending.size()));
  ProgressBar bar(options.progress, task.name, cells.size(), result.reused, pending.size());
  const Status ran = runner.run(pending, threads, &rows, &bar);
  result.computed = runner.computed();
  if (!ran.ok()) return ran;

  const Grouped g = summarise(cells, rows, task);
  result.settings = g.settings;
  result.best = choose_best(run_spec, task, g.settings);
  result.wall_seconds = seconds_since(t0);
  if (Status s = write_outputs(run_spec, task, options, cells, rows, g, result); !s.ok()) return s;
  result.wall_seconds = seconds_since(t0);
  return result;
}

Result<SweepResult> run_sweep(const SweepSpec& spec, const SweepOptions& options) {
  if (spec.user != nullptr) return run_sweep(spec, user_sweep_task(spec), options);
  const SweepTask* task = find_sweep_task(spec.task);
  if (task == nullptr) {
    std::string names;
    for (const SweepTask& t : sweep_tasks()) names += (names.empty() ? "" : ", ") + t.name;
    return Status::NotFound(fmt::format("{}: unknown sweep task \"{}\": expected one of {}",
                                        spec.file, spec.task, names));
  }
  return run_sweep(spec, *task, options);
}

}  // namespace horde
