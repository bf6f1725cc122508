// PTD(lambda), provisional TD: off-policy TD(lambda) with provisional
// weights h that undo, at the next step, the part of the update that the
// importance ratio would not have made (Sutton, Mahmood, Precup & van Hasselt
// 2014; thesis eq. 5.9, used as printed). On-policy (rho = 1) it is exactly
// TD(lambda); off-policy with lambda = 1 it is equivalent to Monte Carlo.
//
//   delta_t     = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   delta_bar_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} +             w.x_{t+1} - w.x_t
//   z_t         = rho_t (gamma_t lambda z_{t-1} + x_t)
//   w_{t+1}     = w_t + alpha delta_t z_t + (rho_t - 1) h_t
//   h_{t+1}     = gamma_{t+1} lambda (rho_t h_t + alpha delta_bar_t z_t)
//
// The thesis' delta_bar has R_{t+1} where this has C_{t+1} + (1 - gamma_{t+1})
// Z_{t+1}: the terminal pseudo-reward enters as part of the reward, exactly as
// it does in delta_t (it only matters for 0 < gamma_{t+1} < 1, since
// gamma_{t+1} = 0 zeroes h_{t+1}).
//
// Cost. Every entry of h is rescaled each step, so h is kept as one scalar
// times a matrix, h = s * h_tilde, and the rescaling costs O(1). h is kept
// on a list of rows (its support): a row enters when the trace adds to it and
// leaves when it is outside z_t and its next value gamma_{t+1} lambda rho_t h_t
// falls below the trace's threshold (for a dense trace: is exactly zero).
// Outside z_t, h decays exactly as the trace would, so the support is about
// as large as the trace's and an update costs O(non-zeros of x_t, x_{t+1},
// the trace and that support). With an exact trace (dense, or sparse with
// threshold 0 and no cap) this is eq. 5.9 up to rounding, including with
// signed features, where an entry of z_t can cancel to zero while h_t does not.
// s is renormalised into h_tilde when it leaves [1e-150, 1e150] (double
// weights; [1e-15, 1e15] for float weights), and h is set to zero, s = 1,
// whenever gamma_{t+1} lambda rho_t = 0.
//
// A step with gamma_t = 0 starts an episode with h_t = 0 (what the previous
// step's gamma_{t+1} = 0 gives), and reset_traces() zeroes h with z: h is a
// per-episode provisional correction, not a learned weight.
//
//   horde::PTDLambda<double, horde::SparseTrace> ptd(n, 1, {.alpha = 0.01},
//                                                    horde::TraceOptions{});
//   ptd.update(transition, cumulant);
#ifndef HORDE_LEARNERS_PTD_LAMBDA_H_
#define HORDE_LEARNERS_PTD_LAMBDA_H_

#include <cstdint>
#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/traces/trace_options.h"

namespace horde {

template <typename Real, typename Trace>
class PTDLambda final : public PredictionLearner<Real> {
 public:
  // Reads params.alpha.
  PTDLambda(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
            const TraceOptions& trace);

  // Clears z and zeroes the provisional weights h.
  void reset_traces() override;
  std::string_view name() const override { return "ptd"; }
  // Includes w and h over x_t, x_tp1 and z, and w over every entry that the
  // last update's (rho_t - 1) h_t term changed.
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then z, h_tilde, h_scale (s), h_support (the rows where
  // h_tilde may be non-zero, in their order), h_term_max (what
  // max_abs_touched reports for the last update) and renormalisations.
  void visit_state(StateVisitor& v) override;
  bool has_h() const override { return true; }
  // Writes h = s * h_tilde.
  void copy_h(std::span<double> out) const override;
  // Sets h. The next update uses all of it in its (rho_t - 1) h_t term; from
  // then on h is kept on the trace's support.
  void set_h(std::span<const double> in) override;

  const Trace& trace() const { return z_; }
  // The number of features where h is stored. After an update it is at most
  // the number of entries of the trace, which bounds the next update's cost.
  std::size_t h_entries() const { return support_.size(); }
  // How many times the scale factor s has been folded back into h_tilde.
  std::uint64_t renormalisations() const { return renormalisations_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;
  // h = 0: zeroes h_tilde on its support, empties the support, s = 1.
  void clear_h();
  // h_tilde *= s, s = 1.
  void renormalise();

  double alpha_;
  Trace z_;
  WeightMatrix<Real> h_tilde_;             // (n_features x n_demons); h = s_ * h_tilde_
  double s_ = 1.0;                         // the scale factor of h, shared by the group
  std::vector<FeatureIndex> support_;      // features where h_tilde_ may be non-zero
  double drop_below_ = 0.0;                // h rows outside z_t below this are dropped
  std::vector<unsigned char> in_support_;  // (n_features): 1 when listed in support_
  double h_term_max_ = 0.0;  // max |w| over the rows the last (rho_t - 1) h_t term changed
  std::uint64_t renormalisations_ = 0;
  std::vector<double> v_t_, v_tp1_, delta_, delta_bar_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_PTD_LAMBDA_H_
