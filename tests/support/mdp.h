// Small Markov decision processes with known answers, for learner tests:
// random MDPs whose TD fixed points are computed exactly with Eigen, Baird's
// counterexample and the Collision chain (docs/learners.md, "Test problems").
#ifndef HORDE_TESTS_SUPPORT_MDP_H_
#define HORDE_TESTS_SUPPORT_MDP_H_

#include <Eigen/Core>
#include <random>
#include <vector>

#include "horde/features/sparse_vector.h"

namespace horde::testing {

// A finite MDP with linear features, a behaviour policy b and a target pi.
struct FiniteMDP {
  int n_states = 0;
  int n_actions = 0;
  std::vector<Eigen::MatrixXd> P;  // P[a](s, s'): transition probabilities
  Eigen::MatrixXd R;               // (n_states x n_actions): expected reward
  Eigen::MatrixXd X;               // (n_states x n_features): x(s) as rows
  Eigen::MatrixXd b;               // (n_states x n_actions): behaviour
  Eigen::MatrixXd pi;              // (n_states x n_actions): target
  double gamma = 0.9;              // constant continuation

  // P_pi(s, s') = sum_a pi(a|s) P[a](s, s'); same for b.
  Eigen::MatrixXd P_policy(const Eigen::MatrixXd& policy) const;
  Eigen::VectorXd r_policy(const Eigen::MatrixXd& policy) const;
  // The stationary distribution of the chain under b.
  Eigen::VectorXd d_behaviour() const;
  // True values of pi: v = (I - gamma P_pi)^-1 r_pi.
  Eigen::VectorXd v_pi() const;
  // The off-policy TD(lambda) fixed point, weighted by d_b:
  // A = X' D (I - g lam P)^-1 (I - g P) X, b = X' D (I - g lam P)^-1 r.
  Eigen::VectorXd td_fixed_point(double lambda) const;
  // The emphatic TD(0) fixed point (interest 1): D replaced by
  // diag(f), f = (I - g P_pi')^-1 d_b.
  Eigen::VectorXd etd0_fixed_point() const;
  // The TD(0) key matrix A = X' D (I - g P_pi) X.
  Eigen::MatrixXd A_td0() const;
};

// A random MDP: Dirichlet-like transitions, rewards in [-1, 1], real-valued
// features in [0, 1), a random behaviour and a target near it (ratios within
// [1/spread, spread]); `on_policy` makes pi = b.
FiniteMDP RandomMDP(int n_states, int n_actions, int n_features, bool on_policy,
                    std::mt19937_64& rng);

// One sampled step of a FiniteMDP under b.
struct SampledStep {
  int s, a, sp;
  double r;
  double pi, mu;  // pi(a|s), b(a|s)
};
// Draws a from b(.|s), s' from P[a](s, .).
SampledStep SampleStep(const FiniteMDP& m, int s, std::mt19937_64& rng);

// The features of state s of m as a real-valued sparse vector.
SparseVector StateFeatures(const FiniteMDP& m, int s);

}  // namespace horde::testing

#endif  // HORDE_TESTS_SUPPORT_MDP_H_
