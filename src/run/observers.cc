#include "horde/run/observers.h"

#include <fmt/format.h>

#include <algorithm>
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

Result<bool> BufferedFile::open(bool append) {
  std::error_code ec;
  // A report's folder, say: made here, or the open below says why not.
  const std::filesystem::path parent = std::filesystem::path(path_).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  const bool has_rows =
      append && std::filesystem::exists(path_, ec) && std::filesystem::file_size(path_, ec) > 0;
  out_.open(path_, has_rows ? std::ios::app : std::ios::trunc);
  if (!out_) return Status::IOError(path_ + ": cannot open for writing");
  return has_rows;
}

Status BufferedFile::flush() {
  if (!out_.is_open()) return Status::Ok();
  out_ << buffer_;
  buffer_.clear();
  if (!out_) return Status::IOError(path_ + ": cannot write");
  return Status::Ok();
}

Status BufferedFile::close() {
  if (!out_.is_open()) return Status::Ok();
  Status s = flush();
  out_.close();
  return s;
}

// ---- PredictionCsv -----------------------------------------------------------------

Status PredictionCsv::on_start(const RunStart& start) {
  auto appended = file_.open(start.appending);
  if (!appended.ok()) return appended.status();
  if (!appended.value()) {
    const HordeSpec& spec = start.horde->spec();
    std::string& b = file_.buffer();
    b += "step,time";
    for (std::size_t d : demons_) b += "," + spec.demons[d].name;
    b += "\n";
  }
  return Status::Ok();
}

Status PredictionCsv::on_step(const RunStep& step) {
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
  if (groups_) groups_->sample(*horde_, summary.counters.observations);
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
