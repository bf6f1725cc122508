// The returns of the demons that follow one policy, summed along a
// trajectory that starts at S_t: what a rollout from a simulator's snapshot
// (run/evaluation.h) and an excursion of a live robot (run/excursions.h)
// both compute.
//
//   auto r = horde::PolicyReturns::create(spec, demons, signals, values).value();
//   r.start();                          // at S_t
//   while (...) {                       // S_{t+1}, S_{t+2}, ... reached
//     ... signals (and demon values) of S_{t+k} computed ...
//     if (!r.step(epsilon)) break;      // false: every return converged
//   }
//   r.ret(k), r.length(k), r.converged(k)
//
// For demon k: G_t = sum_{j >= 1} Gamma_{j-1} (C_{t+j} + (1 - gamma_{t+j}) Z_{t+j}),
// Gamma_j = gamma_{t+1} ... gamma_{t+j}, the return of the online check
// (engine/online_return.h), evaluated with the engine's own rules
// (questions/question_frame.h: gamma and lambda clamped into [0, 1]). A
// demon's return has converged once Gamma_j < epsilon (0 at a termination).
// A state whose gamma is not finite ends the returns of the demons that
// share it, and one whose C or Z is not finite ends that demon's return: they
// are not converged; the others go on.
#ifndef HORDE_RUN_ROLLOUT_RETURNS_H_
#define HORDE_RUN_ROLLOUT_RETURNS_H_

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "horde/questions/horde_spec.h"
#include "horde/questions/question_frame.h"
#include "horde/util/status.h"

namespace horde {

class PolicyReturns {
 public:
  PolicyReturns() = default;
  // `demons` (indices of spec.demons) in any order; their questions are
  // compiled against `signals` and `demon_values`, which must outlive this
  // and never move. REQUIRES: demons is not empty.
  static Result<PolicyReturns> create(const HordeSpec& spec, std::vector<std::size_t> demons,
                                      std::span<double> signals, std::span<double> demon_values);

  // A new trajectory from S_t: every return 0, every product 1.
  void start();
  // S_{t+j} has been reached and its signals (and demon values) computed:
  // adds its terms to every open return. False once none is open.
  bool step(double epsilon);
  bool open() const { return n_open_ > 0; }
  // Ends the trajectory: returns still open stay not converged.
  void stop() { n_open_ = 0; }

  const std::vector<std::size_t>& demons() const { return demons_; }
  double ret(std::size_t k) const { return ret_[k]; }
  std::uint32_t length(std::size_t k) const { return length_[k]; }
  bool converged(std::size_t k) const { return converged_[k] != 0; }

 private:
  struct Group {  // demons that share gamma and lambda
    QuestionFrame question;
    std::vector<std::size_t> ks;  // their positions in demons_
    double product = 1.0;         // Gamma so far
    std::size_t alive = 0;        // of ks, the returns still being summed
  };
  std::vector<std::size_t> demons_;
  std::vector<Group> groups_;
  std::vector<double> ret_;
  std::vector<std::uint32_t> length_;
  std::vector<std::uint8_t> converged_;
  std::vector<std::uint8_t> alive_;  // (K) its return still being summed
  std::size_t n_open_ = 0;
};

}  // namespace horde

#endif  // HORDE_RUN_ROLLOUT_RETURNS_H_
