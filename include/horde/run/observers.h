// The observers `horde run` attaches to its Runner (run/runner.h): each
// step's predictions and every online return as CSV, the samples of the
// run report, and the progress line. Each buffers its text in memory and
// writes it out only when 64 KiB have gathered and at the end, so a step
// costs a few formatted numbers and no I/O.
//
//   horde::PredictionCsv pred("pred.csv", {0, 3});
//   horde::ReturnsCsv returns("pred.csv.returns.csv", {0, 3});
//   runner->add_observer(&pred);
//   runner->add_observer(&returns);
//
// A resumed run (RunStart::appending) appends to a file that already has
// rows, so that the files of a run resumed from a checkpoint are those of one
// uninterrupted run.
#ifndef HORDE_RUN_OBSERVERS_H_
#define HORDE_RUN_OBSERVERS_H_

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "horde/questions/horde_spec.h"
#include "horde/run/run_report.h"
#include "horde/run/runner.h"
#include "horde/util/status.h"

namespace horde {

// The demons named (InvalidArgument "FIELD: no demon \"x\" in FILE"), or,
// with no names, those whose horde file entry says output = true. Indices in
// the horde's order.
Result<std::vector<std::size_t>> select_demons(const HordeSpec& spec,
                                               const std::vector<std::string>& names,
                                               std::string_view field);

// A text file written in 64 KiB pieces: what the CSV observers share. Each
// piece is whole rows and goes out in one write(2), so a process killed at
// any moment (a second Ctrl-C, kill -9) leaves whole rows behind.
class BufferedFile {
 public:
  explicit BufferedFile(std::string path) : path_(std::move(path)) {}
  ~BufferedFile();
  BufferedFile(const BufferedFile&) = delete;
  BufferedFile& operator=(const BufferedFile&) = delete;
  // Opens the file (creating its folder), appending when `append` and it
  // already holds rows; returns whether it appended. IOError names the file
  // and why (a read-only folder, say).
  Result<bool> open(bool append);
  std::string& buffer() { return buffer_; }
  // Writes the buffer out once it holds 64 KiB.
  Status maybe_flush() { return buffer_.size() > (1u << 16) ? flush() : Status::Ok(); }
  Status flush();
  // Flushes and closes; a no-op when not open.
  Status close();
  const std::string& path() const { return path_; }

  // Rotation, set before open(): once a part holds `bytes` (checked at each
  // flush, so a part ends with whole rows and exceeds `bytes` by less than
  // 64 KiB), the next rows go to the next part, which starts with `header`.
  // The parts of "p.csv" are p.csv, p.1.csv, p.2.csv, ...; an appending
  // open() goes on in the last that exists. 0: one file.
  void rotate_every(std::uint64_t bytes, std::string header);
  std::string part_path(std::size_t k) const;

 private:
  Status open_part(bool append);
  Status write_out();  // the buffer to the current part

  std::string path_;
  int fd_ = -1;
  std::string buffer_;
  std::uint64_t rotate_bytes_ = 0;
  std::uint64_t written_ = 0;  // bytes in the current part
  std::size_t part_ = 0;
  std::string header_;
};

// Each step's predictions of the chosen demons: `step,time,<demon>...` with
// the time to 17 and predictions to 9 significant digits; empty cells for a
// skipped observation (no S_t). With `every` > 1 only the steps t with
// t % every == 0 are written (`horde run --out-every`): a long run's file
// thinned, the rows kept those of the full file.
class PredictionCsv final : public RunObserver {
 public:
  PredictionCsv(std::string path, std::vector<std::size_t> demons, std::uint64_t every = 1)
      : file_(std::move(path)), demons_(std::move(demons)), every_(every > 0 ? every : 1) {}
  // Starts a new part of the file every `bytes` (BufferedFile::rotate_every).
  void rotate_every(std::uint64_t bytes) { rotate_bytes_ = bytes; }
  Status on_start(const RunStart& start) override;
  Status on_step(const RunStep& step) override;
  Status on_end(const RunSummary& summary, const Status& status) override;

 private:
  BufferedFile file_;
  std::vector<std::size_t> demons_;
  std::uint64_t every_ = 1;
  std::uint64_t rotate_bytes_ = 0;
};

// Every online return of the chosen demons as it closes:
// `demon,step,closed_at,prediction,return,weight` (docs/online-returns.md).
class ReturnsCsv final : public RunObserver {
 public:
  ReturnsCsv(std::string path, const std::vector<std::size_t>& demons);
  Status on_start(const RunStart& start) override;
  Status on_step(const RunStep& step) override;
  bool wants_returns() const override { return true; }
  void on_return(const CompletedReturn& r) override;
  Status on_end(const RunSummary& summary, const Status& status) override;
  // The largest step whose return this run wrote (nullopt: none).
  std::optional<std::uint64_t> last_step() const { return last_step_; }
  const std::string& path() const { return file_.path(); }

 private:
  BufferedFile file_;
  std::vector<std::size_t> demons_;
  std::vector<bool> chosen_;  // (n_demons), sized at on_start
  const HordeSpec* spec_ = nullptr;
  std::optional<std::uint64_t> last_step_;
};

// The samples of the run report (run/run_report.h): each demon group's error
// every max(100, steps / 100) observations (every 1,000 when the run has no
// step limit), from the engine's running statistics, and once at the end.
class ReportCollector final : public RunObserver {
 public:
  Status on_start(const RunStart& start) override;
  Status on_step(const RunStep& step) override;
  Status on_end(const RunSummary& summary, const Status& status) override;
  // REQUIRES: on_start was called.
  const GroupErrors& groups() const { return *groups_; }

 private:
  const Horde* horde_ = nullptr;
  std::optional<GroupErrors> groups_;
  std::uint64_t every_ = 1000;
};

struct ProgressOptions {
  double interval_s = 2.0;  // seconds between lines
  // The run ends at RunStart::steps (a simulator; a log may end earlier):
  // the line shows the share done and the time left.
  bool end_known = false;
  bool live = false;  // a live robot: malformed lines and missed deadlines too
  std::string prefix = "horde run";
  std::ostream* out = nullptr;  // default: std::cerr
};

// "horde run: 12000 steps of 30000 (40%, 9 s left), 1980 steps/s, 0 frozen"
// every interval_s seconds (checked every 64 steps).
class ProgressLine final : public RunObserver {
 public:
  explicit ProgressLine(ProgressOptions options) : options_(std::move(options)) {}
  Status on_start(const RunStart& start) override;
  Status on_step(const RunStep& step) override;

 private:
  ProgressOptions options_;
  const Stream* stream_ = nullptr;
  std::uint64_t steps_ = 0, resumed_at_ = 0, learned_ = 0;
  std::chrono::steady_clock::time_point t0_, last_;
};

}  // namespace horde

#endif  // HORDE_RUN_OBSERVERS_H_
