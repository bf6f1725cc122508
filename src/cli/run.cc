#include "cli/run.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "horde/run/run_report.h"
#include "horde/engine/horde.h"
#include "horde/questions/horde_file.h"
#include "horde/robots/robot.h"
#include "horde/streams/live_stream.h"
#include "horde/streams/log_stream.h"
#include "horde/streams/recording.h"
#include "horde/streams/robot_stream.h"
#include "horde/run/shipped.h"

namespace horde::cli {
namespace {

struct RunFlags {
  std::string hordefile;
  // The source: exactly one (none, with no horde file: the default run).
  std::string log;
  std::string robot;
  std::string live;
  // The simulated robot.
  std::uint64_t seed = 1;
  double noise = 1.0;
  std::vector<std::string> settings;  // KEY=VALUE
  // Outputs.
  std::string out;
  std::string returns;
  std::vector<std::string> demons;
  std::string record;
  std::string report;
  std::vector<std::string> plot;
  std::string checkpoint;
  std::size_t every = 0;
  std::string resume;
  std::size_t threads = 1;
  std::size_t steps = 0;  // 0: the whole log (required with --robot)
  double progress = 2.0;  // seconds between progress lines
  bool quiet = false;
};

constexpr const char* kCheckpointFile = "horde.ckpt";
// The default run: the embedded horde on the simulated Critterbot.
constexpr const char* kDefaultHorde = "critterbot.toml";
constexpr std::size_t kDefaultSteps = 30000;
constexpr const char* kDefaultReportDir = "horde-run";
const std::vector<std::string> kDefaultPlots = {"time_to_obstacle", "time_to_stop",
                                                "ir0_in_8", "light0_in_32"};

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

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// The horde file: the one named, or the embedded default.
Result<HordeSpec> load_spec(const RunFlags& f) {
  if (!f.hordefile.empty()) return load_horde_file(f.hordefile);
  const std::optional<std::string_view> text = shipped_file(kDefaultHorde);
  if (!text) return Status::NotFound(fmt::format("the default horde {} is not built in", kDefaultHorde));
  return parse_horde_file(std::string(*text), fmt::format("(built in) {}", kDefaultHorde));
}

// The simulated robot, with the action set that holds the horde's actions
// and the horde's time step.
Result<std::unique_ptr<Stream>> open_robot(const RunFlags& f, const HordeSpec& spec,
                                           std::uint64_t reseed) {
  auto probe = make_robot(f.robot, {.seed = f.seed});
  if (!probe.ok()) return probe.status();
  const RobotInfo& info = probe.value()->info();
  std::string action_set;
  for (const ActionSet& as : info.action_sets) {
    bool all = true;
    for (const std::string& a : spec.actions)
      all = all && std::find(as.actions.begin(), as.actions.end(), a) != as.actions.end();
    if (all) {
      action_set = as.name;
      break;
    }
  }
  if (action_set.empty()) {
    std::string sets;
    for (const ActionSet& as : info.action_sets)
      sets += fmt::format("\n  {}: {}", as.name, join(as.actions));
    return Status::InvalidArgument(fmt::format(
        "{}: the horde's actions ({}) are not all in one action set of the {}; its action "
        "sets:{}",
        spec.file, join(spec.actions), info.name, sets));
  }
  RobotOptions o{.seed = reseed, .time_step = spec.time_step, .action_set = action_set,
                 .noise = f.noise};
  for (const std::string& kv : f.settings) {
    const std::size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0)
      return Status::InvalidArgument(
          fmt::format("--set {}: expected NAME=VALUE (e.g. --set floor=wood)", kv));
    o.settings.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
  }
  auto robot = make_robot(f.robot, o);
  if (!robot.ok()) {
    const std::string& m = robot.status().message();
    if (m.find("time step") == std::string::npos) return robot.status();
    return Status::InvalidArgument(fmt::format("{} (the horde file {} asks for [clock] step = "
                                               "{:g} s)",
                                               m, spec.file, spec.time_step));
  }
  return std::unique_ptr<Stream>(
      new RobotStream(std::move(robot).value(), {.steps = f.steps, .seed = reseed}));
}

int run(RunFlags f) {
  const std::string cmd = "run";
  const bool default_run = f.hordefile.empty();
  const int n_sources = !f.log.empty() + !f.robot.empty() + !f.live.empty();
  if (n_sources > 1) {
    print_error(cmd, "give one source: --log, --robot or --live");
    return kExitUsage;
  }
  if (default_run) {
    if (n_sources == 0) f.robot = "critterbot";
    if (f.steps == 0 && f.robot == "critterbot" && f.log.empty()) f.steps = kDefaultSteps;
    if (f.report.empty()) f.report = kDefaultReportDir;
    if (f.plot.empty()) f.plot = kDefaultPlots;
  } else if (n_sources == 0) {
    print_error(cmd, fmt::format("{}: where does the experience come from? Give --robot NAME "
                                 "(`horde robots` lists them), --log LOG.csv or --live ADDRESS",
                                 f.hordefile));
    return kExitUsage;
  }
  if (!f.robot.empty() && f.steps == 0) {
    print_error(cmd, "--robot needs --steps N (a simulator never ends by itself)");
    return kExitUsage;
  }

  // An output must never be the log being read (or its sidecar).
  if (!f.log.empty()) {
    std::vector<std::string> outputs = {f.out, f.returns, f.record};
    if (!f.record.empty()) outputs.push_back(sidecar_path(f.record));
    if (!f.out.empty() && f.returns.empty()) outputs.push_back(f.out + ".returns.csv");
    for (const std::string& o : outputs) {
      if (o.empty()) continue;
      std::error_code ec;
      for (const std::string& in : {f.log, sidecar_path(f.log)})
        if (std::filesystem::weakly_canonical(o, ec) ==
            std::filesystem::weakly_canonical(in, ec)) {
          print_error(cmd, fmt::format("{} is both an output and the log {} (or its sidecar): "
                                       "it would be overwritten while it is read",
                                       o, f.log));
          return kExitUsage;
        }
    }
  }

  auto spec_r = load_spec(f);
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
        print_error(cmd, fmt::format("--demons: no demon \"{}\" in {}", name, spec.file));
        return kExitUsage;
      }
      chosen[d] = true;
    }
  }
  // With a report, the plotted demons are the ones written (a default run
  // has a thousand demons: their every prediction would be most of the time).
  std::vector<std::string> plotted;
  if (!f.report.empty()) {
    const bool builtin_plots = default_run && f.plot == kDefaultPlots;
    for (const std::string& name : f.plot)
      if (spec.find_demon(name) != kNone) plotted.push_back(name);
      else if (!builtin_plots) {
        print_error(cmd, fmt::format("--plot: no demon \"{}\" in {}", name, spec.file));
        return kExitUsage;
      }
    if (plotted.empty())  // the first demon of the first few groups
      for (std::size_t d = 0; d < spec.demons.size() && plotted.size() < 4; ++d)
        if (d == 0 || spec.demons[d].where.line != spec.demons[d - 1].where.line)
          plotted.push_back(spec.demons[d].name);
    if (f.demons.empty() && f.out.empty()) chosen.assign(spec.demons.size(), false);
    for (const std::string& name : plotted) chosen[spec.find_demon(name)] = true;
    std::error_code ec;
    std::filesystem::create_directories(f.report, ec);
    if (ec) {
      print_error(cmd, fmt::format("--report {}: cannot create the directory: {}", f.report,
                                   ec.message()));
      return kExitUsage;
    }
    if (f.out.empty()) f.out = (std::filesystem::path(f.report) / "predictions.csv").string();
    if (f.returns.empty())
      f.returns = (std::filesystem::path(f.report) / "returns.csv").string();
  }
  std::vector<std::size_t> out_demons;
  for (std::size_t d = 0; d < chosen.size(); ++d)
    if (chosen[d]) out_demons.push_back(d);

  // Resume: the learning state first, since a robot's seed depends on it.
  std::uint64_t resumed_at = 0;
  if (!f.resume.empty()) {
    const std::string path = (std::filesystem::path(f.resume) / kCheckpointFile).string();
    if (Status s = horde.restore(path); !s.ok()) {
      print_error(cmd, s.message());
      return exit_code_for(s);
    }
    resumed_at = horde.counters().observations;
    // A log goes on where it stopped; a simulation or a robot starts afresh,
    // so nothing is learned across the restart.
    if (f.log.empty()) horde.break_trajectory();
  }

  // The source.
  std::unique_ptr<Stream> source;
  if (!f.log.empty()) {
    auto s = LogStream::open(f.log, spec.actions);
    if (!s.ok()) {
      print_error(cmd, s.status().message());
      return exit_code_for(s.status());
    }
    source = std::move(s).value();
  } else if (!f.robot.empty()) {
    // A resumed simulation starts a fresh episode with a seed of its own.
    auto s = open_robot(f, spec, f.seed + resumed_at);
    if (!s.ok()) {
      print_error(cmd, s.status().message());
      return exit_code_for(s.status());
    }
    source = std::move(s).value();
  } else {
    auto s = f.live == "stdio" ? LiveStream::open_stdio() : LiveStream::connect(f.live);
    if (!s.ok()) {
      print_error(cmd, s.status().message());
      return exit_code_for(s.status());
    }
    source = std::move(s).value();
  }
  const StreamInfo& sinfo = source->info();

  // The stream's sensors and actions matched to the horde's by name.
  std::vector<std::size_t> column_of_sensor;
  for (const std::string& s : horde.sensors()) {
    const auto it = std::find(sinfo.sensors.begin(), sinfo.sensors.end(), s);
    if (it == sinfo.sensors.end()) {
      if (f.log.empty())
        print_error(cmd, fmt::format("{}: the stream has no sensor \"{}\", a sensor of {} (its "
                                     "sensors: {})",
                                     sinfo.source, s, spec.file, join(sinfo.sensors)));
      else
        print_error(cmd, fmt::format("{}: the log has no column \"{}\", a sensor of {} (the "
                                     "log's sensors: {})",
                                     f.log, s, spec.file, join(sinfo.sensors)));
      return kExitUsage;
    }
    column_of_sensor.push_back(static_cast<std::size_t>(it - sinfo.sensors.begin()));
  }
  std::vector<std::size_t> stream_action(spec.actions.size());  // horde action -> stream's
  std::vector<std::size_t> horde_action(sinfo.actions.size(), kNone);  // and back
  for (std::size_t a = 0; a < spec.actions.size(); ++a) {
    const auto it = std::find(sinfo.actions.begin(), sinfo.actions.end(), spec.actions[a]);
    if (it == sinfo.actions.end()) {
      print_error(cmd, fmt::format("{}: has no action \"{}\", an action of {} (its actions: {})",
                                   sinfo.source, spec.actions[a], spec.file,
                                   join(sinfo.actions)));
      return kExitUsage;
    }
    stream_action[a] = static_cast<std::size_t>(it - sinfo.actions.begin());
    horde_action[stream_action[a]] = a;
  }
  bool told_uniform = false;  // said once, when the horde first chooses an action

  if (sinfo.time_step > 0 && std::abs(sinfo.time_step - spec.time_step) > 1e-9 * spec.time_step &&
      !f.quiet)
    std::cerr << fmt::format("horde run: warning: {} steps every {:g} s but {} says [clock] step "
                             "= {:g} s; timescales in steps will not mean what the file says\n",
                             sinfo.source, sinfo.time_step, spec.file, spec.time_step);
  std::unique_ptr<RecordingStream> recorder;
  if (!f.record.empty()) {
    auto r = RecordingStream::create(*source, f.record, spec.file);
    if (!r.ok()) {
      print_error(cmd, r.status().message());
      return exit_code_for(r.status());
    }
    recorder = std::move(r).value();
  }
  Stream& stream = recorder ? static_cast<Stream&>(*recorder) : *source;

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
  // A resumed log run appends to its outputs; a resumed live or simulated
  // run too (its steps continue the count).
  const bool append = !f.resume.empty();
  if (!f.out.empty()) {
    auto r = open_output(f.out, append, &pred_out);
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
    auto r = open_output(returns_path, append, &ret_out);
    if (!r.ok()) {
      print_error(cmd, r.status().message());
      return exit_code_for(r.status());
    }
    if (!r.value()) sink.buffer() += "demon,step,closed_at,prediction,return,weight\n";
  }
  ReturnSink* sink_ptr = returns_path.empty() ? nullptr : &sink;
  GroupErrors groups(horde);
  if (resumed_at > 0) groups.sample(horde, resumed_at, /*record=*/false);  // the restored returns
  const std::uint64_t sample_every =
      std::max<std::uint64_t>(100, (f.steps > 0 ? f.steps : 100000) / 100);

  // The behaviour: the horde's policy, else uniform; sampled from a seeded
  // generator so that a simulated run is repeatable.
  std::mt19937_64 rng(f.seed * 0x9E3779B97F4A7C15ull + resumed_at);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> probs(spec.actions.size());

  std::vector<double> stream_sensors(sinfo.sensors.size());
  std::vector<double> obs(horde.sensors().size());
  StreamStep step{.sensors = stream_sensors};
  const auto t0 = std::chrono::steady_clock::now();
  auto last_progress = t0;
  std::uint64_t rows = 0, learned_rows = 0;
  const std::uint64_t skip_rows = f.log.empty() ? 0 : resumed_at;
  const std::string ckpt_path =
      f.checkpoint.empty() ? "" : (std::filesystem::path(f.checkpoint) / kCheckpointFile).string();
  bool ended_by_source = false;
  auto fail = [&](const Status& s) {
    print_error(cmd, s.message());
    // What was computed is written, so that a resumed run continues the files.
    if (pred_out.is_open()) (void)write_out(pred_out, pred_buffer, f.out);
    if (ret_out.is_open()) (void)write_out(ret_out, sink.buffer(), returns_path);
    // Learned state is never lost to a bad line or a dropped connection.
    if (!ckpt_path.empty() && learned_rows > 0) {
      if (Status c = horde.save(ckpt_path); c.ok())
        std::cerr << fmt::format("horde run: the learning state was saved to {}\n", ckpt_path);
    }
    return exit_code_for(s);
  };
  // A simulator's physics error (MuJoCo's, thrown from its error callback)
  // ends the run like any other error: outputs written, state saved.
  try {
    for (;;) {
      if (f.steps > 0 && learned_rows >= f.steps) break;
      Result<bool> more = stream.next(step);
      if (!more.ok()) return fail(more.status());
      if (!more.value()) {
        ended_by_source = true;
        break;
      }
      ++rows;
      if (rows <= skip_rows) continue;
      ++learned_rows;
      for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = stream_sensors[column_of_sensor[i]];
      horde.observe(obs, sink_ptr);
      std::size_t a = 0;
      double b = 1.0;
      if (step.has_action) {
        a = f.log.empty() ? horde_action[step.action] : step.action;
        b = step.b;
        if (a == kNone)
          return fail(Status::InvalidArgument(fmt::format(
              "{}: the robot took action \"{}\", which {} does not name", sinfo.source,
              sinfo.actions[step.action], spec.file)));
      } else {
        if (spec.behaviour == kNone && !told_uniform && !f.quiet) {
          told_uniform = true;
          std::cerr << fmt::format(
              "horde run: {} has no [behaviour]: acting uniformly at random\n", spec.file);
        }
        if (!(horde.has_state() && horde.behaviour(probs)))
          std::fill(probs.begin(), probs.end(), 1.0 / static_cast<double>(probs.size()));
        const double u = unit(rng);
        double c = 0.0;
        a = probs.size() - 1;
        for (std::size_t i = 0; i < probs.size(); ++i) {
          c += probs[i];
          if (u < c && probs[i] > 0.0) {
            a = i;
            break;
          }
        }
        while (probs[a] <= 0.0 && a > 0) --a;  // rounding left u past the last non-zero
        b = probs[a];
      }
      horde.act(a, b);
      if (Status s = stream.act(stream_action[a], b); !s.ok()) return fail(s);
      const std::uint64_t t = horde.counters().observations - 1;
      if (pred_out.is_open()) {
        fmt::format_to(std::back_inserter(pred_buffer), "{},{:.17g}", t, step.time);
        const auto p = horde.predictions();
        for (std::size_t d : out_demons) {
          if (horde.has_state()) fmt::format_to(std::back_inserter(pred_buffer), ",{:.9g}", p[d]);
          else pred_buffer += ",";  // a skipped observation: no prediction
        }
        pred_buffer += "\n";
        if (pred_buffer.size() > (1u << 16))
          if (Status s = write_out(pred_out, pred_buffer, f.out); !s.ok()) return fail(s);
      }
      if (ret_out.is_open() && sink.buffer().size() > (1u << 16))
        if (Status s = write_out(ret_out, sink.buffer(), returns_path); !s.ok()) return fail(s);
      if (!ckpt_path.empty() && f.every > 0 && horde.counters().observations % f.every == 0)
        if (Status s = horde.save(ckpt_path); !s.ok()) return fail(s);
      if (!f.report.empty() && horde.counters().observations % sample_every == 0)
        groups.sample(horde, horde.counters().observations);
      if ((rows & 63) == 0 && !f.quiet) {
        const auto now = std::chrono::steady_clock::now();
        if (std::chrono::duration<double>(now - last_progress).count() >= f.progress) {
          last_progress = now;
          const double secs = std::chrono::duration<double>(now - t0).count();
          const double rate = static_cast<double>(learned_rows) / secs;
          std::string line = fmt::format("horde run: {} steps", horde.counters().observations);
          if (f.steps > 0 && (!f.robot.empty() || default_run))
            line += fmt::format(" of {} ({:.0f}%, {:.0f} s left)", f.steps + resumed_at,
                                100.0 * static_cast<double>(learned_rows) /
                                    static_cast<double>(f.steps),
                                static_cast<double>(f.steps - learned_rows) / rate);
          line += fmt::format(", {:.0f} steps/s, {} frozen", rate, horde.counters().frozen);
          const StreamCounters sc = stream.counters();
          if (!f.live.empty())
            line += fmt::format(", {} malformed, {} missed deadlines", sc.malformed,
                                sc.missed_deadlines);
          std::cerr << line << "\n";
        }
      }
    }
  } catch (const std::exception& e) {
    return fail(Status::IOError(fmt::format("{}: {}", sinfo.source, e.what())));
  }
  if (pred_out.is_open())
    if (Status s = write_out(pred_out, pred_buffer, f.out); !s.ok()) return fail(s);
  if (ret_out.is_open())
    if (Status s = write_out(ret_out, sink.buffer(), returns_path); !s.ok()) return fail(s);
  pred_out.close();
  ret_out.close();
  if (recorder)
    if (Status s = recorder->close(); !s.ok()) return fail(s);
  if (!ckpt_path.empty()) {
    if (Status s = horde.save(ckpt_path); !s.ok()) {
      print_error(cmd, s.message());
      return exit_code_for(s);
    }
  }
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!f.live.empty() && ended_by_source && !f.quiet)
    std::cerr << fmt::format(
        "horde run: the robot ended the session after {} steps{}\n", learned_rows,
        ckpt_path.empty() ? "" : fmt::format("; the state is saved: resume with --resume {}",
                                             f.checkpoint));

  // The summary: throughput, the stream's health, and each demon's error.
  // With --live stdio, stdout is the robot's channel: the summary goes to stderr.
  std::ostream& summary = f.live == "stdio" ? std::cerr : std::cout;
  const HordeCounters& c = horde.counters();
  const StreamCounters sc = stream.counters();
  summary << fmt::format("{} rows ({} learned from this run), {} transitions learned, "
                           "{:.1f} steps/s with {} thread(s)\n",
                           c.observations, learned_rows, c.updates,
                           secs > 0 ? static_cast<double>(learned_rows) / secs : 0.0, f.threads);
  summary << fmt::format("observations skipped for a missing signal: {}; readings held: {}; "
                           "demons frozen: {}\n",
                           c.skipped, c.held, c.frozen);
  if (!f.live.empty())
    summary << fmt::format("stream: {} observations, {} malformed lines skipped, {} missed "
                             "deadlines, {} late observations\n",
                             sc.observations, sc.malformed, sc.missed_deadlines,
                             sc.late_observations);
  const auto events = stream.events();
  if (!events.empty()) {
    std::string line;
    for (const auto& [name, n] : events) line += fmt::format("{}{} {}", line.empty() ? "" : ", ", name, n);
    summary << fmt::format("{}: {}\n", sinfo.robot.empty() ? sinfo.source : sinfo.robot, line);
  }
  const bool brief = out_demons.size() > 50;
  if (!brief) {
    summary << "demon,returns,mse,rmse,mean_error,mean_prediction,mean_return,frozen_at,note\n";
    for (std::size_t d : out_demons) {
      const ReturnStats& r = horde.return_stats(d);
      summary << fmt::format("{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},\"{}\"\n",
                               spec.demons[d].name, r.count, r.mse, std::sqrt(r.mse),
                               r.mean_error, r.mean_prediction, r.mean_return,
                               horde.frozen(d) ? std::to_string(horde.frozen_at(d)) : "",
                               return_note(spec, d, r));
    }
  }

  if (!f.report.empty()) {
    groups.sample(horde, horde.counters().observations);
    nlohmann::json j;
    j["horde_file"] = spec.file;
    j["source"] = sinfo.source;
    j["robot"] = sinfo.robot;
    j["seed"] = f.log.empty() && f.live.empty() ? f.seed : sinfo.seed;
    for (const auto& [name, n] : events) j["robot_counters"][name] = n;
    j["time_step"] = spec.time_step;
    j["steps"] = c.observations;
    j["steps_this_run"] = learned_rows;
    j["seconds"] = secs;
    j["steps_per_second"] = secs > 0 ? static_cast<double>(learned_rows) / secs : 0.0;
    j["threads"] = f.threads;
    j["demons"] = spec.demons.size();
    j["frozen"] = c.frozen;
    j["skipped"] = c.skipped;
    j["memory_bytes"] = horde.memory_bytes();
    j["actions"] = spec.actions;
    const std::string title =
        fmt::format("horde run: {} demons on {}, {} steps", spec.demons.size(), sinfo.source,
                    c.observations);
    auto r = write_report({.dir = f.report, .title = title, .predictions_csv = f.out,
                           .returns_csv = returns_path, .plotted = plotted,
                           .run_json = j.dump(2) + "\n"},
                          horde, groups);
    if (!r.ok()) {
      print_error(cmd, r.status().message());
      return exit_code_for(r.status());
    }
    if (!r.value().empty()) std::cerr << "horde run: " << r.value() << "\n";
    summary << fmt::format("report: {}\n",
                             (std::filesystem::path(f.report) / "report.md").string());
  }

  bool any_frozen = false;
  for (std::size_t d = 0; d < spec.demons.size(); ++d)
    if (horde.frozen(d)) {
      any_frozen = true;
      std::cerr << fmt::format("horde run: demon \"{}\" diverged at step {} and was frozen\n",
                               spec.demons[d].name, horde.frozen_at(d));
    }
  return any_frozen ? kExitDiverged : kExitOk;
}

}  // namespace

Subcommand add_run_command(CLI::App& app) {
  auto f = std::make_shared<RunFlags>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "learn a horde file's demons from a simulated robot, a log or a live robot (no "
      "arguments: the default horde on the simulated Critterbot, with a report)");
  cmd->add_option("hordefile", f->hordefile,
                  "the horde file (docs/horde-file.md); default: the built-in Critterbot horde");
  auto* log = cmd->add_option("--log", f->log,
                              "replay a sensorimotor log, CSV (docs/sensorimotor-log.md)");
  auto* robot = cmd->add_option("--robot", f->robot,
                                "run on a simulated robot (`horde robots` lists them)");
  auto* live = cmd->add_option("--live", f->live,
                               "a live robot: tcp://HOST:PORT or stdio (docs/live-robot.md)");
  log->excludes(robot)->excludes(live);
  robot->excludes(live);
  cmd->add_option("--seed", f->seed, "the simulated robot's seed and the behaviour's");
  cmd->add_option("--noise", f->noise, "scale the simulated sensors' noise (0 = none)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--set", f->settings,
                  "a robot setting NAME=VALUE, e.g. --set floor=wood (repeatable)");
  cmd->add_option("--out", f->out,
                  "write each step's predictions of the chosen demons here (CSV); the returns "
                  "go to OUT.returns.csv unless --returns is given");
  cmd->add_option("--returns", f->returns, "write each completed online return here (CSV)");
  cmd->add_option("--demons", f->demons, "the demons to write (default: those with output = true)")
      ->delimiter(',');
  cmd->add_option("--record", f->record,
                  "record the stream to this sensorimotor log (CSV, with a .json sidecar)");
  cmd->add_option("--report", f->report,
                  "write DIR/report.md with plots of the demons' errors (default run: "
                  "horde-run/)");
  cmd->add_option("--plot", f->plot,
                  "with --report: the demons whose predictions and returns are plotted")
      ->delimiter(',');
  cmd->add_option("--checkpoint", f->checkpoint,
                  "save the learning state to DIR/horde.ckpt (at the end, and every --every steps)");
  cmd->add_option("--every", f->every, "with --checkpoint: save every N steps")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--resume", f->resume,
                  "restore DIR/horde.ckpt and go on (a log: after the rows it has seen)");
  cmd->add_option("--threads", f->threads, "worker threads (results do not depend on it)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{256}));
  cmd->add_option("--steps", f->steps,
                  "stop after N steps of this run (a log: default the whole log; a robot: "
                  "required; the default run: 30000)");
  cmd->add_option("--progress", f->progress, "seconds between progress lines on stderr")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--quiet", f->quiet, "no progress lines");
  return {cmd, [f] {
            if (f->every > 0 && f->checkpoint.empty()) {
              print_error("run", "--every needs --checkpoint DIR");
              return kExitUsage;
            }
            return run(*f);
          }};
}

}  // namespace horde::cli
