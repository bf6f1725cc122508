// What `horde bench` measures of the machine it runs on: process CPU time,
// the CPU model, resident and allocated memory, and the memory bandwidth a
// large memcpy reaches (the bound a memory-bound update cannot beat).
#ifndef HORDE_BENCH_MACHINE_H_
#define HORDE_BENCH_MACHINE_H_

#include <algorithm>
#include <cstddef>
#include <limits>
#include <string>

namespace horde::bench {

inline constexpr double kBenchNaN = std::numeric_limits<double>::quiet_NaN();

// Process CPU time in seconds (every thread).
double cpu_seconds();

// The "model name" of /proc/cpuinfo, or "unknown".
std::string cpu_model();

// Resident memory: the peak (getrusage ru_maxrss) and the current
// (/proc/self/status VmRSS), in MiB.
struct Resident {
  double peak_mib = kBenchNaN;
  double current_mib = kBenchNaN;
  double heap_mib = kBenchNaN;  // allocated and not freed (glibc mallinfo2), mmap'd blocks included
};

// Memory bandwidth: a memcpy of `bytes` repeated, bytes read + written per
// second (the best repetition), on one thread and split over all hardware
// threads.
struct Bandwidth {
  std::size_t bytes = 0;
  int repetitions = 0;
  std::size_t threads = 1;   // of the second figure
  double one_thread = 0.0;   // bytes/s
  double all_threads = 0.0;  // bytes/s
  double bound() const { return std::max(one_thread, all_threads); }
};

Resident resident();

// The memory the kernel says is available (MemAvailable of /proc/meminfo),
// in bytes; NaN when it does not say.
double available_memory();

// Resets the kernel's peak-RSS mark (ru_maxrss and VmHWM) to the current RSS,
// so each measurement's peak is its own; false where the kernel refuses.
bool reset_peak_resident();

Bandwidth measure_bandwidth(std::size_t bytes, int repetitions);

}  // namespace horde::bench

#endif  // HORDE_BENCH_MACHINE_H_
