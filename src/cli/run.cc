#include "cli/run.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "horde/horde/horde.h"
#include "horde/questions/horde_file.h"
#include "horde/streams/sensorimotor_log.h"

namespace horde::cli {
namespace {

struct RunFlags {
  std::string hordefile;
  std::string log;
  std::string out;
  std::string returns;
  std::vector<std::string> demons;
  std::string checkpoint;
  std::size_t every = 0;
  std::string resume;
  std::size_t threads = 1;
  std::size_t steps = 0;  // 0: the whole log
  double progress = 2.0;  // seconds between progress lines
};

constexpr const char* kCheckpointFile = "horde.ckpt";

// Writes completed returns as CSV rows, buffered: the engine calls it inside
// observe(), so it only appends to memory; the loop writes the buffer out.
class CsvReturns final : public ReturnSink {
 public:
  CsvReturns(const HordeSpec& spec, std::vector<bool> chosen)
      : spec_(spec), chosen_(std::move(chosen)) {}
  void on_return(const CompletedReturn& r) override {
    if (!chosen_[r.demon]) return;
    fmt::format_to(std::back_inserter(buffer_), "{},{},{},{:.17g},{:.17g},{:.17g}\n",
                   spec_.demons[r.demon].name, r.t, r.closed_at, r.prediction, r.ret, r.weight);
  }
  std::string& buffer() { return buffer_; }

 private:
  const HordeSpec& spec_;
  std::vector<bool> chosen_;
  std::string buffer_;
};

// How a demon's returns were counted, in a few words.
std::string return_note(const HordeSpec& spec, std::size_t d, const ReturnStats& r) {
  const DemonSpec& ds = spec.demons[d];
  if (!spec.engine.online_returns) return "online check off";
  std::string note;
  if (ds.kind == DemonSpec::Kind::kPrediction && ds.policy == spec.behaviour) {
    note = "on-policy";
  } else if (ds.returns == OffPolicyReturn::kMatchedOnly) {
    note = fmt::format("off-policy: only returns along which the behaviour followed the target "
                       "({} excluded)",
                       r.excluded);
  } else if (ds.returns == OffPolicyReturn::kImportanceSampled) {
    note = fmt::format("off-policy: importance-sampled, weight truncated at {} ({} clipped)",
                       ds.return_weight_cap, r.clipped);
  } else {
    note = "behaviour returns (off-policy demon checked as if on-policy)";
  }
  if (r.dropped > 0) note += fmt::format("; {} still open at the horizon or a gap", r.dropped);
  if (r.nonfinite > 0) note += fmt::format("; {} not finite", r.nonfinite);
  return note;
}

Status write_out(std::ofstream& out, std::string& buffer, const std::string& path) {
  out << buffer;
  buffer.clear();
  if (!out) return Status::IOError(path + ": cannot write");
  return Status::Ok();
}

// Opens an output file: appending when resuming into a file that has rows.
Result<bool> open_output(const std::string& path, bool append, std::ofstream* out) {
  std::error_code ec;
  const bool has_rows = append && std::filesystem::exists(path, ec) &&
                        std::filesystem::file_size(path, ec) > 0;
  out->open(path, has_rows ? std::ios::app : std::ios::trunc);
  if (!*out) return Status::IOError(path + ": cannot open for writing");
  return has_rows;
}

int run(const RunFlags& f) {
  const std::string cmd = "run";
  auto spec_r = load_horde_file(f.hordefile);
  if (!spec_r.ok()) {
    print_error(cmd, spec_r.status().message());
    return exit_code_for(spec_r.status());
  }
  const HordeSpec& spec = spec_r.value();
  auto horde_r = Horde::create(spec, {.threads = f.threads});
  if (!horde_r.ok()) {
    print_error(cmd, horde_r.status().message());
    return exit_code_for(horde_r.status());
  }
  Horde& horde = *horde_r.value();

  // Which demons are written: --demons, else those with output = true.
  std::vector<bool> chosen(spec.demons.size(), false);
  if (f.demons.empty()) {
    for (std::size_t d = 0; d < spec.demons.size(); ++d) chosen[d] = spec.demons[d].output;
  } else {
    for (const std::string& name : f.demons) {
      const std::size_t d = spec.find_demon(name);
      if (d == kNone) {
        print_error(cmd, fmt::format("--demons: no demon \"{}\" in {}", name, f.hordefile));
        return kExitUsage;
      }
      chosen[d] = true;
    }
  }
  std::vector<std::size_t> out_demons;
  for (std::size_t d = 0; d < chosen.size(); ++d)
    if (chosen[d]) out_demons.push_back(d);

  // The log, its sensors matched to the horde's by name.
  auto reader_r = SensorimotorLogReader::open(f.log, spec.actions);
  if (!reader_r.ok()) {
    print_error(cmd, reader_r.status().message());
    return exit_code_for(reader_r.status());
  }
  SensorimotorLogReader& log = reader_r.value();
  std::vector<std::size_t> column_of_sensor;
  for (const std::string& s : horde.sensors()) {
    std::size_t c = kNone;
    for (std::size_t j = 0; j < log.sensors().size(); ++j)
      if (log.sensors()[j] == s) c = j;
    if (c == kNone) {
      std::string have;
      for (const std::string& n : log.sensors()) have += (have.empty() ? "" : ", ") + n;
      print_error(cmd, fmt::format("{}: the log has no column \"{}\", a sensor of {} "
                                   "(the log's sensors: {})",
                                   f.log, s, f.hordefile, have));
      return kExitUsage;
    }
    column_of_sensor.push_back(c);
  }

  // Resume: the learning state, and the rows it has already seen.
  std::uint64_t skip_rows = 0;
  if (!f.resume.empty()) {
    const std::string path = (std::filesystem::path(f.resume) / kCheckpointFile).string();
    if (Status s = horde.restore(path); !s.ok()) {
      print_error(cmd, s.message());
      return exit_code_for(s);
    }
    skip_rows = horde.counters().observations;
  }
  if (!f.checkpoint.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(f.checkpoint, ec);
    if (ec) {
      print_error(cmd, fmt::format("--checkpoint {}: cannot create the directory: {}",
                                   f.checkpoint, ec.message()));
      return kExitUsage;
    }
  }

  std::ofstream pred_out, ret_out;
  std::string pred_buffer;
  const std::string returns_path =
      !f.returns.empty() ? f.returns : (f.out.empty() ? "" : f.out + ".returns.csv");
  CsvReturns sink(spec, chosen);
  if (!f.out.empty()) {
    auto r = open_output(f.out, !f.resume.empty(), &pred_out);
    if (!r.ok()) {
      print_error(cmd, r.status().message());
      return exit_code_for(r.status());
    }
    if (!r.value()) {
      pred_buffer += "step,time";
      for (std::size_t d : out_demons) pred_buffer += "," + spec.demons[d].name;
      pred_buffer += "\n";
    }
  }
  if (!returns_path.empty()) {
    auto r = open_output(returns_path, !f.resume.empty(), &ret_out);
    if (!r.ok()) {
      print_error(cmd, r.status().message());
      return exit_code_for(r.status());
    }
    if (!r.value()) sink.buffer() += "demon,step,closed_at,prediction,return,weight\n";
  }
  ReturnSink* sink_ptr = returns_path.empty() ? nullptr : &sink;

  std::vector<double> row_sensors(log.sensors().size());
  std::vector<double> obs(horde.sensors().size());
  SensorimotorRow row{.sensors = row_sensors};
  const auto t0 = std::chrono::steady_clock::now();
  auto last_progress = t0;
  std::uint64_t rows = 0, learned_rows = 0;
  const std::string ckpt_path =
      f.checkpoint.empty() ? "" : (std::filesystem::path(f.checkpoint) / kCheckpointFile).string();
  for (;;) {
    if (f.steps > 0 && learned_rows >= f.steps) break;
    Result<bool> more = log.next(row);
    if (!more.ok()) {
      print_error(cmd, more.status().message());
      return exit_code_for(more.status());
    }
    if (!more.value()) break;
    ++rows;
    if (rows <= skip_rows) continue;
    ++learned_rows;
    for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = row_sensors[column_of_sensor[i]];
    horde.observe(obs, sink_ptr);
    horde.act(row.action, row.b);
    const std::uint64_t step = horde.counters().observations - 1;
    if (pred_out.is_open()) {
      fmt::format_to(std::back_inserter(pred_buffer), "{},{:.17g}", step, row.time);
      const auto p = horde.predictions();
      for (std::size_t d : out_demons) {
        if (horde.has_state()) fmt::format_to(std::back_inserter(pred_buffer), ",{:.9g}", p[d]);
        else pred_buffer += ",";  // a skipped observation: no prediction
      }
      pred_buffer += "\n";
      if (pred_buffer.size() > (1u << 16))
        if (Status s = write_out(pred_out, pred_buffer, f.out); !s.ok()) {
          print_error(cmd, s.message());
          return exit_code_for(s);
        }
    }
    if (ret_out.is_open() && sink.buffer().size() > (1u << 16))
      if (Status s = write_out(ret_out, sink.buffer(), returns_path); !s.ok()) {
        print_error(cmd, s.message());
        return exit_code_for(s);
      }
    if (!ckpt_path.empty() && f.every > 0 && horde.counters().observations % f.every == 0) {
      if (Status s = horde.save(ckpt_path); !s.ok()) {
        print_error(cmd, s.message());
        return exit_code_for(s);
      }
    }
    if ((rows & 255) == 0) {
      const auto now = std::chrono::steady_clock::now();
      if (std::chrono::duration<double>(now - last_progress).count() >= f.progress) {
        last_progress = now;
        const double secs = std::chrono::duration<double>(now - t0).count();
        std::cerr << fmt::format("horde run: {} steps, {:.0f} steps/s, {} frozen\n",
                                 horde.counters().observations,
                                 static_cast<double>(learned_rows) / secs,
                                 horde.counters().frozen);
      }
    }
  }
  if (pred_out.is_open())
    if (Status s = write_out(pred_out, pred_buffer, f.out); !s.ok()) {
      print_error(cmd, s.message());
      return exit_code_for(s);
    }
  if (ret_out.is_open())
    if (Status s = write_out(ret_out, sink.buffer(), returns_path); !s.ok()) {
      print_error(cmd, s.message());
      return exit_code_for(s);
    }
  if (!ckpt_path.empty()) {
    if (Status s = horde.save(ckpt_path); !s.ok()) {
      print_error(cmd, s.message());
      return exit_code_for(s);
    }
  }
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // The summary: throughput, the stream's health, and each demon's error.
  const HordeCounters& c = horde.counters();
  std::cout << fmt::format("{} rows ({} learned from this run), {} transitions learned, "
                           "{:.1f} steps/s with {} thread(s)\n",
                           c.observations, learned_rows, c.updates,
                           secs > 0 ? static_cast<double>(learned_rows) / secs : 0.0, f.threads);
  std::cout << fmt::format("observations skipped for a missing signal: {}; readings held: {}; "
                           "demons frozen: {}\n",
                           c.skipped, c.held, c.frozen);
  std::cout << "demon,returns,mse,rmse,mean_error,mean_prediction,mean_return,frozen_at,note\n";
  bool any_frozen = false;
  for (std::size_t d : out_demons) {
    const ReturnStats& r = horde.return_stats(d);
    const bool fz = horde.frozen(d);
    any_frozen = any_frozen || fz;
    std::cout << fmt::format("{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},\"{}\"\n",
                             spec.demons[d].name, r.count, r.mse, std::sqrt(r.mse), r.mean_error,
                             r.mean_prediction, r.mean_return,
                             fz ? std::to_string(horde.frozen_at(d)) : "", return_note(spec, d, r));
  }
  for (std::size_t d = 0; d < spec.demons.size(); ++d)
    if (!chosen[d] && horde.frozen(d)) any_frozen = true;
  if (any_frozen) {
    for (std::size_t d = 0; d < spec.demons.size(); ++d)
      if (horde.frozen(d))
        std::cerr << fmt::format("horde run: demon \"{}\" diverged at step {} and was frozen\n",
                                 spec.demons[d].name, horde.frozen_at(d));
    return kExitDiverged;
  }
  return kExitOk;
}

}  // namespace

Subcommand add_run_command(CLI::App& app) {
  auto f = std::make_shared<RunFlags>();
  CLI::App* cmd = app.add_subcommand("run", "learn a horde file's demons from a sensorimotor log");
  cmd->add_option("hordefile", f->hordefile, "the horde file (docs/horde-file.md)")->required();
  cmd->add_option("--log", f->log, "the sensorimotor log, CSV (docs/sensorimotor-log.md)")
      ->required();
  cmd->add_option("--out", f->out,
                  "write each step's predictions of the chosen demons here (CSV); the returns "
                  "go to OUT.returns.csv unless --returns is given");
  cmd->add_option("--returns", f->returns, "write each completed online return here (CSV)");
  cmd->add_option("--demons", f->demons, "the demons to write (default: those with output = true)")
      ->delimiter(',');
  cmd->add_option("--checkpoint", f->checkpoint,
                  "save the learning state to DIR/horde.ckpt (at the end, and every --every steps)");
  cmd->add_option("--every", f->every, "with --checkpoint: save every N steps")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--resume", f->resume,
                  "restore DIR/horde.ckpt and continue the log after the rows it has seen");
  cmd->add_option("--threads", f->threads, "worker threads (results do not depend on it)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{256}));
  cmd->add_option("--steps", f->steps, "stop after N rows of this run (default: the whole log)");
  cmd->add_option("--progress", f->progress, "seconds between progress lines on stderr")
      ->check(CLI::PositiveNumber);
  return {cmd, [f] {
            if (f->every > 0 && f->checkpoint.empty()) {
              print_error("run", "--every needs --checkpoint DIR");
              return kExitUsage;
            }
            return run(*f);
          }};
}

}  // namespace horde::cli
