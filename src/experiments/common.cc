#include "experiments/common.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iostream>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "horde/questions/horde_file.h"
#include "horde/run/shipped.h"

namespace horde::experiments {

Result<std::string> shipped_text(std::string_view file) {
  const std::optional<std::string_view> text = shipped_file(file);
  if (!text) return Status::NotFound(fmt::format("no shipped file named \"{}\"", file));
  return std::string(*text);
}

Result<HordeSpec> shipped_horde(std::string_view file) {
  Result<std::string> text = shipped_text(file);
  if (!text.ok()) return text.status();
  return parse_horde_file(text.value(), std::string(file));
}

Result<SweepSpec> shipped_sweep(std::string_view file) {
  Result<std::string> text = shipped_text(file);
  if (!text.ok()) return text.status();
  return parse_sweep_file(text.value(), std::string(file));
}

std::size_t worker_threads(const ExperimentOptions& options) {
  if (options.threads > 0) return options.threads;
  return std::max<std::size_t>(1, std::thread::hardware_concurrency());
}

Status parallel_for(std::size_t n, std::size_t threads,
                    const std::function<Status(std::size_t)>& fn) {
  threads = std::max<std::size_t>(1, std::min(threads, n));
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  Status first = Status::Ok();
  auto work = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      Status s = fn(i);
      if (!s.ok()) {
        std::lock_guard<std::mutex> lock(mu);
        if (first.ok()) first = std::move(s);
      }
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  return first;
}

Result<ProseReport> start_report(std::string_view experiment, const ExperimentOptions& options,
                                 std::string title) {
  Result<ReportTemplate> prose = ReportTemplate::load(fmt::format("{}.md", experiment));
  if (!prose.ok()) return prose.status();
  Result<Report> report = Report::create(options.out_dir, std::move(title));
  if (!report.ok()) return report.status();
  return ProseReport{std::move(report).value(), std::move(prose).value()};
}

TemplateValues demon_values(const DemonSpec& d, std::string_view horde_file, TemplateValues more) {
  TemplateValues v = {{"demon", d.name},
                      {"horde_file", std::string(horde_file)},
                      {"gamma", d.gamma.text},
                      {"lambda", d.lambda.value},
                      {"learner", d.learner.algorithm},
                      {"alpha", d.learner.params.alpha},
                      {"alpha_h", d.learner.params.alpha_h}};
  v.insert(v.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
  return v;
}

TemplateValues wall_time_values(double wall, const ExperimentOptions& options) {
  return {{"wall", wall},
          {"threads", worker_threads(options)},
          {"quick_note", std::string(options.quick ? " (quick mode)" : "")}};
}

void progress(const ExperimentOptions& options, std::string_view name, std::string_view line) {
  if (!options.progress) return;
  std::cerr << fmt::format("horde experiment {}: {}\n", name, line);
}

void SensorWiring::fill(std::span<const double> readings, std::span<double> observation,
                        std::span<double> signals) const {
  for (std::size_t i = 0; i < robot_sensor.size(); ++i) observation[i] = readings[robot_sensor[i]];
  signals_of(observation, signals);
}

void SensorWiring::signals_of(std::span<const double> observation,
                              std::span<double> signals) const {
  for (std::size_t i = 0; i < signals.size(); ++i)
    signals[i] = signal_sensor[i] == kNone ? std::nan("") : observation[signal_sensor[i]];
}

Result<SensorWiring> wire_sensors(std::string_view experiment, const HordeSpec& spec,
                                  const RobotInfo& robot) {
  SensorWiring w;
  w.signal_sensor.assign(spec.signals.size(), kNone);
  for (std::size_t i : spec.sensor_signals()) {
    const auto it =
        std::find_if(robot.sensors.begin(), robot.sensors.end(),
                     [&](const SensorInfo& r) { return r.name == spec.signals[i].sensor; });
    if (it == robot.sensors.end())
      return Status::InvalidArgument(fmt::format("{}: the {} has no sensor \"{}\"", experiment,
                                                 robot.name, spec.signals[i].sensor));
    w.signal_sensor[i] = w.robot_sensor.size();
    w.robot_sensor.push_back(static_cast<std::size_t>(it - robot.sensors.begin()));
  }
  return w;
}

Status check_features_read_sensors(std::string_view experiment, const HordeSpec& spec,
                                   const SensorWiring& wiring, std::size_t set) {
  for (const FeatureComponentConfig& c : spec.feature_sets[set].config.components)
    if (const auto* t = std::get_if<TileCoderConfig>(&c))
      for (const TileInput& in : t->inputs)
        if (wiring.signal_sensor[in.index] == kNone)
          return Status::InvalidArgument(
              fmt::format("{}: the features must read sensors only", experiment));
  return Status::Ok();
}

RunProgress::RunProgress(const ExperimentOptions& options, std::string_view name, std::string what,
                         std::size_t total, std::chrono::seconds period)
    : options_(options),
      name_(name),
      what_(std::move(what)),
      total_(total),
      period_(period),
      last_(std::chrono::steady_clock::now()) {}

void RunProgress::done() {
  std::lock_guard<std::mutex> lock(mu_);
  ++done_;
  const auto now = std::chrono::steady_clock::now();
  if (done_ < total_ && now - last_ < period_) return;
  last_ = now;
  progress(options_, name_, fmt::format("{} {}/{} done", what_, done_, total_));
}

std::pair<double, double> abtd_psi(std::span<const double> pi, std::span<const double> b) {
  double hi = 0.0, lo = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < pi.size(); ++a) {
    const double m = std::max(pi[a], b[a]);
    if (m <= 0.0) continue;  // an action neither policy takes
    hi = std::max(hi, m);
    lo = std::min(lo, m);
  }
  return {1.0 / hi, 1.0 / lo};
}

double mean(std::span<const double> v) {
  if (v.empty()) return std::nan("");
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double standard_error(std::span<const double> v) {
  if (v.size() < 2) return 0.0;
  const double m = mean(v);
  double ss = 0.0;
  for (double x : v) ss += (x - m) * (x - m);
  return std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
}

}  // namespace horde::experiments
