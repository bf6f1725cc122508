// The process-wide request to stop: a signal number (or any non-zero value)
// stored by a signal handler or by another thread, read by whoever runs a
// long loop or waits on a stream, so that the loop ends at a whole step and
// the learned state is saved (docs/robustness.md, "Stopping a run: signals").
//
//   horde::stop_flag().store(SIGTERM);           // in a signal handler
//   if (horde::stop_requested() != 0) break;     // once per step
//
// std::atomic<int> is lock-free here (checked at compile time), so storing
// it is async-signal-safe.
#ifndef HORDE_UTIL_STOP_H_
#define HORDE_UTIL_STOP_H_

#include <atomic>

namespace horde {

// The flag itself: 0 while nobody asked to stop.
std::atomic<int>& stop_flag();

// The value stored (a relaxed load: the flag orders nothing else).
inline int stop_requested() { return stop_flag().load(std::memory_order_relaxed); }

}  // namespace horde

#endif  // HORDE_UTIL_STOP_H_
