// The greedy choice: the index of the largest value, the lowest index among
// ties, and never a NaN (a NaN never wins; all NaN: index 0). Every greedy
// policy of the project (control learners, the engine's control demons, the
// experiments' tests of learned policies) chooses with it, so they agree on
// ties (docs/learners.md, "Corrections to printed equations").
#ifndef HORDE_UTIL_ARGMAX_H_
#define HORDE_UTIL_ARGMAX_H_

#include <cstddef>
#include <span>

namespace horde {

inline std::size_t argmax(std::span<const double> v) {
  std::size_t best = 0;
  for (std::size_t a = 1; a < v.size(); ++a)
    if (v[a] > v[best] || (v[best] != v[best] && v[a] == v[a])) best = a;
  return best;
}

}  // namespace horde

#endif  // HORDE_UTIL_ARGMAX_H_
