// The parameters of every learner, in one plain struct so that the command
// line, horde files and Python can fill it the same way. Each learner reads
// only the fields it documents (docs/learners.md); the rest are ignored.
#ifndef HORDE_LEARNERS_LEARNER_PARAMS_H_
#define HORDE_LEARNERS_LEARNER_PARAMS_H_

#include <limits>

namespace horde {

struct LearnerParams {
  double alpha = 0.0;      // step size of the main weights w
  double alpha_h = 0.0;    // step size of the second weights h (thesis: eta * alpha)
  double beta = 0.0;       // ETD(lambda, beta): decay of the follow-on trace
  double zeta = 0.0;       // ABTD / Greedy-ABQ: trace parameter in [0, 1]
  double psi0 = 1.0;       // ABTD: 1 / max_{s,a} max(pi, mu)
  double psi_max = 1.0;    // ABTD: 1 / min_{s,a} max(pi, mu)
  double rho_bar = 1.0;    // V-trace: truncation of rho_t in the update
  double c_bar = 1.0;      // V-trace: truncation of rho in the trace
  double tdrc_beta = 1.0;  // TDRC: regularisation of h
  double epsilon = 0.0;    // Expected Sarsa: epsilon of the epsilon-greedy target

  // Field by field, by value: the engine lets demons share a unit only when
  // their parameters are equal (docs/horde.md).
  bool operator==(const LearnerParams&) const = default;
};

}  // namespace horde

#endif  // HORDE_LEARNERS_LEARNER_PARAMS_H_
