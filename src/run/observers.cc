#include "horde/run/observers.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <iterator>

namespace horde {

Result<std::vector<std::size_t>> select_demons(const HordeSpec& spec,
                                               const std::vector<std::string>& names,
                                               std::string_view field) {
  std::vector<bool> chosen(spec.demons.size(), false);
  if (names.empty()) {
    for (std::size_t d = 0; d < spec.demons.size(); ++d) chosen[d] = spec.demons[d].output;
  } else {
    for (const std::string& name : names) {
      const std::size_t d = spec.find_demon(name);
      if (d == kNone)
        return Status::InvalidArgument(
            fmt::format("{}: no demon \"{}\" in {}", field, name, spec.file));
      chosen[d] = true;
    }
  }
  std::vector<std::size_t> out;
  for (std::size_t d = 0; d < chosen.size(); ++d)
    if (chosen[d]) out.push_back(d);
  return out;
}

// ---- BufferedFile ------------------------------------------------------------------

BufferedFile::~BufferedFile() {
  if (fd_ >= 0) ::close(fd_);
}

void BufferedFile::rotate_every(std::uint64_t bytes, std::string header) {
  rotate_bytes_ = bytes;
  header_ = std::move(header);
}

std::string BufferedFile::part_path(std::size_t k) const {
  if (k == 0) return path_;
  // "p.csv" -> "p.1.csv"; "p" -> "p.1".
  std::filesystem::path p(path_);
  if (!p.has_extension()) return fmt::format("{}.{}", path_, k);
  const std::string ext = p.extension().string();
  return p.replace_extension(fmt::format(".{}{}", k, ext)).string();
}

Result<bool> BufferedFile::open(bool append) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  std::error_code ec;
  // A report's folder, say: made here, or the open below says why not.
  const std::filesystem::path parent = std::filesystem::path(path_).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  part_ = 0;
  if (append && rotate_bytes_ > 0)
    while (std::filesystem::exists(part_path(part_ + 1), ec)) ++part_;
  const std::string path = part_path(part_);
  const bool has_rows =
      append && std::filesystem::exists(path, ec) && std::filesystem::file_size(path, ec) > 0;
  if (Status s = open_part(has_rows); !s.ok()) return s;
  return has_rows;
}

Status BufferedFile::open_part(bool append) {
  const std::string path = part_path(part_);
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (append ? O_APPEND : O_TRUNC), 0644);
  if (fd_ < 0)
    return Status::IOError(
        fmt::format("{}: cannot open for writing: {}", path, std::strerror(errno)));
  std::error_code ec;
  written_ = append ? std::filesystem::file_size(path, ec) : 0;
  return Status::Ok();
}

Status BufferedFile::flush() {
  if (Status s = write_out(); !s.ok()) return s;
  if (fd_ >= 0 && rotate_bytes_ > 0 && written_ >= rotate_bytes_) {
    ::close(fd_);
    fd_ = -1;
    ++part_;
    if (Status s = open_part(false); !s.ok()) return s;
    buffer_ = header_;  // written with the part's first rows
  }
  return Status::Ok();
}

Status BufferedFile::write_out() {
  if (fd_ < 0) return Status::Ok();
  std::string_view left = buffer_;
  while (!left.empty()) {
    const ssize_t n = ::write(fd_, left.data(), left.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      // A full disk or a file size limit: what was written is whole rows
      // but for the last piece, and the run ends with this message.
      const int err = n < 0 ? errno : ENOSPC;
      buffer_.clear();
      return Status::IOError(fmt::format("{}: cannot write: {}", path_, std::strerror(err)));
    }
    left.remove_prefix(static_cast<std::size_t>(n));
    written_ += static_cast<std::uint64_t>(n);
  }
  buffer_.clear();
  return Status::Ok();
}

Status BufferedFile::close() {
  if (fd_ < 0) return Status::Ok();
  Status s = write_out();  // the last rows stay in the current part
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0 && s.ok())
    s = Status::IOError(fmt::format("{}: cannot write: {}", path_, std::strerror(errno)));
  return s;
}

// ---- PredictionCsv -----------------------------------------------------------------

Status PredictionCsv::on_start(const RunStart& start) {
  const HordeSpec& spec = start.horde->spec();
  std::string header = "step,time";
  for (std::size_t d : demons_) header += "," + spec.demons[d].name;
  header += "\n";
  if (rotate_bytes_ > 0) file_.rotate_every(rotate_bytes_, header);
  auto appended = file_.open(start.appending);
  if (!appended.ok()) return appended.status();
  if (!appended.value()) file_.buffer() += header;
  return Status::Ok();
}

Status PredictionCsv::on_step(const RunStep& step) {
  if (every_ > 1 && step.t % every_ != 0) return Status::Ok();
  std::string& b = file_.buffer();
  fmt::format_to(std::back_inserter(b), "{},{:.17g}", step.t, step.time);
  const std::span<const double> p = step.horde->predictions();
  for (std::size_t d : demons_) {
    if (step.has_state)
      fmt::format_to(std::back_inserter(b), ",{:.9g}", p[d]);
    else
      b += ",";  // a skipped observation: no prediction
  }
  b += "\n";
  return file_.maybe_flush();
}

Status PredictionCsv::on_end(const RunSummary& /*summary*/, const Status& /*status*/) {
  return file_.close();
}

// ---- ReturnsCsv --------------------------------------------------------------------

ReturnsCsv::ReturnsCsv(std::string path, const std::vector<std::size_t>& demons)
    : file_(std::move(path)), demons_(demons) {}

Status ReturnsCsv::on_start(const RunStart& start) {
  spec_ = &start.horde->spec();
  chosen_.assign(spec_->demons.size(), false);
  for (std::size_t d : demons_) chosen_[d] = true;
  auto appended = file_.open(start.appending);
  if (!appended.ok()) return appended.status();
  if (!appended.value()) file_.buffer() += "demon,step,closed_at,prediction,return,weight\n";
  return Status::Ok();
}

// Inside the engine's step: it only appends to memory; on_step writes it out.
void ReturnsCsv::on_return(const CompletedReturn& r) {
  if (!chosen_[r.demon]) return;
  fmt::format_to(std::back_inserter(file_.buffer()), "{},{},{},{:.17g},{:.17g},{:.17g}\n",
                 spec_->demons[r.demon].name, r.t, r.closed_at, r.prediction, r.ret, r.weight);
  if (!last_step_ || r.t > *last_step_) last_step_ = r.t;
}

Status ReturnsCsv::on_step(const RunStep& /*step*/) { return file_.maybe_flush(); }

Status ReturnsCsv::on_end(const RunSummary& /*summary*/, const Status& /*status*/) {
  return file_.close();
}

// ---- ReportCollector ---------------------------------------------------------------

Status ReportCollector::on_start(const RunStart& start) {
  horde_ = start.horde;
  groups_.emplace(*start.horde);
  // The restored returns are not this run's: they are the base of the first sample.
  if (start.resumed_at > 0) groups_->sample(*start.horde, start.resumed_at, /*record=*/false);
  every_ = std::max<std::uint64_t>(100, (start.steps > 0 ? start.steps : 100000) / 100);
  return Status::Ok();
}

Status ReportCollector::on_step(const RunStep& step) {
  const std::uint64_t n = step.t + 1;  // observations so far
  if (n % every_ == 0) groups_->sample(*horde_, n);
  return Status::Ok();
}

Status ReportCollector::on_end(const RunSummary& summary, const Status& /*status*/) {
  if (groups_) {
    groups_->sample(*horde_, summary.counters.observations);
    groups_->finish(*horde_);
  }
  return Status::Ok();
}

// ---- ProgressLine ------------------------------------------------------------------

Status ProgressLine::on_start(const RunStart& start) {
  stream_ = start.stream;
  steps_ = start.steps;
  resumed_at_ = start.resumed_at;
  learned_ = 0;
  t0_ = last_ = std::chrono::steady_clock::now();
  return Status::Ok();
}

Status ProgressLine::on_step(const RunStep& step) {
  ++learned_;
  if ((learned_ & 63) != 0) return Status::Ok();
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_).count() < options_.interval_s) return Status::Ok();
  last_ = now;
  const double secs = std::chrono::duration<double>(now - t0_).count();
  const double rate = static_cast<double>(learned_) / secs;
  std::string line = fmt::format("{}: {} steps", options_.prefix, step.t + 1);
  if (options_.end_known && steps_ > 0)
    line += fmt::format(" of {} ({:.0f}%, {:.0f} s left)", steps_ + resumed_at_,
                        100.0 * static_cast<double>(learned_) / static_cast<double>(steps_),
                        static_cast<double>(steps_ - learned_) / rate);
  line += fmt::format(", {:.0f} steps/s, {} frozen", rate, step.horde->counters().frozen);
  if (options_.live) {
    const StreamCounters sc = stream_->counters();
    line += fmt::format(", {} malformed, {} missed deadlines", sc.malformed, sc.missed_deadlines);
  }
  (options_.out != nullptr ? *options_.out : std::cerr) << line << "\n";
  return Status::Ok();
}

}  // namespace horde
