// An allocator for the big flat arrays of learning state (weights, trace slot
// tables). Sparse updates touch a few entries scattered over arrays of up to
// hundreds of megabytes, so with 4 KiB pages nearly every access also misses
// the TLB. Allocations of 2 MiB or more are aligned to 2 MiB and advised as
// transparent huge pages (madvise MADV_HUGEPAGE), which removes most of those
// misses where the kernel allows it (THP "madvise" or "always"). Smaller
// allocations use the ordinary heap. Setting HORDE_NO_HUGEPAGES=1 in the
// environment turns the advice off (for measuring its effect).
//
//   std::vector<float, horde::HugePageAllocator<float>> w(n_features * n_demons);
#ifndef HORDE_UTIL_HUGE_PAGE_ALLOCATOR_H_
#define HORDE_UTIL_HUGE_PAGE_ALLOCATOR_H_

#include <cstddef>
#include <new>

namespace horde {

namespace internal {
// Allocates `bytes`; throws std::bad_alloc on failure.
void* huge_page_allocate(std::size_t bytes);
void huge_page_deallocate(void* p, std::size_t bytes) noexcept;
}  // namespace internal

template <typename T>
class HugePageAllocator {
 public:
  using value_type = T;
  HugePageAllocator() noexcept = default;
  template <typename U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}  // NOLINT: rebinding

  T* allocate(std::size_t n) {
    return static_cast<T*>(internal::huge_page_allocate(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    internal::huge_page_deallocate(p, n * sizeof(T));
  }

  template <typename U>
  bool operator==(const HugePageAllocator<U>&) const noexcept {
    return true;
  }
};

}  // namespace horde

#endif  // HORDE_UTIL_HUGE_PAGE_ALLOCATOR_H_
