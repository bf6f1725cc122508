// Emphatic TD(lambda): off-policy TD(lambda) whose updates are reweighted by
// a follow-on trace F so that their distribution is the target policy's, which
// makes it stable off-policy (Sutton, Mahmood & White 2016; thesis eq. 5.6).
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   F_t     = rho_{t-1} gamma_t F_{t-1} + I_t,   F_{-1} = 0
//   M_t     = lambda I_t + (1 - lambda) F_t
//   z_t     = rho_t (gamma_t lambda z_{t-1} + M_t x_t)
//   w      += alpha delta_t z_t
//
// rho_{t-1} is the ratio of the previous update; I_t is Transition::interest.
// A step with gamma_t = 0 gives F_t = I_t.
//
//   horde::ETDLambda<double, horde::SparseTrace> etd(n, 1, {.alpha = 0.01},
//                                                    horde::TraceOptions{});
//   etd.update(transition, cumulant);
#ifndef HORDE_LEARNERS_ETD_LAMBDA_H_
#define HORDE_LEARNERS_ETD_LAMBDA_H_

#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class ETDLambda final : public PredictionLearner<Real> {
 public:
  // Reads params.alpha.
  ETDLambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
            const TraceOptions& trace);

  // Clears z and the follow-on trace (F = 0, as before the first step).
  void reset_traces() override {
    z_.clear();
    F_ = 0.0;
    rho_tm1_ = 0.0;
  }
  std::string_view name() const override { return "etd"; }
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then z, F, rho_tm1.
  void visit_state(StateVisitor& v) override;

  const Trace& trace() const { return z_; }
  // The follow-on trace F_t of the last update.
  double followon() const { return F_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;

  double alpha_;
  Trace z_;
  double F_ = 0.0;                                  // follow-on trace F_{t-1}, shared by the group
  double rho_tm1_ = 0.0;                            // rho_{t-1}, the ratio of the previous update
  std::vector<double> v_t_, v_tp1_, delta_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_ETD_LAMBDA_H_
