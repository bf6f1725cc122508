// A fixed pool of threads that runs one batch of independent jobs at a time:
// run(n, job) calls job(i, worker) for i in [0, n) spread over the workers and
// the calling thread, and returns when all are done.
//
// Jobs are assigned to workers by a fixed plan (assign()), not taken from a
// shared queue, so which thread computes what never changes between steps;
// together with jobs that touch disjoint state this makes results identical
// for any number of threads. Synchronisation is two atomics per batch with
// C++20 atomic wait/notify (a futex on Linux): no mutex, no allocation.
#ifndef HORDE_SRC_ENGINE_STAGE_POOL_H_
#define HORDE_SRC_ENGINE_STAGE_POOL_H_

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <thread>
#include <vector>

namespace horde {

class StagePool {
 public:
  // threads >= 1; threads - 1 workers are started (the caller is worker 0).
  explicit StagePool(std::size_t threads);
  ~StagePool();
  StagePool(const StagePool&) = delete;
  StagePool& operator=(const StagePool&) = delete;

  std::size_t threads() const { return threads_; }

  // Runs every job of `plan[w]` on worker w, for all w, calling
  // body(job). REQUIRES: plan.size() == threads(); body outlives the call.
  // Not reentrant.
  template <typename Body>
  void run(const std::vector<std::vector<std::size_t>>& plan, Body& body) {
    if (threads_ == 1) {
      for (std::size_t j : plan[0]) body(j);
      return;
    }
    plan_ = &plan;
    body_ = &body;
    call_ = [](void* b, std::size_t j) { (*static_cast<Body*>(b))(j); };
    pending_.store(threads_ - 1, std::memory_order_relaxed);
    epoch_.fetch_add(1, std::memory_order_release);
    epoch_.notify_all();
    for (std::size_t j : plan[0]) body(j);
    for (;;) {
      std::size_t p = pending_.load(std::memory_order_acquire);
      if (p == 0) break;
      pending_.wait(p, std::memory_order_acquire);
    }
  }

 private:
  void worker(std::size_t w);

  std::size_t threads_;
  std::vector<std::thread> workers_;
  std::atomic<std::uint64_t> epoch_{0};
  std::atomic<std::size_t> pending_{0};
  std::atomic<bool> stop_{false};
  const std::vector<std::vector<std::size_t>>* plan_ = nullptr;
  void* body_ = nullptr;
  void (*call_)(void*, std::size_t) = nullptr;
};

}  // namespace horde

#endif  // HORDE_SRC_ENGINE_STAGE_POOL_H_
