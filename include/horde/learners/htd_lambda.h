// HTD(lambda), hybrid TD: a gradient-TD learner that behaves like GTD(lambda)
// when the target and behaviour policies differ and is exactly TD(lambda)
// on-policy (Hackman 2012; White & White 2016; thesis eq. 5.3). It keeps a
// second, on-policy trace z_b (the thesis' z^mu) beside the off-policy z.
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   z_t     = rho_t (gamma_t lambda z_{t-1} + x_t)
//   z_b_t   = gamma_t lambda z_b_{t-1} + x_t
//   w      += alpha   (delta_t z_t + (x_t - gamma_{t+1} x_{t+1}) ((z_t - z_b_t).h))
//   h      += alpha_h (delta_t z_t - (x_t - gamma_{t+1} x_{t+1}) (z_b_t.h))
//
// The sign before the correction term of w is plus, not the thesis' minus
// (docs/learners.md: the expected update is E[rho delta x] + (A_pi - A_mu)' h).
// With rho = 1 everywhere z = z_b, the correction vanishes and w follows
// TD(lambda) exactly.
//
//   horde::HTDLambda<double, horde::SparseTrace> htd(n, 1, {.alpha = 0.01, .alpha_h = 0.1},
//                                                    horde::TraceOptions{});
//   htd.update(transition, cumulant);
#ifndef HORDE_LEARNERS_HTD_LAMBDA_H_
#define HORDE_LEARNERS_HTD_LAMBDA_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/learners/second_weights.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class HTDLambda final : public WithSecondWeights<PredictionLearner, Real> {
 public:
  // Reads params.alpha and params.alpha_h. Both traces are stored as `trace` says.
  HTDLambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
            const TraceOptions& trace);

  void reset_traces() override {
    z_.clear();
    z_b_.clear();
  }
  std::string_view name() const override { return "htd"; }
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then z, z_b, h.
  void visit_state(StateVisitor& v) override;

  // The off-policy trace z.
  const Trace& trace() const { return z_; }
  // The on-policy (behaviour) trace z_b.
  const Trace& behaviour_trace() const { return z_b_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;

  double alpha_, alpha_h_;
  Trace z_;                                                    // off-policy trace, rho-weighted
  Trace z_b_;                                                  // on-policy trace
  std::vector<double> v_t_, v_tp1_, delta_, zh_, zbh_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_HTD_LAMBDA_H_
