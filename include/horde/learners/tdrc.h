// TDRC: TD with regularized corrections. GTD(lambda) = TDC(lambda) whose
// second weights h are pulled towards 0 by an l2 penalty beta ||h||^2 / 2, so
// that the correction stays small and TDRC behaves like TD where TD is sound
// and like TDC where it is not (Ghiassian, Patterson, Garg, Gupta, White &
// White 2020, "Gradient Temporal-Difference Learning with Regularized
// Corrections", ICML 2020; the paper sets alpha_h = alpha and beta = 1).
//
// The paper gives lambda = 0. Here lambda enters through the shared trace as
// in GTD(lambda), as in the lambda-version of Ghiassian & Sutton's
// OffpolicyAlgorithms code; at lambda = 0 (z = rho x) it is the published
// TDRC, with beta = 0 it is GTD(lambda) exactly:
//
//   delta_t = C_{t+1} + (1 - gamma_{t+1}) Z_{t+1} + gamma_{t+1} w.x_{t+1} - w.x_t
//   z_t     = rho_t (gamma_t lambda z_{t-1} + x_t)
//   w      += alpha (delta_t z_t - gamma_{t+1} (1 - lambda) (z_t.h) x_{t+1})
//   h      += alpha_h (delta_t z_t - (h.x_t) x_t) - alpha_h beta h
//
// The decay term touches every entry of h, so h is stored as s * h_tilde:
// the decay multiplies the scalar s by (1 - alpha_h beta) and each addition is
// divided by the new s, which keeps a step O(active features). When s falls
// below sqrt(min Real) (1.5e-154 for double, 1.1e-19 for float), s is reset
// to 1 and a new epoch begins, in O(1): each row of h_tilde remembers the
// epoch it was last written in and is brought into the current one, lazily,
// the next time a step touches it (multiplied by the scale the previous epoch
// ended with). A row untouched for two whole epochs has decayed by more than
// s_min^2 relative to its value then and is read as 0 (1e-308 relative for
// double). So no step ever costs O(n_features).
// REQUIRES: alpha_h * beta < 1 (past it, 1 - alpha_h beta <= 0 is applied
// to every entry of h, O(n_features) a step, so the equation still holds).
//
//   horde::LearnerParams p{.alpha = 0.01, .alpha_h = 0.01, .tdrc_beta = 1.0};
//   horde::TDRC<double, horde::SparseTrace> tdrc(n, 1, p, {});
//   tdrc.update(transition, cumulant);
#ifndef HORDE_LEARNERS_TDRC_H_
#define HORDE_LEARNERS_TDRC_H_

#include <cstdint>
#include <vector>

#include "horde/learners/prediction_learner.h"
#include "horde/traces/trace_options.h"
#include "horde/util/huge_page_allocator.h"

namespace horde {

template <typename Real, typename Trace>
class TDRC final : public PredictionLearner<Real> {
 public:
  // Reads params.alpha, params.alpha_h and params.tdrc_beta.
  // REQUIRES: params.alpha_h * params.tdrc_beta < 1.
  TDRC(std::size_t n_features, std::size_t n_demons, const LearnerParams& params,
       const TraceOptions& trace);

  void reset_traces() override { z_.clear(); }
  std::string_view name() const override { return "tdrc"; }
  double max_abs_touched(const Transition& t) const override;
  // The base's w, then z, h_tilde, h_scale (s), h_epoch (each row's epoch),
  // epoch_now and last_epoch_scale.
  void visit_state(StateVisitor& v) override;
  bool has_h() const override { return true; }
  void copy_h(std::span<double> out) const override;
  void set_h(std::span<const double> in) override;

  // Feature i of demon k's second weights.
  double h(std::size_t i, std::size_t k) const {
    return h_scale_ * epoch_factor(static_cast<FeatureIndex>(i)) *
           static_cast<double>(h_tilde_(i, k));
  }
  // The scale s of h = s * h_tilde, in (s_min, 1].
  double h_scale() const { return h_scale_; }
  const Trace& trace() const { return z_; }

 private:
  void do_update(const Transition& t, std::span<const double> cumulant,
                 std::span<const double> terminal) override;
  // h_tilde = s * h_tilde, s = 1: O(n_features * n_demons); only for the
  // invalid alpha_h * beta >= 1, where the scale would reach 0.
  void materialise_h();
  // Starts a new epoch: s = 1, O(1).
  void new_epoch();
  // What row i must be multiplied by to be in the current epoch's units.
  double epoch_factor(FeatureIndex i) const {
    const std::uint32_t e = epoch_[i];
    return e == epoch_now_ ? 1.0 : (e + 1 == epoch_now_ ? last_epoch_scale_ : 0.0);
  }
  // Brings row i into the current epoch.
  void refresh(FeatureIndex i);
  void refresh(SparseView x) {
    for (FeatureIndex i : x.indices) refresh(i);
  }

  double alpha_, alpha_h_, beta_;
  double decay_;  // 1 - alpha_h beta
  Trace z_;
  WeightMatrix<Real> h_tilde_;  // (n_features x n_demons), h = h_scale_ * h_tilde_
  double h_scale_ = 1.0;        // s
  // (n_features): the epoch row i of h_tilde was last brought up to date in.
  std::vector<std::uint32_t, HugePageAllocator<std::uint32_t>> epoch_;
  std::uint32_t epoch_now_ = 0;
  double last_epoch_scale_ = 1.0;                             // s when the previous epoch ended
  std::vector<double> v_t_, v_tp1_, delta_, zh_, hx_, coef_;  // (n_demons) scratch
};

}  // namespace horde

#endif  // HORDE_LEARNERS_TDRC_H_
