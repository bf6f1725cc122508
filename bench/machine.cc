#include "bench/machine.h"

#include <malloc.h>
#include <sys/resource.h>
#include <time.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string_view>
#include <thread>
#include <vector>

namespace horde::bench {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kMiB = 1024.0 * 1024.0;
constexpr double kNaN = kBenchNaN;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos) {
        const std::size_t b = line.find_first_not_of(" \t", colon + 1);
        return b == std::string::npos ? "" : line.substr(b);
      }
    }
  return "unknown";
}

namespace {

// A "Key:   123 kB" line of a /proc file, in bytes; NaN when absent.
double proc_kb(const char* path, std::string_view key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0 && line.size() > key.size() && line[key.size()] == ':')
      return 1024.0 * std::strtod(line.c_str() + key.size() + 1, nullptr);
  return kNaN;
}

}  // namespace

double available_memory() { return proc_kb("/proc/meminfo", "MemAvailable"); }

Resident resident() {
  Resident r;
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) == 0) r.peak_mib = static_cast<double>(u.ru_maxrss) / 1024.0;
  r.current_mib = proc_kb("/proc/self/status", "VmRSS") / kMiB;
  const struct mallinfo2 mi = mallinfo2();
  r.heap_mib = static_cast<double>(mi.uordblks + mi.hblkhd) / kMiB;
  return r;
}

// Resets the kernel's peak-RSS mark (ru_maxrss and VmHWM) to the current RSS,
// so each measurement's peak is its own; false where the kernel refuses.
bool reset_peak_resident() {
  std::ofstream out("/proc/self/clear_refs");
  if (!out) return false;
  out << "5";
  out.close();
  return static_cast<bool>(out);
}

Bandwidth measure_bandwidth(std::size_t bytes, int repetitions) {
  Bandwidth b;
  b.bytes = bytes;
  b.repetitions = repetitions;
  b.threads = std::max(1u, std::thread::hardware_concurrency());
  std::unique_ptr<char[]> src(new char[bytes]), dst(new char[bytes]);
  std::memset(src.get(), 1, bytes);  // fault every page in before timing
  std::memset(dst.get(), 0, bytes);
  auto copy = [&](std::size_t threads) {
    double best = 0.0;
    for (int r = 0; r < repetitions; ++r) {
      const Clock::time_point t0 = Clock::now();
      if (threads == 1) {
        std::memcpy(dst.get(), src.get(), bytes);
      } else {
        std::vector<std::thread> pool;
        const std::size_t slice = bytes / threads;
        for (std::size_t k = 0; k < threads; ++k) {
          const std::size_t begin = k * slice, n = k + 1 == threads ? bytes - begin : slice;
          pool.emplace_back(
              [&, begin, n] { std::memcpy(dst.get() + begin, src.get() + begin, n); });
        }
        for (std::thread& t : pool) t.join();
      }
      const double s = seconds(Clock::now() - t0);
      best = std::max(best, 2.0 * static_cast<double>(bytes) / s);
      src[static_cast<std::size_t>(r) % bytes] = static_cast<char>(r);  // a new copy each time
    }
    return best;
  };
  b.one_thread = copy(1);
  b.all_threads = b.threads > 1 ? copy(b.threads) : b.one_thread;
  if (static_cast<volatile char*>(dst.get())[bytes / 2] != 1) b.all_threads = b.one_thread;
  return b;
}

}  // namespace horde::bench
