// The measurements of `horde bench`: the benchmark workloads (workloads.h)
// run through the engine and through one learner object per demon on the same
// synthetic stream, their throughput, and the constant-cost check (the time
// per step early and late in one run, and interleaved with a fresh engine).
#ifndef HORDE_BENCH_MEASUREMENTS_H_
#define HORDE_BENCH_MEASUREMENTS_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "bench/machine.h"
#include "horde/questions/horde_spec.h"
#include "horde/util/status.h"

namespace horde::bench {

struct Workload {
  std::string name;
  std::function<HordeSpec(std::size_t divisor)> build;  // demons / divisor
  std::size_t warmup = 0;                               // steps before anything is timed
  std::size_t steps = 0;                                // timed steps of the engine
};

// What a spec is, in the counts its goals are stated for.
struct Shape {
  std::size_t demons = 0;
  std::size_t features = 0;
  std::size_t max_active = 0;
  std::size_t policies = 0;  // distinct target policies
  bool on_policy = false;    // the one target policy is the behaviour
  std::string learners;      // e.g. "td"
  double state_bytes = 0.0;  // weights (w, h) in float, for a memory check
};

// What one design did over its timed steps.
struct Throughput {
  bool measured = false;
  std::string skipped;          // why not, when !measured
  double create_s = kBenchNaN;  // building it: allocation and zeroing included
  std::size_t steps = 0;
  double step_s = kBenchNaN;  // mean wall time per step (the stream excluded)
  double steps_per_s() const { return 1.0 / step_s; }
  double cpu_step_s = kBenchNaN;      // process CPU per step over the timed steps (stream included)
  double bytes_per_step = kBenchNaN;  // engine only: mean bytes_touched_per_step()
  double memory_bytes = kBenchNaN;    // what the design says it holds
  std::size_t units = 0;              // engine only
  Resident rss;                       // after the timed steps
  std::vector<double> values;         // every demon's value after `snapshot` steps
};

// The constant-cost check: per-step time over two windows of one run.
struct Window {
  std::size_t first = 0;  // steps first+1 .. first+length
  std::size_t length = 0;
  double mean_s = kBenchNaN;
  double median_s = kBenchNaN;
  double cpu_s = kBenchNaN;  // process CPU per step, the stream included
  double bytes = kBenchNaN;  // mean Horde::bytes_touched_per_step(): the work, machine aside
  Resident rss;              // at the window's last step
};

struct ConstantCost {
  std::size_t divisor = 1;
  std::size_t demons = 0;
  std::size_t units = 0;
  bool peak_reset = false;  // whether ru_maxrss was reset before this run
  double run_s = kBenchNaN;
  Window early, late;
  double ratio() const { return late.mean_s / early.mean_s; }  // mean wall time
  // The interleaved comparison: the old engine's next `length` steps against
  // a fresh engine of the same spec and stream over steps early.first+1 ..
  // early.first+length (a replay of the early window), alternating blocks of
  // `block` steps, so that both are timed under the same machine conditions.
  std::size_t block = 0;  // kBlock, or a tenth of a shorter window
  std::size_t blocks = 0;
  double old_cpu_s = kBenchNaN, fresh_cpu_s = kBenchNaN;    // process CPU per step
  double old_wall_s = kBenchNaN, fresh_wall_s = kBenchNaN;  // mean wall per step
  double interleaved_ratio() const { return old_cpu_s / fresh_cpu_s; }
};

// The workloads "nexting", "scaling" or "all" (in that order).
std::vector<Workload> workloads(const std::string& which);

Shape shape_of(const HordeSpec& spec);

// The engine on `threads` threads over warmup + steps steps of the synthetic
// stream, timing the last `steps`; every demon's value after `snapshot` steps.
Result<Throughput> run_engine(const HordeSpec& spec, std::size_t threads, std::uint64_t seed,
                              std::size_t warmup, std::size_t steps, std::size_t snapshot);
// The same demons as one independent learner object per demon, each with its
// own trace (the RLPark design), on one thread.
Result<Throughput> run_per_demon(const HordeSpec& spec, std::uint64_t seed, std::size_t warmup,
                                 std::size_t steps);
// The time per step over steps early_first+1.. and late_first+1.. (each
// `length` long) of one run, then the interleaved comparison.
Result<ConstantCost> run_constant_cost(const HordeSpec& spec, std::size_t threads,
                                       std::uint64_t seed, std::size_t early_first,
                                       std::size_t late_first, std::size_t length);

}  // namespace horde::bench

#endif  // HORDE_BENCH_MEASUREMENTS_H_
