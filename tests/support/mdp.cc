#include "support/mdp.h"

#include <Eigen/LU>

namespace horde::testing {

Eigen::MatrixXd FiniteMDP::P_policy(const Eigen::MatrixXd& policy) const {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(n_states, n_states);
  for (int s = 0; s < n_states; ++s)
    for (int a = 0; a < n_actions; ++a) out.row(s) += policy(s, a) * P[a].row(s);
  return out;
}

Eigen::VectorXd FiniteMDP::r_policy(const Eigen::MatrixXd& policy) const {
  return (policy.array() * R.array()).rowwise().sum();
}

Eigen::VectorXd FiniteMDP::d_behaviour() const {
  // Power iteration on d' = d' P_b; the chains here are irreducible and aperiodic.
  Eigen::MatrixXd Pb = P_policy(b);
  Eigen::RowVectorXd d = Eigen::RowVectorXd::Constant(n_states, 1.0 / n_states);
  for (int i = 0; i < 10000; ++i) d = d * Pb;
  return d.transpose() / d.sum();
}

Eigen::VectorXd FiniteMDP::v_pi() const {
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n_states, n_states);
  return (I - gamma * P_policy(pi)).lu().solve(r_policy(pi));
}

Eigen::VectorXd FiniteMDP::td_fixed_point(double lambda) const {
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n_states, n_states);
  const Eigen::MatrixXd Pp = P_policy(pi);
  const Eigen::MatrixXd D = d_behaviour().asDiagonal();
  const Eigen::MatrixXd Lam = (I - gamma * lambda * Pp).inverse();
  const Eigen::MatrixXd A = X.transpose() * D * Lam * (I - gamma * Pp) * X;
  const Eigen::VectorXd bb = X.transpose() * D * Lam * r_policy(pi);
  return A.lu().solve(bb);
}

Eigen::VectorXd FiniteMDP::etd0_fixed_point() const {
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n_states, n_states);
  const Eigen::MatrixXd Pp = P_policy(pi);
  const Eigen::VectorXd f = (I - gamma * Pp.transpose()).lu().solve(d_behaviour());
  const Eigen::MatrixXd M = f.asDiagonal();
  const Eigen::MatrixXd A = X.transpose() * M * (I - gamma * Pp) * X;
  return A.lu().solve(X.transpose() * M * r_policy(pi));
}

Eigen::MatrixXd FiniteMDP::A_td0() const {
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n_states, n_states);
  const Eigen::MatrixXd D = d_behaviour().asDiagonal();
  return X.transpose() * D * (I - gamma * P_policy(pi)) * X;
}

FiniteMDP RandomMDP(int n_states, int n_actions, int n_features, bool on_policy,
                    std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  FiniteMDP m;
  m.n_states = n_states;
  m.n_actions = n_actions;
  for (int a = 0; a < n_actions; ++a) {
    Eigen::MatrixXd Pa(n_states, n_states);
    for (int s = 0; s < n_states; ++s) {
      for (int sp = 0; sp < n_states; ++sp) Pa(s, sp) = -std::log(1.0 - u(rng));  // Exp(1)
      Pa.row(s) /= Pa.row(s).sum();
    }
    m.P.push_back(Pa);
  }
  m.R = Eigen::MatrixXd(n_states, n_actions);
  for (int s = 0; s < n_states; ++s)
    for (int a = 0; a < n_actions; ++a) m.R(s, a) = 2.0 * u(rng) - 1.0;
  m.X = Eigen::MatrixXd(n_states, n_features);
  for (int s = 0; s < n_states; ++s)
    for (int j = 0; j < n_features; ++j) m.X(s, j) = u(rng);
  m.b = Eigen::MatrixXd(n_states, n_actions);
  m.pi = Eigen::MatrixXd(n_states, n_actions);
  for (int s = 0; s < n_states; ++s) {
    for (int a = 0; a < n_actions; ++a) {
      m.b(s, a) = 0.5 + u(rng);
      m.pi(s, a) = on_policy ? m.b(s, a) : m.b(s, a) * (0.5 + u(rng));
    }
    m.b.row(s) /= m.b.row(s).sum();
    m.pi.row(s) /= m.pi.row(s).sum();
  }
  return m;
}

SampledStep SampleStep(const FiniteMDP& m, int s, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SampledStep st{};
  st.s = s;
  double c = u(rng);
  st.a = m.n_actions - 1;
  for (int a = 0; a < m.n_actions; ++a) {
    if (c < m.b(s, a)) {
      st.a = a;
      break;
    }
    c -= m.b(s, a);
  }
  c = u(rng);
  st.sp = m.n_states - 1;
  for (int sp = 0; sp < m.n_states; ++sp) {
    if (c < m.P[st.a](s, sp)) {
      st.sp = sp;
      break;
    }
    c -= m.P[st.a](s, sp);
  }
  st.r = m.R(s, st.a);
  st.pi = m.pi(s, st.a);
  st.mu = m.b(s, st.a);
  return st;
}

SparseVector StateFeatures(const FiniteMDP& m, int s) {
  SparseVector x(static_cast<std::size_t>(m.X.cols()));
  for (int j = 0; j < m.X.cols(); ++j) x.push_back(static_cast<FeatureIndex>(j), m.X(s, j));
  return x;
}

}  // namespace horde::testing
