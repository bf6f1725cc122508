#include "bench/measurements.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <span>

#include "bench/workloads.h"
#include "horde/engine/horde.h"
#include "horde/features/feature_set.h"
#include "horde/learners/registry.h"

namespace horde::bench {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kNaN = kBenchNaN;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

constexpr std::size_t kBlock = 100;

}  // namespace

std::vector<Workload> workloads(const std::string& which) {
  std::vector<Workload> out;
  if (which == "nexting" || which == "all")
    // The robot turns once in about 60 steps, so after 100 the traces of
    // every timescale hold about every feature they will ever hold.
    out.push_back({.name = "nexting",
                   .build =
                       [](std::size_t d) {
                         return nexting_spec({.cumulants = std::max<std::size_t>(1, 1000 / d)});
                       },
                   .warmup = 100,
                   .steps = 100});
  if (which == "scaling" || which == "all")
    // rho is 0 on 4 steps in 5, so the traces are short from the first step.
    out.push_back({.name = "scaling",
                   .build =
                       [](std::size_t d) {
                         return scaling_spec({.demons = std::max<std::size_t>(1, 8000 / d),
                                              .policies = std::max<std::size_t>(1, 300 / d)});
                       },
                   .warmup = 30,
                   .steps = 100});
  return out;
}

Shape shape_of(const HordeSpec& spec) {
  Shape s;
  s.demons = spec.demons.size();
  std::vector<bool> target(spec.policies.size(), false);
  for (const DemonSpec& d : spec.demons)
    if (d.policy < target.size()) target[d.policy] = true;
  s.policies = static_cast<std::size_t>(std::count(target.begin(), target.end(), true));
  s.on_policy = spec.behaviour < target.size() && target[spec.behaviour] && s.policies == 1;
  std::vector<std::size_t> n(spec.feature_sets.size(), 0);
  for (std::size_t f = 0; f < spec.feature_sets.size(); ++f) {
    Result<FeatureSet> fs = FeatureSet::create(spec.feature_sets[f].config);
    if (!fs.ok()) continue;
    n[f] = fs.value().size();
    if (f == 0) {
      s.features = fs.value().size();
      s.max_active = fs.value().max_active();
    }
  }
  for (const DemonSpec& d : spec.demons) {
    if (s.learners.find(d.learner.algorithm) == std::string::npos)
      s.learners += (s.learners.empty() ? "" : ",") + d.learner.algorithm;
    const LearnerInfo* info = find_learner(d.learner.algorithm);
    const double vectors = info != nullptr && info->has_h ? 2.0 : 1.0;
    s.state_bytes += vectors * sizeof(float) * static_cast<double>(n[d.feature_set]);
  }
  return s;
}

namespace {

// Feeds `learners` (the engine or the per-demon objects) `warmup + steps`
// steps of the stream, timing the last `steps`: observe(S_t), the behaviour
// at S_t and act(A_t). The stream's own work is not timed (but is in the
// process CPU time). `after(t)` runs after every step, outside the timing.
template <typename Observe, typename Behaviour, typename Act, typename After>
void drive(SyntheticStream& stream, std::span<double> probs, std::size_t warmup, std::size_t steps,
           Throughput* out, Observe&& observe, Behaviour&& behaviour, Act&& act, After&& after) {
  Clock::duration timed{};
  double cpu0 = 0.0;
  for (std::size_t t = 1; t <= warmup + steps; ++t) {
    if (t == warmup + 1) cpu0 = cpu_seconds();
    const Clock::time_point t0 = Clock::now();
    observe(stream.sensors());
    behaviour(probs);
    const Clock::time_point t1 = Clock::now();
    const std::size_t a = stream.act(probs);
    const Clock::time_point t2 = Clock::now();
    act(a, probs[a]);
    const Clock::time_point t3 = Clock::now();
    if (t > warmup) timed += (t1 - t0) + (t3 - t2);
    after(t);
  }
  out->steps = steps;
  out->step_s = seconds(timed) / static_cast<double>(steps);
  out->cpu_step_s = (cpu_seconds() - cpu0) / static_cast<double>(steps);
}

}  // namespace

Result<Throughput> run_engine(const HordeSpec& spec, std::size_t threads, std::uint64_t seed,
                              std::size_t warmup, std::size_t steps, std::size_t snapshot) {
  Throughput r;
  const Clock::time_point t0 = Clock::now();
  Result<std::unique_ptr<Horde>> made = Horde::create(spec, {.threads = threads});
  if (!made.ok()) return made.status();
  Horde& engine = *made.value();
  r.create_s = seconds(Clock::now() - t0);
  r.units = engine.units().size();
  r.memory_bytes = static_cast<double>(engine.memory_bytes());
  SyntheticStream stream(spec, seed);
  std::vector<double> probs(spec.actions.size());
  double bytes = 0.0;
  drive(
      stream, probs, warmup, steps, &r, [&](std::span<const double> s) { engine.observe(s); },
      [&](std::span<double> p) { engine.behaviour(p); },
      [&](std::size_t a, double b) { engine.act(a, b); },
      [&](std::size_t t) {
        if (t > warmup) bytes += engine.bytes_touched_per_step();
        if (t == snapshot) r.values.assign(engine.values().begin(), engine.values().end());
      });
  r.bytes_per_step = bytes / static_cast<double>(steps);
  r.rss = resident();
  r.measured = true;
  return r;
}

Result<Throughput> run_per_demon(const HordeSpec& spec, std::uint64_t seed, std::size_t warmup,
                                 std::size_t steps) {
  Throughput r;
  const Clock::time_point t0 = Clock::now();
  Result<std::unique_ptr<PerDemonLearners>> made = PerDemonLearners::create(spec);
  if (!made.ok()) return made.status();
  PerDemonLearners& learners = *made.value();
  r.create_s = seconds(Clock::now() - t0);
  r.memory_bytes = static_cast<double>(learners.memory_bytes());
  SyntheticStream stream(spec, seed);
  const std::vector<double>& fixed = spec.policies[spec.behaviour].probabilities;
  std::vector<double> probs(spec.actions.size());
  drive(
      stream, probs, warmup, steps, &r, [&](std::span<const double> s) { learners.observe(s); },
      [&](std::span<double> p) { std::copy(fixed.begin(), fixed.end(), p.begin()); },
      [&](std::size_t a, double b) { learners.act(a, b); }, [](std::size_t) {});
  r.values.assign(learners.values().begin(), learners.values().end());
  r.rss = resident();
  r.measured = true;
  return r;
}

Result<ConstantCost> run_constant_cost(const HordeSpec& spec, std::size_t threads,
                                       std::uint64_t seed, std::size_t early_first,
                                       std::size_t late_first, std::size_t length) {
  ConstantCost c;
  c.demons = spec.demons.size();
  c.peak_reset = reset_peak_resident();
  const Clock::time_point start = Clock::now();
  Result<std::unique_ptr<Horde>> made = Horde::create(spec, {.threads = threads});
  if (!made.ok()) return made.status();
  Horde& engine = *made.value();
  c.units = engine.units().size();
  SyntheticStream stream(spec, seed);
  std::vector<double> probs(spec.actions.size());
  std::vector<double> durations(length);
  c.early.first = early_first;
  c.late.first = late_first;
  c.early.length = c.late.length = length;
  double cpu0 = 0.0, bytes = 0.0;
  for (std::size_t t = 1; t <= late_first + length; ++t) {
    Window* w = t > early_first && t <= early_first + length ? &c.early
                : t > late_first                             ? &c.late
                                                             : nullptr;
    if (w != nullptr && t == w->first + 1) {
      bytes = 0.0;
      cpu0 = cpu_seconds();
    }
    const Clock::time_point t0 = Clock::now();
    engine.observe(stream.sensors());
    engine.behaviour(probs);
    const Clock::time_point t1 = Clock::now();
    const std::size_t a = stream.act(probs);
    const Clock::time_point t2 = Clock::now();
    engine.act(a, probs[a]);
    const Clock::time_point t3 = Clock::now();
    if (w == nullptr) continue;
    durations[t - w->first - 1] = seconds((t1 - t0) + (t3 - t2));
    bytes += engine.bytes_touched_per_step();
    if (t == w->first + length) {
      w->cpu_s = (cpu_seconds() - cpu0) / static_cast<double>(length);
      w->bytes = bytes / static_cast<double>(length);
      double sum = 0.0;
      for (double d : durations) sum += d;
      w->mean_s = sum / static_cast<double>(length);
      std::nth_element(durations.begin(), durations.begin() + length / 2, durations.end());
      w->median_s = durations[length / 2];
      w->rss = resident();
    }
  }

  // The interleaved comparison (see ConstantCost).
  Result<std::unique_ptr<Horde>> made_fresh = Horde::create(spec, {.threads = threads});
  if (!made_fresh.ok()) return made_fresh.status();
  Horde& fresh = *made_fresh.value();
  SyntheticStream fresh_stream(spec, seed);
  auto step = [&](Horde& h, SyntheticStream& s) {
    const Clock::time_point t0 = Clock::now();
    h.observe(s.sensors());
    h.behaviour(probs);
    const Clock::time_point t1 = Clock::now();
    const std::size_t a = s.act(probs);
    const Clock::time_point t2 = Clock::now();
    h.act(a, probs[a]);
    return (t1 - t0) + (Clock::now() - t2);
  };
  for (std::size_t t = 1; t <= early_first; ++t) step(fresh, fresh_stream);
  const std::size_t block = std::max<std::size_t>(1, std::min(kBlock, length / 10));
  c.block = block;
  c.blocks = std::max<std::size_t>(1, length / block);
  Clock::duration wall_old{}, wall_fresh{};
  double cpu_old = 0.0, cpu_fresh = 0.0;
  for (std::size_t b = 0; b < c.blocks; ++b) {
    double c0 = cpu_seconds();
    for (std::size_t k = 0; k < block; ++k) wall_old += step(engine, stream);
    const double c1 = cpu_seconds();
    cpu_old += c1 - c0;
    for (std::size_t k = 0; k < block; ++k) wall_fresh += step(fresh, fresh_stream);
    cpu_fresh += cpu_seconds() - c1;
  }
  const double n = static_cast<double>(c.blocks * block);
  c.old_cpu_s = cpu_old / n;
  c.fresh_cpu_s = cpu_fresh / n;
  c.old_wall_s = seconds(wall_old) / n;
  c.fresh_wall_s = seconds(wall_fresh) / n;
  c.run_s = seconds(Clock::now() - start);
  return c;
}

}  // namespace horde::bench
