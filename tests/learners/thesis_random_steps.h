// Random trajectories for the property tests of the thesis learners (GTD2,
// HTD, proximal GTD/GTD2, ETD, ETD(lambda, beta), ABTD, PTD): sparse features
// over a few indices, a mix of binary and real-valued vectors, episodes that
// end at random (gamma_tp1 = 0, then gamma_t = 0), soft continuation in
// between, and behaviour / target probabilities from which rho = pi / mu.
#ifndef HORDE_TESTS_LEARNERS_THESIS_RANDOM_STEPS_H_
#define HORDE_TESTS_LEARNERS_THESIS_RANDOM_STEPS_H_

#include <cstddef>
#include <memory>
#include <random>
#include <vector>

#include "horde/features/sparse_vector.h"
#include "horde/learners/transition.h"

namespace horde::testing {

struct TrajectoryOptions {
  std::size_t n_features = 6;
  std::size_t n_demons = 1;
  double p_end = 0.1;                        // probability that a step ends the episode
  double gamma_lo = 0.5, gamma_hi = 0.99;    // gamma of a non-terminal state, uniform
  double lambda_lo = 0.1, lambda_hi = 0.95;  // lambda of a step, uniform
  bool on_policy = false;                    // pi = mu, so rho = 1, on every step
  double p_pi_zero = 0.1;                    // off-policy: probability that pi_t = 0
  double pi_lo = 0.0, pi_hi = 1.0;           // off-policy: pi_t otherwise, uniform
  double mu_lo = 0.2, mu_hi = 1.0;           // mu_t, uniform
  double p_binary = 0.5;                     // probability that a feature vector is binary
  double p_active = 0.35;                    // probability that a feature is active
  bool random_interest = false;              // I_t uniform in [0, 2] instead of 1
  bool constant_gamma = false;               // gamma = gamma_hi always, no episode ends
};

// One step of a trajectory; the views in `t` stay valid until the next call
// of RandomTrajectory::next().
struct RandomStep {
  Transition t;
  std::vector<double> C;  // (n_demons) cumulants C_{t+1}
  std::vector<double> Z;  // (n_demons) terminal pseudo-rewards Z_{t+1}
};

class RandomTrajectory {
 public:
  RandomTrajectory(const TrajectoryOptions& options, unsigned seed)
      : o_(options), rng_(seed), buf_{SparseVector(o_.n_features), SparseVector(o_.n_features)} {
    step_.C.resize(o_.n_demons);
    step_.Z.resize(o_.n_demons);
  }

  const RandomStep& next() {
    const double gamma_t = first_ ? 0.0 : step_.t.gamma_tp1;
    first_ = false;
    if (gamma_t == 0.0) Fill(buf_[cur_]);  // a new episode starts anywhere
    Fill(buf_[1 - cur_]);
    Transition& t = step_.t;
    t.x_t = buf_[cur_];
    t.x_tp1 = buf_[1 - cur_];
    t.gamma_t = gamma_t;
    if (o_.constant_gamma) {
      t.gamma_t = o_.gamma_hi;
      t.gamma_tp1 = o_.gamma_hi;
    } else {
      t.gamma_tp1 = U(0, 1) < o_.p_end ? 0.0 : U(o_.gamma_lo, o_.gamma_hi);
    }
    t.lambda = U(o_.lambda_lo, o_.lambda_hi);
    t.mu_t = U(o_.mu_lo, o_.mu_hi);
    t.pi_t = o_.on_policy ? t.mu_t : (U(0, 1) < o_.p_pi_zero ? 0.0 : U(o_.pi_lo, o_.pi_hi));
    t.rho_t = o_.on_policy ? 1.0 : t.pi_t / t.mu_t;
    t.interest = o_.random_interest ? U(0, 2) : 1.0;
    for (std::size_t k = 0; k < o_.n_demons; ++k) {
      step_.C[k] = U(-1, 1);
      step_.Z[k] = U(-1, 1);
    }
    cur_ = 1 - cur_;  // this step's x_tp1 is the next step's x_t
    return step_;
  }

 private:
  double U(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }

  // A random sparse vector: each feature active with probability p_active (at
  // least one), binary or with values of either sign.
  void Fill(SparseVector& v) {
    v.clear();
    const bool binary = U(0, 1) < o_.p_binary;
    for (std::size_t i = 0; i < o_.n_features; ++i) {
      if (U(0, 1) >= o_.p_active) continue;
      const auto idx = static_cast<FeatureIndex>(i);
      if (binary) {
        v.push_back(idx);
      } else {
        v.push_back(idx, U(0, 1) < 0.8 ? U(0.2, 1.5) : -U(0.2, 1.0));
      }
    }
    if (v.empty()) v.push_back(static_cast<FeatureIndex>(U(0, 1) * 0.999 * o_.n_features));
  }

  TrajectoryOptions o_;
  std::mt19937 rng_;
  SparseVector buf_[2];
  int cur_ = 0;
  bool first_ = true;
  RandomStep step_;
};

// Feeds `steps` steps of one trajectory to every learner, each with all of the
// step's cumulants (so each has options.n_demons demons).
template <typename... Learners>
void LearnSideBySide(const TrajectoryOptions& options, unsigned seed, int steps,
                     Learners&... learners) {
  RandomTrajectory traj(options, seed);
  for (int step = 0; step < steps; ++step) {
    const RandomStep& s = traj.next();
    (learners.update(s.t, s.C, s.Z), ...);
  }
}

// Feeds `steps` steps of one trajectory to `group`, a learner of all
// options.n_demons demons, and demon k's cumulant alone to alone[k].
template <typename Group, typename Alone>
void LearnGroupAndAlone(const TrajectoryOptions& options, unsigned seed, int steps, Group& group,
                        std::vector<std::unique_ptr<Alone>>& alone) {
  RandomTrajectory traj(options, seed);
  for (int step = 0; step < steps; ++step) {
    const RandomStep& s = traj.next();
    group.update(s.t, s.C, s.Z);
    for (std::size_t k = 0; k < alone.size(); ++k) alone[k]->update(s.t, s.C[k], s.Z[k]);
  }
}

}  // namespace horde::testing

#endif  // HORDE_TESTS_LEARNERS_THESIS_RANDOM_STEPS_H_
