#include "horde/run/runner.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <random>

#include "horde/run/sources.h"
#include "horde/streams/recording.h"
#include "horde/util/atomic_file.h"
#include "horde/util/random.h"

namespace horde {
namespace {

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// Hands the engine's completed returns to the observers that want them.
class ReturnFanout final : public ReturnSink {
 public:
  void on_return(const CompletedReturn& r) override {
    for (RunObserver* o : listeners) o->on_return(r);
  }
  std::vector<RunObserver*> listeners;
};

}  // namespace

struct Runner::Impl {
  Impl(Horde& h, RunnerOptions o) : horde(h), options(std::move(o)) {}

  Result<RunSummary> run(Stream& stream);
  // Ends a run: observers flushed, the recording closed, the checkpoint saved
  // (after an error only when something was learned). Returns `status`, or
  // the first error of finishing.
  Result<RunSummary> finish(Status status, const Stream& stream, RecordingStream* recorder);

  Horde& horde;
  RunnerOptions options;
  std::size_t policy = kNone;  // the behaviour policy, an index of spec().policies
  std::string checkpoint_path;
  std::uint64_t resumed_at = 0;
  bool resumed = false;
  bool ran = false;  // run() was called before: the next is a new trajectory
  // The default behaviour's sampler. std::uniform_real_distribution (not
  // horde::uniform01) because recorded runs and their figures were made with
  // it: the same seed must keep giving the same actions.
  std::mt19937_64 rng;
  std::uniform_real_distribution<double> unit{0.0, 1.0};
  bool told_uniform = false;
  std::vector<RunObserver*> observers;
  ReturnFanout fanout;
  RunSummary summary;
  std::unique_ptr<Excursions> excursions;  // options.excursions, when on
  std::atomic<int> stop_requested{0};      // request_stop()

  // The value of a pending stop request, 0 when none.
  int stop_now() const {
    const int own = stop_requested.load(std::memory_order_relaxed);
    if (own != 0) return own;
    return options.stop != nullptr ? options.stop->load(std::memory_order_relaxed) : 0;
  }
};

Runner::Runner(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Runner::~Runner() = default;

Result<std::unique_ptr<Runner>> Runner::create(Horde& horde, RunnerOptions options) {
  auto impl = std::make_unique<Impl>(horde, std::move(options));
  const RunnerOptions& o = impl->options;
  const HordeSpec& spec = horde.spec();
  impl->policy = spec.behaviour;
  if (!o.behaviour_policy.empty()) {
    impl->policy = spec.find_policy(o.behaviour_policy);
    if (impl->policy == kNone) {
      std::vector<std::string> names;
      for (const PolicySpec& p : spec.policies) names.push_back(p.name);
      return Status::InvalidArgument(
          fmt::format("behaviour policy \"{}\" is not a policy of {} (its policies: {})",
                      o.behaviour_policy, spec.file, join(names)));
    }
  }
  if (!o.checkpoint_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.checkpoint_dir, ec);
    if (ec)
      return Status::IOError(fmt::format("{}: cannot create the checkpoint folder: {}",
                                         o.checkpoint_dir, ec.message()));
    impl->checkpoint_path = (std::filesystem::path(o.checkpoint_dir) / kCheckpointFile).string();
    // A process killed while it wrote the checkpoint left its temporary; the
    // next run in the folder removes it (never one of a running process).
    auto stale = remove_stale_temporaries(impl->checkpoint_path);
    if (stale.ok() && !stale.value().empty() && o.warn)
      o.warn(fmt::format("removed {} temporar{} left by processes that died writing {}: {}",
                         stale.value().size(), stale.value().size() == 1 ? "y" : "ies",
                         impl->checkpoint_path, join(stale.value())));
  }
  if (!o.resume_dir.empty()) {
    const std::string path = (std::filesystem::path(o.resume_dir) / kCheckpointFile).string();
    if (Status s = horde.restore(path); !s.ok()) return s;
    impl->resumed = true;
    impl->resumed_at = horde.counters().observations;
  }
  impl->rng.seed(o.seed * kGoldenGamma + impl->resumed_at);
  if (!o.excursions.policy.empty()) {
    if (o.replay)
      return Status::InvalidArgument(fmt::format(
          "excursions following \"{}\" need a robot that can be told what to do (a simulated "
          "or a live robot): a log's actions are fixed",
          o.excursions.policy));
    if (o.behaviour != nullptr)
      return Status::InvalidArgument(
          "excursions recover by a policy of the horde file at states the horde does not "
          "observe, which a Behaviour cannot be asked about: give behaviour_policy instead");
    auto e = Excursions::create(horde, o.excursions, impl->policy);
    if (!e.ok()) return e.status();
    impl->excursions = std::move(e).value();
  }
  return std::unique_ptr<Runner>(new Runner(std::move(impl)));
}

std::uint64_t Runner::resumed_at() const { return impl_->resumed_at; }
const std::string& Runner::checkpoint_path() const { return impl_->checkpoint_path; }
void Runner::add_observer(RunObserver* observer) { impl_->observers.push_back(observer); }
void Runner::set_state_hook(StateHook* hook) { impl_->options.state_hook = hook; }
Result<RunSummary> Runner::run(Stream& stream) { return impl_->run(stream); }
const RunSummary& Runner::last_summary() const { return impl_->summary; }
const Excursions* Runner::excursions() const { return impl_->excursions.get(); }
void Runner::request_stop(int reason) {
  impl_->stop_requested.store(reason != 0 ? reason : -1, std::memory_order_relaxed);
}

Result<RunSummary> Runner::Impl::run(Stream& stream) {
  const HordeSpec& spec = horde.spec();
  const StreamInfo& info = stream.info();
  summary = RunSummary{};
  summary.resumed_at = horde.counters().observations;

  // The stream's sensors and actions, matched to the horde's by name.
  std::vector<std::size_t> column_of_sensor;
  for (const std::string& s : horde.sensors()) {
    const auto it = std::find(info.sensors.begin(), info.sensors.end(), s);
    if (it == info.sensors.end()) {
      return Status::InvalidArgument(fmt::format(
          "{}: {} reads sensor \"{}\", and the {} has {}", info.source, spec.file, s,
          options.replay ? "log" : "stream",
          missing_sensor_message(s, info.sensors, options.replay ? "column" : "sensor")));
    }
    column_of_sensor.push_back(static_cast<std::size_t>(it - info.sensors.begin()));
  }
  std::vector<std::size_t> stream_action(spec.actions.size());        // horde action -> stream's
  std::vector<std::size_t> horde_action(info.actions.size(), kNone);  // and back
  for (std::size_t a = 0; a < spec.actions.size(); ++a) {
    const auto it = std::find(info.actions.begin(), info.actions.end(), spec.actions[a]);
    if (it == info.actions.end())
      return Status::InvalidArgument(
          fmt::format("{}: has no action \"{}\", an action of {} (its actions: {})", info.source,
                      spec.actions[a], spec.file, join(info.actions)));
    stream_action[a] = static_cast<std::size_t>(it - info.actions.begin());
    horde_action[stream_action[a]] = a;
  }
  if (info.time_step > 0 && std::abs(info.time_step - spec.time_step) > 1e-9 * spec.time_step &&
      options.warn)
    options.warn(
        fmt::format("warning: {} steps every {:g} s but {} says [clock] step = {:g} s; "
                    "timescales in steps will not mean what the file says",
                    info.source, info.time_step, spec.file, spec.time_step));

  std::unique_ptr<RecordingStream> recorder;
  if (!options.record.empty()) {
    auto r = RecordingStream::create(stream, options.record, spec.file);
    if (!r.ok()) return r.status();
    recorder = std::move(r).value();
  }
  Stream& source = recorder ? static_cast<Stream&>(*recorder) : stream;

  // A resumed log goes on where it stopped; a resumed simulation or robot,
  // or a second run, starts afresh: nothing is learned across the restart.
  const bool first = !ran;
  ran = true;
  const bool resuming = first && resumed;
  if (resuming ? !options.replay : horde.has_state()) horde.break_trajectory();
  const std::uint64_t skip_rows = resuming && options.replay ? resumed_at : 0;

  fanout.listeners.clear();
  for (RunObserver* o : observers)
    if (o->wants_returns()) fanout.listeners.push_back(o);
  ReturnSink* sink = fanout.listeners.empty() ? nullptr : &fanout;
  const RunStart start{.horde = &horde,
                       .stream = &stream,
                       .resumed_at = summary.resumed_at,
                       .appending = resuming || !first,
                       .steps = options.steps};
  for (RunObserver* o : observers)
    if (Status s = o->on_start(start); !s.ok()) return finish(s, stream, recorder.get());
  if (excursions != nullptr)
    if (Status s = excursions->start(horde, options.steps, options.seed, summary.resumed_at,
                                     start.appending);
        !s.ok())
      return finish(s, stream, recorder.get());

  const std::size_t n_actions = spec.actions.size();
  std::vector<double> stream_sensors(info.sensors.size());
  std::vector<double> obs(horde.sensors().size());
  std::vector<double> probs(n_actions);
  StreamStep step{.sensors = stream_sensors};
  std::uint64_t& rows = summary.rows;
  std::uint64_t& learned = summary.learned_rows;
  const auto t0 = std::chrono::steady_clock::now();
  Status status;
  // A simulator's physics error (MuJoCo's, thrown from its error callback)
  // ends the run like any other error: outputs written, state saved.
  try {
    for (;;) {
      if (options.steps > 0 && learned >= options.steps) break;
      if (const int why = stop_now(); why != 0) {
        summary.stop_signal = why;
        break;
      }
      Result<bool> more = source.next(step);
      if (!more.ok()) {
        status = more.status();
        break;
      }
      if (!more.value()) {
        // A live stream ends its wait when asked to stop: that is a stop,
        // not the robot's goodbye.
        if (const int why = stop_now(); why != 0)
          summary.stop_signal = why;
        else
          summary.ended_by_stream = true;
        break;
      }
      ++rows;
      if (rows <= skip_rows) continue;
      if (excursions != nullptr && step.has_action) {
        status = Status::InvalidArgument(fmt::format(
            "{}: the robot chose its own action at step {}, and excursions following \"{}\" "
            "need a robot that is told what to do",
            info.source, horde.counters().observations, options.excursions.policy));
        break;
      }
      for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = stream_sensors[column_of_sensor[i]];
      if (excursions != nullptr && excursions->active()) {
        // An excursion's or a recovery's state: not the horde's, nor the observers'.
        std::size_t a = 0;
        double b = 1.0;
        if (Status s = excursions->off_step(obs, a, b); !s.ok()) {
          status = s;
          break;
        }
        if (Status s = source.act(stream_action[a], b); !s.ok()) {
          status = s;
          break;
        }
        continue;
      }
      ++learned;
      horde.observe(obs, sink);
      const std::uint64_t t = horde.counters().observations - 1;
      if (options.state_hook != nullptr && horde.has_state())
        if (Status s = options.state_hook->at_state(horde, t); !s.ok()) {
          status = s;
          break;
        }
      std::size_t a = 0;
      double b = 1.0;
      // Never at the run's last step: the excursion would have no end.
      const bool excursion = excursions != nullptr && horde.has_state() &&
                             (options.steps == 0 || learned < options.steps) &&
                             excursions->begin(horde, t, a, b);
      if (excursion) {
        // A_t, b: the target policy's, drawn by the excursion.
      } else if (step.has_action) {
        if (step.action >= horde_action.size() || horde_action[step.action] == kNone) {
          status = Status::InvalidArgument(
              fmt::format("{}: the robot took action \"{}\", which {} does not name", info.source,
                          step.action < info.actions.size() ? info.actions[step.action]
                                                            : std::to_string(step.action),
                          spec.file));
          break;
        }
        a = horde_action[step.action];
        b = step.b;
      } else if (options.behaviour != nullptr && horde.has_state()) {
        const ActionChoice c = options.behaviour->choose(horde, t);
        if (c.action >= n_actions || !(c.b > 0.0 && c.b <= 1.0)) {
          status = Status::InvalidArgument(fmt::format(
              "the behaviour chose action {} with b = {} at step {}: expected an action below "
              "{} and 0 < b <= 1",
              c.action, c.b, t, n_actions));
          break;
        }
        a = c.action;
        b = c.b;
      } else {
        if (options.behaviour == nullptr && policy == kNone && !told_uniform) {
          told_uniform = true;
          if (options.warn)
            options.warn(
                fmt::format("{} has no [behaviour]: acting uniformly at random", spec.file));
        }
        if (horde.has_state() && policy != kNone && options.behaviour == nullptr)
          horde.policy(policy, probs);
        else
          std::fill(probs.begin(), probs.end(), 1.0 / static_cast<double>(n_actions));
        a = sample_index(probs, unit(rng));
        b = probs[a];
      }
      horde.act(a, b);
      if (Status s = source.act(stream_action[a], b); !s.ok()) {
        status = s;
        break;
      }
      const RunStep rs{.t = t,
                       .time = step.time,
                       .observation = obs,
                       .action = a,
                       .b = b,
                       .has_state = horde.has_state(),
                       .horde = &horde};
      for (RunObserver* o : observers)
        if (Status s = o->on_step(rs); !s.ok()) {
          status = s;
          break;
        }
      if (!status.ok()) break;
      // No transition spans an excursion; its open online returns are abandoned.
      if (excursion) horde.break_trajectory();
      if (!checkpoint_path.empty() && options.checkpoint_every > 0 &&
          horde.counters().observations % options.checkpoint_every == 0)
        if (Status s = horde.save(checkpoint_path); !s.ok()) {
          status = s;
          break;
        }
    }
  } catch (const std::exception& e) {
    status = Status::IOError(fmt::format("{}: {}", info.source, e.what()));
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (summary.stop_signal != 0) stop_requested.store(0, std::memory_order_relaxed);  // used up
  return finish(status, stream, recorder.get());
}

Result<RunSummary> Runner::Impl::finish(Status status, const Stream& stream,
                                        RecordingStream* recorder) {
  summary.counters = horde.counters();
  summary.stream = stream.counters();
  summary.events = stream.events();
  for (RunObserver* o : observers) {
    Status s = o->on_end(summary, status);
    if (status.ok() && !s.ok()) status = s;
  }
  if (excursions != nullptr) {
    Status s = excursions->finish();
    if (status.ok() && !s.ok()) status = s;
  }
  if (recorder != nullptr) {
    Status s = recorder->close();
    if (status.ok() && !s.ok()) status = s;
  }
  if (!checkpoint_path.empty()) {
    if (status.ok()) {
      if (Status s = horde.save(checkpoint_path); !s.ok()) return s;
      summary.checkpoint = checkpoint_path;
    } else if (summary.learned_rows > 0) {
      // Learned state is never lost to a bad line or a dropped connection.
      if (horde.save(checkpoint_path).ok()) summary.checkpoint = checkpoint_path;
    }
  }
  if (!status.ok()) return status;
  return summary;
}

}  // namespace horde
