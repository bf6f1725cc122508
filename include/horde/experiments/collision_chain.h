// The Collision chain (Ghiassian et al.; docs/learners.md, "Test problems"): an eight-state
// corridor where a robot drives forward towards a wall. Episodes start
// uniformly in states 0..3. "forward" moves to the next state, and forward
// from state 7 ends the episode with reward 1 (the collision); "turn" ends
// the episode with reward 0. gamma = 0.9 (0 at termination). Behaviour:
// forward with probability 1 in states 0..3 and 0.5 in 4..7; target: always
// forward. True values v(s) = 0.9^(7 - s). Features: 6 binary features with
// exactly three ones per state, drawn at random per run.
//
//   horde::CollisionChain chain(/*seed=*/3);
//   const auto st = chain.step();  // st.s, st.sp (-1 when terminal), st.r, st.rho
#ifndef HORDE_EXPERIMENTS_COLLISION_CHAIN_H_
#define HORDE_EXPERIMENTS_COLLISION_CHAIN_H_

#include <array>
#include <cstdint>
#include <random>
#include <span>

#include "horde/features/sparse_vector.h"

namespace horde {

class CollisionChain {
 public:
  static constexpr int kStates = 8;
  static constexpr int kFeatures = 6;
  static constexpr double kGamma = 0.9;

  struct Step {
    int s;         // S_t
    int sp;        // S_{t+1}, or -1 when the episode ended
    bool forward;  // A_t
    double r;      // R_{t+1}
    double gamma_tp1;
    double pi, mu, rho;
  };

  // Draws the features (a random 3-of-6 pattern per state, distinct across
  // states) and the first start state from `seed`.
  explicit CollisionChain(std::uint64_t seed);

  // Takes one behaviour step; after a termination the next step starts a
  // new episode from a uniformly drawn start state.
  Step step();
  // x(s). REQUIRES: 0 <= s < kStates.
  SparseView features(int s) const { return x_[static_cast<std::size_t>(s)].view(); }
  // v_pi(s) = 0.9^(7 - s).
  static double true_value(int s);
  // The state distribution of the behaviour (visits per step, normalised).
  static std::array<double, kStates> behaviour_distribution();
  // sqrt(sum_s d_b(s) (w.x(s) - v(s))^2).
  double rms_value_error(std::span<const double> w) const;

 private:
  std::mt19937_64 rng_;
  int s_;
  std::array<SparseVector, kStates> x_;
};

}  // namespace horde

#endif  // HORDE_EXPERIMENTS_COLLISION_CHAIN_H_
