// Seeded random numbers that are the same on every platform and standard
// library, and the one way the project draws an action from probabilities.
//
// std::mt19937_64 is specified bit for bit by the C++ standard, but the
// standard distributions are not (libstdc++ and libc++ differ), so uniform
// numbers here are made from the generator's bits with plain arithmetic.
//
//   horde::Random rng(horde::derive_seed(seed, {run, 2}));
//   double u = rng.uniform();                      // [0, 1)
//   std::size_t a = rng.pick(probabilities);       // A ~ probabilities
#ifndef HORDE_UTIL_RANDOM_H_
#define HORDE_UTIL_RANDOM_H_

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <random>
#include <span>

namespace horde {

// 2^64 / golden ratio: splitmix64's increment (Steele, Lea & Flood 2014).
inline constexpr std::uint64_t kGoldenGamma = 0x9E3779B97F4A7C15ULL;

// splitmix64's finaliser: a bijection of 64-bit words with full avalanche,
// so nearby inputs (seeds 1, 2, 3) give unrelated outputs.
constexpr std::uint64_t splitmix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// A seed for one independent piece of work (a run, a cell of a sweep, a test
// start) from the run's seed and the piece's coordinates, so that no result
// depends on which thread did the work or in which order.
constexpr std::uint64_t derive_seed(std::uint64_t seed,
                                    std::initializer_list<std::uint64_t> where) {
  std::uint64_t z = seed;
  for (std::uint64_t w : where) z = splitmix64(z + kGoldenGamma + w);
  return z;
}

// A uniform number in [0, 1) from the top 53 bits of one 64-bit draw.
inline double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// The index drawn by the uniform number u in [0, 1) from probabilities p
// (non-negative, summing to 1 up to rounding): the first a with
// u < p_0 + ... + p_a and p_a > 0. When rounding leaves u past the sum, the
// last index with a positive probability; 0 when none is positive.
inline std::size_t sample_index(std::span<const double> p, double u) {
  double cumulative = 0.0;
  for (std::size_t a = 0; a < p.size(); ++a) {
    cumulative += p[a];
    if (u < cumulative && p[a] > 0.0) return a;
  }
  for (std::size_t a = p.size(); a-- > 0;)
    if (p[a] > 0.0) return a;
  return 0;
}

// A seeded generator with the draws the project needs.
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}

  // Uniform in [0, 1).
  double uniform() { return uniform01(engine_); }
  // Uniform over the integers lo..hi, both included. REQUIRES: lo <= hi.
  std::uint64_t integer(std::uint64_t lo, std::uint64_t hi) {
    return lo + engine_() % (hi - lo + 1);
  }
  // An index drawn with probabilities p (sample_index).
  std::size_t pick(std::span<const double> p) { return sample_index(p, uniform()); }

  // The underlying generator, for algorithms that take one (std::shuffle).
  std::mt19937_64& engine() { return engine_; }

 private:
  std::mt19937_64 engine_;
};

}  // namespace horde

#endif  // HORDE_UTIL_RANDOM_H_
