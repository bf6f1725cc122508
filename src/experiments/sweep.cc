// The sweep runner (include/horde/experiments/sweep.h, docs/sweeps.md): runs
// the cells of a sweep on a pool of threads, keeps each finished cell on disk
// so that a restarted sweep resumes, and writes the tidy results, the
// per-setting summary and the standard plots.
//
// On disk, DIR/cells/<hash>.csv holds one cell: a first line naming it, the
// header (x_name, metrics), one row per evaluation point and an end line with
// the row count. It is written to a temporary file and renamed, so a cell
// file is either whole or absent; one that does not read back exactly is
// recomputed, never trusted.
#include "horde/experiments/sweep.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "experiments/common.h"
#include "horde/report/report.h"

namespace horde {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// ---- cell files --------------------------------------------------------------------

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

// Everything a cell's result depends on: the task, quick or full, its seed
// and its setting and run. A change to any of them names another file.
std::string cell_key(const SweepTask& task, bool quick, const SweepCell& cell) {
  return fmt::format("task={} quick={} seed={}: {}", task.name, quick ? 1 : 0, cell.seed,
                     cell.id());
}

std::string cell_file_name(const std::string& key) {
  return fmt::format("{:016x}.csv", fnv1a(key));
}

std::string header_line(const SweepTask& task) {
  std::string h = task.x_name;
  for (const std::string& m : task.metrics) h += "," + m;
  return h;
}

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

std::optional<double> parse_double(std::string_view s) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

// The rows of a cell file, or why it is not exactly what cell_text writes
// for this cell.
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

// Writes `text` to path through a temporary file and a rename, so that a
// reader sees the old file or the whole new one.
Status write_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) return Status::IOError(fmt::format("{}: cannot write", tmp.string()));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec)
    return Status::IOError(
        fmt::format("{}: cannot rename to {}: {}", tmp.string(), path.string(), ec.message()));
  return Status::Ok();
}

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
      if (Status w =
              write_atomically(cells_dir_ / cell_file_name(key), cell_text(key, task_, flat));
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

// ---- summaries -------------------------------------------------------------------------

bool all_finite(const CellRows& rows) {
  for (double v : rows.values)
    if (!std::isfinite(v)) return false;
  return true;
}

// The thesis' asymptotic value: the mean of the first metric over the last
// round(tail_fraction * rows) rows, at least one.
double asymptotic(const CellRows& rows, double tail_fraction) {
  const std::size_t n = rows.size();
  const auto tail = static_cast<std::size_t>(std::clamp<long long>(
      std::llround(tail_fraction * static_cast<double>(n)), 1, static_cast<long long>(n)));
  double s = 0.0;
  for (std::size_t i = n - tail; i < n; ++i) s += rows.metric(i, 0);
  return s / static_cast<double>(tail);
}

// The settings in the order of their first cell, each with its cells (one
// per run, in run order).
struct Grouped {
  std::vector<SweepSetting> settings;
  std::vector<std::vector<std::size_t>> cells;  // per setting
};

Grouped summarise(const std::vector<SweepCell>& cells, const std::vector<CellRows>& rows,
                  const SweepTask& task) {
  Grouped g;
  std::unordered_map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    auto [it, added] = index.emplace(cells[i].setting(), g.settings.size());
    if (added) {
      g.settings.push_back(SweepSetting{.learner = cells[i].learner, .params = cells[i].params});
      g.cells.push_back({});
    }
    g.cells[it->second].push_back(i);
  }
  for (std::size_t s = 0; s < g.settings.size(); ++s) {
    SweepSetting& st = g.settings[s];
    std::vector<double> asym;
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i : g.cells[s]) {
      asym.push_back(asymptotic(rows[i], task.tail_fraction));
      for (std::size_t k = 0; k < rows[i].size(); ++k) sum += rows[i].metric(k, 0);
      n += rows[i].size();
      if (!all_finite(rows[i])) st.diverged = true;
    }
    st.runs = g.cells[s].size();
    st.asymptotic = experiments::mean(asym);
    st.asymptotic_stderr = experiments::standard_error(asym);
    st.mean = sum / static_cast<double>(n);
  }
  return g;
}

double param_of(const SweepSetting& s, std::string_view name) {
  for (const auto& [n, v] : s.params)
    if (n == name) return v;
  return kNaN;
}

bool better(const SweepTask& task, double a, double b) {
  return task.lower_is_better ? a < b : a > b;
}

// NaN-aware equality of facet values (a learner without the facet has NaN).
bool same_value(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

std::vector<SweepResult::Best> choose_best(const SweepSpec& spec, const SweepTask& task,
                                           const std::vector<SweepSetting>& settings) {
  std::vector<SweepResult::Best> best;
  for (std::size_t s = 0; s < settings.size(); ++s) {
    const SweepSetting& st = settings[s];
    if (st.diverged) continue;  // never the best, however low its numbers
    const double facet = spec.facet.empty() ? kNaN : param_of(st, spec.facet);
    auto it = std::find_if(best.begin(), best.end(), [&](const SweepResult::Best& b) {
      return b.learner == st.learner && same_value(b.facet_value, facet);
    });
    if (it == best.end())
      best.push_back({st.learner, facet, s});
    else if (better(task, st.asymptotic, settings[it->setting].asymptotic))
      it->setting = s;
  }
  // Learner order of the spec, then ascending facet values.
  auto learner_rank = [&](const std::string& name) {
    for (std::size_t k = 0; k < spec.learners.size(); ++k)
      if (spec.learners[k].algorithm == name) return k;
    return spec.learners.size();
  };
  std::stable_sort(best.begin(), best.end(), [&](const auto& a, const auto& b) {
    const std::size_t ra = learner_rank(a.learner), rb = learner_rank(b.learner);
    if (ra != rb) return ra < rb;
    // NaN (a learner without the facet) after every value.
    if (std::isnan(a.facet_value) || std::isnan(b.facet_value))
      return !std::isnan(a.facet_value) && std::isnan(b.facet_value);
    return a.facet_value < b.facet_value;
  });
  return best;
}

// ---- output files ----------------------------------------------------------------------

// Every parameter name of the sweep, in order of first appearance.
std::vector<std::string> param_names(const SweepSpec& spec) {
  std::vector<std::string> names;
  for (const SweepLearner& l : spec.learners)
    for (const auto& [n, unused] : l.grid)
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  return names;
}

std::string setting_params(const SweepSetting& s) {
  std::string out;
  for (const auto& [n, v] : s.params) out += fmt::format("{}{}={}", out.empty() ? "" : " ", n, v);
  return out;
}

// results.csv streams: a sweep of many cells would not fit a Table. A
// parameter a learner does not have is an empty field.
Status write_results(const fs::path& path, const SweepTask& task,
                     const std::vector<std::string>& params, const std::vector<SweepCell>& cells,
                     const std::vector<CellRows>& rows) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    std::string buf = "learner";
    for (const std::string& p : params) buf += "," + p;
    buf += ",run," + task.x_name;
    for (const std::string& m : task.metrics) buf += "," + m;
    buf += '\n';
    for (std::size_t i = 0; i < cells.size(); ++i) {
      std::string prefix = cells[i].learner;
      for (const std::string& p : params) {
        const double v = cells[i].param(p);
        prefix += ',';
        if (!std::isnan(v)) prefix += num(v);
      }
      prefix += fmt::format(",{}", cells[i].run);
      for (std::size_t k = 0; k < rows[i].size(); ++k) {
        buf += prefix;
        for (double v : rows[i].row(k)) {
          buf += ',';
          buf += num(v);
        }
        buf += '\n';
      }
      if (buf.size() > (1u << 20)) {
        out << buf;
        buf.clear();
      }
    }
    out << buf;
    out.flush();
    if (!out) return Status::IOError(fmt::format("{}: cannot write", tmp.string()));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) return Status::IOError(fmt::format("{}: cannot write: {}", path.string(), ec.message()));
  return Status::Ok();
}

Table::Cell param_cell(double v) {
  if (std::isnan(v)) return std::string();
  return v;
}

Table settings_table(const std::vector<std::string>& params,
                     const std::vector<SweepSetting>& settings) {
  std::vector<std::string> cols = {"learner", "params"};
  cols.insert(cols.end(), params.begin(), params.end());
  for (const char* c : {"runs", "asymptotic", "asymptotic_stderr", "mean", "diverged"})
    cols.emplace_back(c);
  Table t(cols);
  for (const SweepSetting& s : settings) {
    std::vector<Table::Cell> row = {s.learner, setting_params(s)};
    for (const std::string& p : params) row.push_back(param_cell(param_of(s, p)));
    row.push_back(static_cast<std::int64_t>(s.runs));
    row.push_back(s.asymptotic);
    row.push_back(s.asymptotic_stderr);
    row.push_back(s.mean);
    row.push_back(static_cast<std::int64_t>(s.diverged ? 1 : 0));
    t.add(std::move(row));
  }
  return t;
}

Table best_table(const SweepSpec& spec, const std::vector<std::string>& params,
                 const std::vector<SweepSetting>& settings,
                 const std::vector<SweepResult::Best>& best) {
  std::vector<std::string> cols = {"learner", "facet", "params"};
  cols.insert(cols.end(), params.begin(), params.end());
  for (const char* c : {"runs", "asymptotic", "asymptotic_stderr", "mean"}) cols.emplace_back(c);
  Table t(cols);
  for (const SweepResult::Best& b : best) {
    const SweepSetting& s = settings[b.setting];
    std::vector<Table::Cell> row = {
        s.learner, spec.facet.empty() ? Table::Cell(std::string()) : param_cell(b.facet_value),
        setting_params(s)};
    for (const std::string& p : params) row.push_back(param_cell(param_of(s, p)));
    row.push_back(static_cast<std::int64_t>(s.runs));
    row.push_back(s.asymptotic);
    row.push_back(s.asymptotic_stderr);
    row.push_back(s.mean);
    t.add(std::move(row));
  }
  return t;
}

// The facet values the plots are drawn for, ascending; one NaN without a facet.
std::vector<double> facet_values(const SweepSpec& spec, const std::vector<SweepSetting>& settings) {
  std::vector<double> v;
  if (spec.facet.empty()) return {kNaN};
  for (const SweepSetting& s : settings) {
    const double f = param_of(s, spec.facet);
    if (!std::isnan(f) && std::find(v.begin(), v.end(), f) == v.end()) v.push_back(f);
  }
  std::sort(v.begin(), v.end());
  return v;
}

// The facet values a best entry's lines belong to: its own, or every one
// for a learner that does not have the facet (it is the same at each).
std::vector<double> drawn_at(double facet, const std::vector<double>& facets) {
  if (std::isnan(facet)) return facets;
  return {facet};
}

Table::Cell facet_cell(double f) { return param_cell(f); }

// curves.csv: learner, facet, x, mean, stderr of the best setting's first
// metric over runs, per evaluation point (the runs' shortest length).
Table curves_table(const std::vector<SweepResult::Best>& best, const Grouped& g,
                   const std::vector<CellRows>& rows, const std::vector<double>& facets) {
  Table t({"learner", "facet", "x", "mean", "stderr"});
  for (const SweepResult::Best& b : best) {
    const std::vector<std::size_t>& cs = g.cells[b.setting];
    std::size_t n = rows[cs[0]].size();
    for (std::size_t c : cs) n = std::min(n, rows[c].size());
    for (double f : drawn_at(b.facet_value, facets)) {
      for (std::size_t i = 0; i < n; ++i) {
        std::vector<double> v;
        for (std::size_t c : cs) v.push_back(rows[c].metric(i, 0));
        t.add({b.learner, facet_cell(f), rows[cs[0]].x(i), experiments::mean(v),
               experiments::standard_error(v)});
      }
    }
  }
  return t;
}

// sensitivity.csv: per learner, facet value and alpha, the best asymptotic
// value over the other parameters (NaN where every such setting diverged).
Table sensitivity_table(const SweepSpec& spec, const SweepTask& task,
                        const std::vector<SweepSetting>& settings,
                        const std::vector<double>& facets) {
  Table t({"learner", "facet", "alpha", "asymptotic", "stderr", "diverged", "setting"});
  struct Point {
    std::string learner;
    double facet, alpha;
    std::optional<std::size_t> best;
  };
  std::vector<Point> points;
  for (std::size_t s = 0; s < settings.size(); ++s) {
    const SweepSetting& st = settings[s];
    const double alpha = param_of(st, "alpha");
    if (std::isnan(alpha)) continue;
    const double facet = spec.facet.empty() ? kNaN : param_of(st, spec.facet);
    auto it = std::find_if(points.begin(), points.end(), [&](const Point& p) {
      return p.learner == st.learner && same_value(p.facet, facet) && p.alpha == alpha;
    });
    if (it == points.end()) {
      points.push_back({st.learner, facet, alpha, std::nullopt});
      it = points.end() - 1;
    }
    if (!st.diverged && (!it->best || better(task, st.asymptotic, settings[*it->best].asymptotic)))
      it->best = s;
  }
  for (const Point& p : points) {
    for (double f : drawn_at(p.facet, facets)) {
      if (p.best) {
        const SweepSetting& st = settings[*p.best];
        t.add({p.learner, facet_cell(f), p.alpha, st.asymptotic, st.asymptotic_stderr,
               std::int64_t{0}, st.learner + " " + setting_params(st)});
      } else {
        t.add({p.learner, facet_cell(f), p.alpha, kNaN, kNaN, std::int64_t{1}, std::string()});
      }
    }
  }
  return t;
}

// The sweep as TOML, every value list written out: what sweep.toml holds
// when the original text is not at hand or differs from what was run.
std::string spec_toml(const SweepSpec& spec) {
  std::string out =
      fmt::format("task = \"{}\"\nruns = {}\nseed = {}\n", spec.task, spec.runs, spec.seed);
  if (!spec.facet.empty()) out += fmt::format("facet = \"{}\"\n", spec.facet);
  for (const SweepLearner& l : spec.learners) {
    out += fmt::format("\n[[learner]]\nalgorithm = \"{}\"\n", l.algorithm);
    for (const auto& [name, values] : l.grid) {
      std::string list;
      for (double v : values) list += fmt::format("{}{}", list.empty() ? "" : ", ", v);
      out += fmt::format("{} = [{}]\n", name, list);
    }
  }
  return out;
}

// The text of the sweep file, when it can be found (on disk, or shipped in
// the binary) and says exactly what was run; else the regenerated spec.
std::string spec_text(const SweepSpec& spec) {
  const std::string regenerated = spec_toml(spec);
  std::optional<std::string> original;
  std::error_code ec;
  if (!spec.file.empty() && fs::is_regular_file(spec.file, ec)) {
    std::ifstream in(spec.file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    if (in) original = s.str();
  }
  if (!original && !spec.file.empty()) {
    Result<std::string> shipped =
        experiments::shipped_text(fs::path(spec.file).filename().string());
    if (shipped.ok()) original = std::move(shipped).value();
  }
  if (original) {
    Result<SweepSpec> again = parse_sweep_file(*original, spec.file);
    if (again.ok() && spec_toml(again.value()) == regenerated) return *original;
  }
  return fmt::format("# The sweep as run{}: every value list written out.\n{}",
                     spec.file.empty() ? "" : " (from " + spec.file + ")", regenerated);
}

std::string facet_suffix(const SweepSpec& spec, double f) {
  if (std::isnan(f)) return "";
  return fmt::format("-{}-{}", spec.facet, f);
}

std::string facet_title(const SweepSpec& spec, double f) {
  if (std::isnan(f)) return "";
  return fmt::format(", {} = {}", spec.facet, f);
}

void declare_plots(Report& report, const SweepSpec& spec, const SweepTask& task,
                   const std::vector<double>& facets, bool has_alpha) {
  for (double f : facets) {
    std::vector<std::string> where;
    if (!std::isnan(f)) where.push_back(fmt::format("facet={}", f));
    report.plot(
        {.file = fmt::format("curves{}.png", facet_suffix(spec, f)),
         .title = fmt::format("Learning curves{} (best setting per learner)", facet_title(spec, f)),
         .xlabel = task.x_name,
         .ylabel = task.metrics[0],
         .series = {{.csv = "curves.csv",
                     .x = "x",
                     .y = "mean",
                     .label = "",
                     .yerr = "stderr",
                     .where = where,
                     .split_by = "learner"}},
         .caption = fmt::format("The {} of each learner's best setting{}, mean over {} "
                                "run{} with a standard-error band (curves.csv).",
                                task.metrics[0], facet_title(spec, f), spec.runs,
                                spec.runs == 1 ? "" : "s")});
    if (!has_alpha) continue;
    report.plot({.file = fmt::format("sensitivity{}.png", facet_suffix(spec, f)),
                 .title = fmt::format("Step-size sensitivity{}", facet_title(spec, f)),
                 .xlabel = "alpha",
                 .ylabel = fmt::format("asymptotic {}", task.metrics[0]),
                 .series = {{.csv = "sensitivity.csv",
                             .x = "alpha",
                             .y = "asymptotic",
                             .label = "",
                             .yerr = "stderr",
                             .where = where,
                             .split_by = "learner"}},
                 .logx = true,
                 .caption = fmt::format("The asymptotic {} at each alpha, best over the other "
                                        "parameters{}; step sizes where every setting diverged "
                                        "are left out (sensitivity.csv marks them).",
                                        task.metrics[0], facet_title(spec, f))});
  }
}

Status write_outputs(const SweepSpec& spec, const SweepTask& task, const SweepOptions& options,
                     const std::vector<SweepCell>& cells, const std::vector<CellRows>& rows,
                     const Grouped& g, const SweepResult& result) {
  const std::vector<std::string> params = param_names(spec);
  const fs::path dir = options.out_dir;
  if (Status s = write_results(dir / "results.csv", task, params, cells, rows); !s.ok()) return s;
  // Absolute: Report::finish runs the plot script from inside the directory.
  std::error_code ec;
  const fs::path absolute = fs::absolute(dir, ec);
  Result<Report> made =
      Report::create(ec ? dir.string() : absolute.string(), fmt::format("Sweep: {}", task.name));
  if (!made.ok()) return made.status();
  Report& report = made.value();
  const std::vector<double> facets = facet_values(spec, g.settings);
  const Table settings = settings_table(params, g.settings);
  const Table best = best_table(spec, params, g.settings, result.best);
  const Table curves = curves_table(result.best, g, rows, facets);
  const Table sensitivity = sensitivity_table(spec, task, g.settings, facets);
  const std::pair<const char*, const Table*> csvs[] = {{"settings.csv", &settings},
                                                       {"best.csv", &best},
                                                       {"curves.csv", &curves},
                                                       {"sensitivity.csv", &sensitivity}};
  for (const auto& [name, table] : csvs)
    if (Status s = report.write_csv(name, *table); !s.ok()) return s;
  if (Status s = write_atomically(dir / "sweep.toml", spec_text(spec)); !s.ok()) return s;

  std::size_t diverged = 0;
  for (const SweepSetting& s : g.settings) diverged += s.diverged ? 1 : 0;
  report.text(fmt::format(
      "{}\n\nTask `{}`{}: {} learners, {} settings, {} run{}, {} cells ({} computed by this call, "
      "{} reused from `cells/`), {:.1f} s wall. Settings are ranked by their asymptotic {} (the "
      "mean of the last {:g} % of its evaluation points, averaged over runs; {} is better). "
      "{} of {} settings diverged (a non-finite metric in some run) and are never chosen.",
      task.description, task.name, options.quick ? ", quick mode" : "", spec.learners.size(),
      g.settings.size(), spec.runs, spec.runs == 1 ? "" : "s", result.cells, result.computed,
      result.reused, result.wall_seconds, task.metrics[0], 100.0 * task.tail_fraction,
      task.lower_is_better ? "lower" : "higher", diverged, g.settings.size()));
  report.heading("Best settings");
  report.table(best);
  report.heading("Figures");
  declare_plots(report, spec, task, facets,
                std::find(params.begin(), params.end(), "alpha") != params.end());
  report.heading("Files");
  report.text(
      "- `results.csv`: one row per cell and evaluation point: learner, each parameter (empty "
      "where the learner has none), run, " +
      task.x_name +
      ", the metrics.\n"
      "- `settings.csv`: one row per setting: its asymptotic value and standard error over runs, "
      "its mean over runs and points, whether it diverged.\n"
      "- `best.csv`: the best setting of each learner" +
      std::string(spec.facet.empty() ? "" : " at each " + spec.facet) +
      ".\n"
      "- `curves.csv`, `sensitivity.csv`: what the figures draw.\n"
      "- `sweep.toml`: the sweep that was run; `cells/`: one file per cell, reused on restart.");
  return report.finish(options.plots);
}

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
