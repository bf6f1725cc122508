#include "cli/bench.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "bench/machine.h"
#include "bench/measurements.h"
#include "bench/workloads.h"

namespace horde::cli {
namespace {

using bench::Bandwidth;
using bench::ConstantCost;
using bench::cpu_model;
using bench::measure_bandwidth;
using bench::reset_peak_resident;
using bench::Resident;
using bench::resident;
using bench::run_constant_cost;
using bench::run_engine;
using bench::run_per_demon;
using bench::Shape;
using bench::shape_of;
using bench::Throughput;
using bench::Window;
using bench::Workload;
using bench::workloads;

constexpr std::string_view kCommand = "bench";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMiB = 1024.0 * 1024.0;

// The project's goals for the engine (docs/performance.md).
constexpr double kGoalStepsPerSecond = 10.0;
constexpr double kGoalBandwidthFraction = 0.5;
constexpr double kGoalSpeedup = 10.0;
constexpr double kGoalConstantCost = 0.10;  // |late / early - 1|

// Where the constant-cost check's late window starts by default. The goal
// is stated for steps 1,000,000-1,001,000; on a 2-core machine that takes
// about 20 minutes for both workloads even with the demons / 50, so the
// default compares steps 1,000-2,000 with 100,000-101,000 (about 2 minutes)
// and --constant-cost-steps 1000000 (or --full-length) runs the goal's
// length.
constexpr std::size_t kDefaultLateStep = 100'000;

struct BenchFlags {
  std::string workload = "all";
  std::int64_t steps = 0;  // when steps_opt was given; else each workload's default
  CLI::Option* steps_opt = nullptr;
  std::int64_t threads = 1;
  std::uint64_t seed = 1;
  bool quick = false;
  bool full_length = false;
  std::int64_t constant_steps = -1;  // -1: the default for the mode
  std::string json;
};

nlohmann::ordered_json to_json(const Resident& r) {
  return {{"peak_ru_maxrss_mib", r.peak_mib},
          {"vmrss_mib", r.current_mib},
          {"heap_allocated_mib", r.heap_mib}};
}

nlohmann::ordered_json to_json(const Throughput& t) {
  nlohmann::ordered_json j;
  j["measured"] = t.measured;
  if (!t.measured) {
    j["skipped"] = t.skipped;
    return j;
  }
  j["create_s"] = t.create_s;
  j["timed_steps"] = t.steps;
  j["ms_per_step"] = 1e3 * t.step_s;
  j["steps_per_s"] = t.steps_per_s();
  j["cpu_ms_per_step"] = 1e3 * t.cpu_step_s;
  if (!std::isnan(t.bytes_per_step)) j["bytes_touched_per_step"] = t.bytes_per_step;
  j["memory_bytes"] = t.memory_bytes;
  if (t.units != 0) j["units"] = t.units;
  j["resident"] = to_json(t.rss);
  return j;
}

nlohmann::ordered_json to_json(const Window& w) {
  return {{"steps", fmt::format("{}-{}", w.first, w.first + w.length)},
          {"mean_ms_per_step", 1e3 * w.mean_s},
          {"median_ms_per_step", 1e3 * w.median_s},
          {"cpu_ms_per_step", 1e3 * w.cpu_s},
          {"bytes_touched_per_step", w.bytes},
          {"resident", to_json(w.rss)}};
}

// ---- output ------------------------------------------------------------------

// 1234567 -> "1,234,567".
std::string grouped(std::uint64_t v) {
  const std::string digits = std::to_string(v);
  std::string out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out.push_back(',');
    out.push_back(digits[i]);
  }
  return out;
}

struct Goal {
  std::string what;
  std::string workload;
  std::string measured;
  std::string goal;
  bool measurable = true;
  bool met = false;
  std::string basis = "wall";  // what the verdict was judged on
};

std::string verdict(const Goal& g) {
  if (!g.measurable) return "not measured";
  return g.met ? "met" : "NOT met";
}

struct WorkloadResult {
  std::string name;
  Shape full;  // the throughput size
  std::size_t divisor = 1;
  std::size_t warmup = 0;
  Throughput engine, per_demon;
  double max_value_diff = kNaN;  // engine vs per-demon, same steps
  double max_abs_value = kNaN;
  bool has_constant = false;
  ConstantCost constant;
  Shape constant_shape;
};

int run_bench(const BenchFlags& f) {
  auto usage = [](const std::string& m) {
    print_error(kCommand, m);
    return kExitUsage;
  };
  if (f.threads < 1 || f.threads > 1024)
    return usage(
        fmt::format("--threads = {} is out of range: expected an integer in [1, 1024]", f.threads));
  const bool steps_given = f.steps_opt != nullptr && f.steps_opt->count() > 0;
  if (steps_given && (f.steps < 1 || f.steps > 100'000'000))
    return usage(fmt::format("--steps = {} is out of range: expected an integer in [1, 100000000]",
                             f.steps));
  if (f.quick && f.full_length) return usage("--quick and --full-length cannot be combined");
  const std::size_t min_late = f.quick ? 200 : 2000;
  if (f.constant_steps >= 0 && f.constant_steps != 0 &&
      (f.constant_steps < static_cast<std::int64_t>(min_late) || f.constant_steps > 1'000'000'000))
    return usage(fmt::format(
        "--constant-cost-steps = {} is out of range: expected 0 (no check) or an integer in "
        "[{}, 1000000000]",
        f.constant_steps, min_late));
  std::unique_ptr<std::ofstream> json_out;
  if (!f.json.empty()) {
    json_out = std::make_unique<std::ofstream>(f.json);
    if (!*json_out) return usage(fmt::format("--json: cannot open '{}' for writing", f.json));
  }
  const auto threads = static_cast<std::size_t>(f.threads);
  const bool progress = isatty(STDERR_FILENO) != 0;
  auto note = [&](const std::string& m) {
    if (progress) std::cerr << "horde bench: " << m << "\n";
  };
  auto internal = [](const Status& s) {
    print_error(kCommand, s.message());
    return kExitInternal;
  };

  // Sizes. --quick divides every demon count by 50 and shortens everything;
  // the default measures throughput at full size and the constant cost with
  // the demons / 50 (--full-length: full size), comparing steps 1,000-2,000
  // with kDefaultLateStep onwards (--constant-cost-steps: any other).
  const std::size_t throughput_divisor = f.quick ? 50 : 1;
  const std::size_t constant_divisor = f.full_length ? 1 : 50;
  const std::size_t early_first = f.quick ? 100 : 1000;
  const std::size_t window = f.quick ? 100 : 1000;
  const std::size_t late_first = f.constant_steps >= 0 ? static_cast<std::size_t>(f.constant_steps)
                                 : f.quick             ? 500
                                 : f.full_length       ? 1'000'000
                                                       : kDefaultLateStep;
  const bool constant_check = late_first > 0;
  const std::size_t bandwidth_bytes = f.quick ? (std::size_t{64} << 20) : (std::size_t{512} << 20);
  const int bandwidth_reps = f.quick ? 3 : 5;

  const std::string cpu = cpu_model();
  const long nproc = sysconf(_SC_NPROCESSORS_ONLN);
  std::cout << fmt::format("horde bench{}: engine threads {}, seed {}\n",
                           f.quick ? " --quick (SCALED DOWN: demons / 50, short runs)" : "",
                           threads, f.seed);
  std::cout << fmt::format("machine: {} CPUs, {}\n", nproc, cpu);

  std::vector<WorkloadResult> results;
  for (const Workload& w : workloads(f.workload)) {
    WorkloadResult r;
    r.name = w.name;
    r.divisor = throughput_divisor;
    r.warmup = f.quick ? 20 : w.warmup;
    results.push_back(std::move(r));
  }

  // 1. Constant cost, first: the process is still small, so the resident
  // memory measured is this run's own.
  for (std::size_t i = 0; constant_check && i < results.size(); ++i) {
    WorkloadResult& r = results[i];
    const HordeSpec spec = workloads(r.name).front().build(constant_divisor);
    r.constant_shape = shape_of(spec);
    note(fmt::format("{}: constant-cost check, {} demons, {} steps", r.name, spec.demons.size(),
                     grouped(late_first + window)));
    Result<ConstantCost> c =
        run_constant_cost(spec, threads, f.seed, early_first, late_first, window);
    if (!c.ok()) return internal(c.status());
    r.constant = c.value();
    r.constant.divisor = constant_divisor;
    r.has_constant = true;
  }

  // 2. This machine's memory bandwidth.
  note(fmt::format("memory bandwidth: memcpy of {} MiB x {}", bandwidth_bytes >> 20,
                   bandwidth_reps));
  const Bandwidth bw = measure_bandwidth(bandwidth_bytes, bandwidth_reps);

  // 3. Throughput: the engine, then one object per demon, on the same stream.
  const double available = bench::available_memory();
  for (WorkloadResult& r : results) {
    const Workload w = workloads(r.name).front();
    const HordeSpec spec = w.build(r.divisor);
    r.full = shape_of(spec);
    const std::size_t steps =
        steps_given ? static_cast<std::size_t>(f.steps) : (f.quick ? 20 : w.steps);
    const std::size_t per_demon_steps = std::max<std::size_t>(2, steps / 5);
    // Refuse what cannot fit: the weights, and for the per-demon objects a
    // slot table per trace as well (plus a margin for the rest).
    const double engine_need = 1.2 * r.full.state_bytes;
    const double per_demon_need =
        1.2 * (r.full.state_bytes + 4.0 * static_cast<double>(r.full.features * r.full.demons));
    if (!(engine_need < available)) {
      r.engine.skipped = fmt::format("needs about {:.1f} GiB, {:.1f} GiB available",
                                     engine_need / (kMiB * 1024), available / (kMiB * 1024));
    } else {
      note(fmt::format("{}: engine, {} demons, {} + {} steps", r.name, spec.demons.size(), r.warmup,
                       steps));
      Result<Throughput> e =
          run_engine(spec, threads, f.seed, r.warmup, steps, r.warmup + per_demon_steps);
      if (!e.ok()) return internal(e.status());
      r.engine = std::move(e).value();
    }
    const double available_now = bench::available_memory();
    if (!(per_demon_need < available_now)) {
      r.per_demon.skipped =
          fmt::format("needs about {:.1f} GiB, {:.1f} GiB available",
                      per_demon_need / (kMiB * 1024), available_now / (kMiB * 1024));
    } else {
      note(fmt::format("{}: one learner object per demon, {} + {} steps", r.name, r.warmup,
                       per_demon_steps));
      Result<Throughput> p = run_per_demon(spec, f.seed, r.warmup, per_demon_steps);
      if (!p.ok()) return internal(p.status());
      r.per_demon = std::move(p).value();
    }
    if (r.engine.measured && r.per_demon.measured &&
        r.engine.values.size() == r.per_demon.values.size()) {
      r.max_value_diff = 0.0;
      r.max_abs_value = 0.0;
      for (std::size_t k = 0; k < r.engine.values.size(); ++k) {
        r.max_value_diff =
            std::max(r.max_value_diff, std::fabs(r.engine.values[k] - r.per_demon.values[k]));
        r.max_abs_value = std::max(r.max_abs_value, std::fabs(r.per_demon.values[k]));
      }
    }
  }

  // ---- the report ----
  std::cout << fmt::format(
      "memory bandwidth (memcpy of {} MiB, best of {}, bytes read + written): {:.2f} GB/s on 1 "
      "thread, {:.2f} GB/s on {} threads; bound used: {:.2f} GB/s\n",
      bw.bytes >> 20, bw.repetitions, bw.one_thread / 1e9, bw.all_threads / 1e9, bw.threads,
      bw.bound() / 1e9);

  // With one engine thread the process CPU time per step is the work itself,
  // without the time other jobs of a shared machine took the core away: the
  // same figure from it follows in brackets.
  auto cpu_note = [&](double v, const char* format) {
    return threads == 1 ? " [cpu " + fmt::format(fmt::runtime(format), v) + "]" : std::string();
  };
  std::vector<Goal> goals;
  for (const WorkloadResult& r : results) {
    const Shape& s = r.full;
    std::cout << fmt::format(
        "\n== {}{}: {} {} demons, {}, {} features, {} active ==\n", r.name,
        r.divisor > 1 ? fmt::format(" (demons / {})", r.divisor) : "", grouped(s.demons),
        s.learners,
        s.on_policy ? std::string("on-policy") : fmt::format("{} target policies", s.policies),
        grouped(s.features), s.max_active);
    std::cout << fmt::format("{:<34}{:>18}{:>22}\n", "", "engine", "one object per demon");
    auto cell = [](const Throughput& t, const std::string& v) {
      return t.measured ? v : std::string("-");
    };
    auto row = [&](const std::string& label, const std::string& a, const std::string& b) {
      std::cout << fmt::format("  {:<32}{:>18}{:>22}\n", label, a, b);
    };
    const Throughput& e = r.engine;
    const Throughput& p = r.per_demon;
    if (!e.measured) std::cout << "  engine not measured: " << e.skipped << "\n";
    if (!p.measured) std::cout << "  one object per demon not measured: " << p.skipped << "\n";
    row("units (one trace each)", cell(e, grouped(e.units)), cell(p, grouped(s.demons)));
    row("create (allocate, zero)", cell(e, fmt::format("{:.2f} s", e.create_s)),
        cell(p, fmt::format("{:.2f} s", p.create_s)));
    row("learning state", cell(e, fmt::format("{:.1f} MiB", e.memory_bytes / kMiB)),
        cell(p, fmt::format("{:.1f} MiB", p.memory_bytes / kMiB)));
    row("resident after (VmRSS)", cell(e, fmt::format("{:.1f} MiB", e.rss.current_mib)),
        cell(p, fmt::format("{:.1f} MiB", p.rss.current_mib)));
    row("warm-up, then timed steps", cell(e, fmt::format("{} + {}", r.warmup, e.steps)),
        cell(p, fmt::format("{} + {}", r.warmup, p.steps)));
    row("time per step", cell(e, fmt::format("{:.3f} ms", 1e3 * e.step_s)),
        cell(p, fmt::format("{:.3f} ms", 1e3 * p.step_s)));
    row("process CPU per step", cell(e, fmt::format("{:.3f} ms", 1e3 * e.cpu_step_s)),
        cell(p, fmt::format("{:.3f} ms", 1e3 * p.cpu_step_s)));
    row("steps per second", cell(e, fmt::format("{:.1f}", e.steps_per_s())),
        cell(p, fmt::format("{:.2f}", p.steps_per_s())));
    if (e.measured) {
      row("bytes touched per step", fmt::format("{:.1f} MB", e.bytes_per_step / 1e6), "");
      row("achieved (bytes / step time)",
          fmt::format("{:.2f} GB/s", e.bytes_per_step / e.step_s / 1e9), "");
    }
    if (!std::isnan(r.max_value_diff))
      std::cout << fmt::format(
          "  the two agree: after {} steps, max |engine - per-demon| value = {:.3g} (largest "
          "|value| {:.3g})\n",
          r.warmup + p.steps, r.max_value_diff, r.max_abs_value);

    const std::string scaled = r.divisor > 1 ? " (scaled down)" : "";
    Goal g1{.what = "steps per second" + scaled,
            .workload = r.name,
            .measured = e.measured ? fmt::format("{:.1f}{}", e.steps_per_s(),
                                                 cpu_note(1.0 / e.cpu_step_s, "{:.1f}"))
                                   : "-",
            .goal = fmt::format(">= {:.0f}", kGoalStepsPerSecond),
            .measurable = e.measured,
            .met = e.measured && e.steps_per_s() >= kGoalStepsPerSecond};
    const double fraction = e.bytes_per_step / e.step_s / bw.bound();
    Goal g2{.what = "fraction of memory bandwidth" + scaled,
            .workload = r.name,
            .measured =
                e.measured
                    ? fmt::format("{:.2f}{}", fraction,
                                  cpu_note(e.bytes_per_step / e.cpu_step_s / bw.bound(), "{:.2f}"))
                    : "-",
            .goal = fmt::format(">= {:.1f}", kGoalBandwidthFraction),
            .measurable = e.measured,
            .met = e.measured && fraction >= kGoalBandwidthFraction};
    const double speedup = p.step_s / e.step_s;
    Goal g3{.what = "speedup over one object per demon" + scaled,
            .workload = r.name,
            .measured = e.measured && p.measured
                            ? fmt::format("{:.1f}x{}", speedup,
                                          cpu_note(p.cpu_step_s / e.cpu_step_s, "{:.1f}x"))
                            : "-",
            .goal = fmt::format(">= {:.0f}x", kGoalSpeedup),
            .measurable = e.measured && p.measured,
            .met = e.measured && p.measured && speedup >= kGoalSpeedup};
    goals.push_back(g1);
    goals.push_back(g2);
    goals.push_back(g3);

    if (r.has_constant) {
      const ConstantCost& c = r.constant;
      std::cout << fmt::format(
          "  constant cost{}: {} demons ({}), {} units, one run of {} steps in {:.0f} s\n",
          c.divisor > 1
              ? fmt::format(" (SCALED DOWN: demons / {}; --full-length for full size)", c.divisor)
              : " (full size)",
          grouped(c.demons), r.constant_shape.learners, c.units,
          grouped(c.late.first + c.late.length), c.run_s);
      std::cout << fmt::format("  {:<24}{:>12}{:>12}{:>12}{:>12}{:>14}{:>14}{:>14}\n",
                               "steps (per step:)", "mean", "median", "CPU", "bytes", "ru_maxrss",
                               "VmRSS", "allocated");
      for (const Window* win : {&c.early, &c.late})
        std::cout << fmt::format(
            "  {:<24}{:>9.3f} ms{:>9.3f} ms{:>9.3f} ms{:>9.2f} MB{:>10.1f} MiB{:>10.1f} "
            "MiB{:>10.1f} MiB\n",
            fmt::format("{}-{}", grouped(win->first), grouped(win->first + win->length)),
            1e3 * win->mean_s, 1e3 * win->median_s, 1e3 * win->cpu_s, win->bytes / 1e6,
            win->rss.peak_mib, win->rss.current_mib, win->rss.heap_mib);
      std::cout << fmt::format(
          "  {:<24}{:>9.3f} ms{:>12}{:>9.3f} ms   (the old engine, in {} blocks of {} steps)\n",
          fmt::format("{}-{}", grouped(c.late.first + c.late.length),
                      grouped(c.late.first + 2 * c.late.length)),
          1e3 * c.old_wall_s, "", 1e3 * c.old_cpu_s, c.blocks, c.block);
      std::cout << fmt::format(
          "  {:<24}{:>9.3f} ms{:>12}{:>9.3f} ms   (a fresh engine, blocks alternating with "
          "those)\n",
          fmt::format("{}-{}", grouped(c.early.first), grouped(c.early.first + c.early.length)),
          1e3 * c.fresh_wall_s, "", 1e3 * c.fresh_cpu_s);
      if (c.late.first != 1'000'000)
        std::cout << "  (the goal's late window is steps 1,000,000-1,001,000: "
                     "--constant-cost-steps 1000000)\n";
      if (!c.peak_reset)
        std::cout << "  (the peak could not be reset: ru_maxrss includes earlier runs)\n";
      // Two verdicts. The goal's windows, one after the other in the run,
      // judged on process CPU time with one engine thread (else on the
      // median wall time); on a shared machine they also measure how the
      // machine changed between them. And the interleaved comparison, which
      // does not: process CPU time of alternating blocks.
      const double wall_ratio = c.ratio();
      const double cpu_ratio = c.late.cpu_s / c.early.cpu_s;
      const double median_ratio = c.late.median_s / c.early.median_s;
      const double judged = threads == 1 ? cpu_ratio : median_ratio;
      const std::string scaled_note = c.divisor > 1 ? fmt::format(" (demons / {})", c.divisor) : "";
      goals.push_back(Goal{
          .what = fmt::format("time per step, steps {}-{} / {}-{}{}", grouped(c.late.first),
                              grouped(c.late.first + c.late.length), grouped(c.early.first),
                              grouped(c.early.first + c.early.length), scaled_note),
          .workload = r.name,
          .measured =
              fmt::format("{:.3f} [mean {:.3f}, median {:.3f}]", judged, wall_ratio, median_ratio),
          .goal = fmt::format("1 +- {:.2f}", kGoalConstantCost),
          .met = std::fabs(judged - 1.0) <= kGoalConstantCost,
          .basis = threads == 1 ? "cpu" : "median wall"});
      const double inter = c.interleaved_ratio();
      goals.push_back(Goal{
          .what = fmt::format("  interleaved: {}-{} / a fresh engine's {}-{}",
                              grouped(c.late.first + c.late.length),
                              grouped(c.late.first + 2 * c.late.length), grouped(c.early.first),
                              grouped(c.early.first + c.early.length)),
          .workload = r.name,
          .measured = fmt::format("{:.3f} [wall {:.3f}]", inter, c.old_wall_s / c.fresh_wall_s),
          .goal = fmt::format("1 +- {:.2f}", kGoalConstantCost),
          .met = std::fabs(inter - 1.0) <= kGoalConstantCost,
          .basis = "cpu, blocks"});
      // Checks beside the goals: the work per step (the engine's own count of
      // bytes touched, which no other job changes) and the memory allocated
      // must not grow (the resident set may, as preallocated storage is
      // first touched).
      const double work_ratio = c.late.bytes / c.early.bytes;
      goals.push_back(Goal{.what = "work per step (bytes touched), same two steps",
                           .workload = r.name,
                           .measured = fmt::format("{:.3f}", work_ratio),
                           .goal = fmt::format("1 +- {:.2f}", kGoalConstantCost),
                           .met = std::fabs(work_ratio - 1.0) <= kGoalConstantCost,
                           .basis = "bytes"});
      // The memory allocated must not grow (the
      // resident set may, as preallocated storage is first touched).
      goals.push_back(Goal{.what = "allocated memory, same two steps (peak RSS in table)",
                           .workload = r.name,
                           .measured = fmt::format("{:.1f} -> {:.1f} MiB", c.early.rss.heap_mib,
                                                   c.late.rss.heap_mib),
                           .goal = "no growth",
                           .met = c.late.rss.heap_mib <= c.early.rss.heap_mib,
                           .basis = "malloc"});
    }
  }

  std::cout << "\n== goals ==\n";
  std::cout << fmt::format("  {:<72}{:<10}{:>34}{:>12}  {:<13}{}\n", "goal", "workload", "measured",
                           "goal", "judged on", "result");
  for (const Goal& g : goals)
    std::cout << fmt::format("  {:<72}{:<10}{:>34}{:>12}  {:<13}{}\n", g.what, g.workload,
                             g.measured, g.goal, g.basis, verdict(g));
  std::cout << "(wall: wall-clock time, what a robot needs; cpu: process CPU time, which other "
               "jobs on a shared machine do not inflate"
            << (threads == 1 ? "; [cpu ...] after a wall figure is the same figure from it" : "")
            << "; mean / median: of the wall time per step)\n";
  if (f.quick)
    std::cout << "(--quick: every workload scaled down and run briefly; the goals are stated "
                 "for the full-size run)\n";
  std::cout.flush();

  if (json_out) {
    nlohmann::ordered_json j;
    j["quick"] = f.quick;
    j["full_length"] = f.full_length;
    j["threads"] = threads;
    j["seed"] = f.seed;
    j["machine"] = {{"nproc", nproc}, {"cpu", cpu}};
    j["bandwidth"] = {{"bytes", bw.bytes},
                      {"repetitions", bw.repetitions},
                      {"one_thread_gb_s", bw.one_thread / 1e9},
                      {"all_threads_gb_s", bw.all_threads / 1e9},
                      {"threads", bw.threads},
                      {"bound_gb_s", bw.bound() / 1e9}};
    for (const WorkloadResult& r : results) {
      nlohmann::ordered_json w;
      w["demons"] = r.full.demons;
      w["demon_divisor"] = r.divisor;
      w["features"] = r.full.features;
      w["max_active"] = r.full.max_active;
      w["target_policies"] = r.full.policies;
      w["warmup_steps"] = r.warmup;
      w["engine"] = to_json(r.engine);
      w["per_demon"] = to_json(r.per_demon);
      if (r.engine.measured && r.per_demon.measured) {
        w["speedup"] = r.per_demon.step_s / r.engine.step_s;
        w["max_value_difference"] = r.max_value_diff;
        w["max_abs_value"] = r.max_abs_value;
      }
      if (r.engine.measured)
        w["bandwidth_fraction"] = r.engine.bytes_per_step / r.engine.step_s / bw.bound();
      if (r.has_constant) {
        const ConstantCost& c = r.constant;
        w["constant_cost"] = {
            {"demons", c.demons},
            {"demon_divisor", c.divisor},
            {"units", c.units},
            {"peak_reset", c.peak_reset},
            {"run_s", c.run_s},
            {"early", to_json(c.early)},
            {"late", to_json(c.late)},
            {"ratio_mean_wall", c.ratio()},
            {"ratio_median_wall", c.late.median_s / c.early.median_s},
            {"ratio_cpu", c.late.cpu_s / c.early.cpu_s},
            {"interleaved",
             {{"old_steps", fmt::format("{}-{}", c.late.first + c.late.length,
                                        c.late.first + 2 * c.late.length)},
              {"fresh_steps", fmt::format("{}-{}", c.early.first, c.early.first + c.early.length)},
              {"blocks", c.blocks},
              {"block_steps", c.block},
              {"old_cpu_ms_per_step", 1e3 * c.old_cpu_s},
              {"fresh_cpu_ms_per_step", 1e3 * c.fresh_cpu_s},
              {"old_wall_ms_per_step", 1e3 * c.old_wall_s},
              {"fresh_wall_ms_per_step", 1e3 * c.fresh_wall_s},
              {"ratio_cpu", c.interleaved_ratio()}}}};
      }
      j["workloads"][r.name] = w;
    }
    nlohmann::ordered_json gj = nlohmann::ordered_json::array();
    for (const Goal& g : goals)
      gj.push_back({{"goal", g.what},
                    {"workload", g.workload},
                    {"measured", g.measured},
                    {"target", g.goal},
                    {"judged_on", g.basis},
                    {"result", verdict(g)}});
    j["goals"] = gj;
    *json_out << j.dump(2) << "\n";
    json_out->close();
    if (!*json_out) {
      print_error(kCommand, fmt::format("--json: cannot write '{}'", f.json));
      return kExitInternal;
    }
  }
  if (!std::cout) {
    print_error(kCommand, "cannot write the results to stdout");
    return kExitInternal;
  }
  return kExitOk;
}

}  // namespace

Subcommand add_bench_command(CLI::App& app) {
  auto flags = std::make_shared<BenchFlags>();
  BenchFlags& f = *flags;
  CLI::App* cmd = app.add_subcommand(
      "bench", "Measure the benchmark hordes (nexting, scaling) against the project's goals");
  cmd->add_option("--workload", f.workload, "which workload: nexting, scaling or all (default)")
      ->check(CLI::IsMember({"nexting", "scaling", "all"}));
  f.steps_opt =
      cmd->add_option("--steps", f.steps,
                      "timed engine steps per workload (default 100; --quick 20); the per-demon "
                      "objects run a fifth of them (at least 2)");
  cmd->add_option("--threads", f.threads, "engine threads (default 1)");
  cmd->add_option("--seed", f.seed, "seed of the synthetic sensorimotor stream (default 1)");
  cmd->add_flag("--quick", f.quick,
                "scaled down (demons / 50) and short: a few seconds, for tests and CI");
  cmd->add_flag("--full-length", f.full_length,
                "run the constant-cost check at full size, over 1,001,000 steps unless "
                "--constant-cost-steps says otherwise (hours), instead of with the demons "
                "divided by 50");
  cmd->add_option("--constant-cost-steps", f.constant_steps,
                  "the constant-cost check compares steps 1,000-2,000 with steps N-(N+1,000) "
                  "(default 100000; the goal is stated for 1000000; 0 skips it)");
  cmd->add_option("--json", f.json, "also write every figure to this JSON file");
  cmd->footer(
      "Prints a table on stdout: each goal as measured value, goal, met / NOT met.\n"
      "Exit 0 whether or not goals are met, 2 on a bad flag. See docs/performance.md.");
  return Subcommand{cmd, [flags] { return run_bench(*flags); }};
}

}  // namespace horde::cli
