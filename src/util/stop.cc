#include "horde/util/stop.h"

namespace horde {

static_assert(std::atomic<int>::is_always_lock_free,
              "a signal handler may store only a lock-free atomic");

std::atomic<int>& stop_flag() {
  static std::atomic<int> flag{0};
  return flag;
}

}  // namespace horde
