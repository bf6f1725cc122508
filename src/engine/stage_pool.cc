#include "engine/stage_pool.h"

namespace horde {

StagePool::StagePool(std::size_t threads) : threads_(threads < 1 ? 1 : threads) {
  for (std::size_t w = 1; w < threads_; ++w) workers_.emplace_back([this, w] { worker(w); });
}

StagePool::~StagePool() {
  stop_.store(true, std::memory_order_release);
  epoch_.fetch_add(1, std::memory_order_release);
  epoch_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void StagePool::worker(std::size_t w) {
  std::uint64_t seen = 0;
  for (;;) {
    std::uint64_t e = epoch_.load(std::memory_order_acquire);
    while (e == seen) {
      epoch_.wait(e, std::memory_order_acquire);
      e = epoch_.load(std::memory_order_acquire);
    }
    seen = e;
    if (stop_.load(std::memory_order_acquire)) return;
    for (std::size_t j : (*plan_)[w]) call_(body_, j);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) pending_.notify_one();
  }
}

}  // namespace horde
