// The catalogue of learners: names as `horde learn --algorithm` takes them,
// what each reads from LearnerParams, and factories that build one by name.
//
//   horde::LearnerSpec spec{.algorithm = "gtd", .params = {.alpha = 0.01, .alpha_h = 0.001}};
//   if (horde::Status s = horde::validate(spec); !s.ok()) ...
//   auto learner = horde::make_prediction_learner<double>(spec, n_features, 1);
#ifndef HORDE_LEARNERS_REGISTRY_H_
#define HORDE_LEARNERS_REGISTRY_H_

#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "horde/learners/learner_params.h"
#include "horde/learners/prediction_learner.h"
#include "horde/traces/trace_options.h"
#include "horde/util/status.h"

namespace horde {

struct LearnerInfo {
  std::string_view name;     // canonical name, e.g. "gtd"
  std::string_view aliases;  // comma-separated other names, e.g. "tdc"
  std::string_view title;    // e.g. "GTD(lambda) = TDC(lambda)"
  std::string_view source;   // paper, section, equation
  // The LearnerParams fields it reads, by name ("alpha", "alpha_h"), in the
  // order help and messages list them.
  std::span<const std::string_view> uses;
  bool control;      // learns action values (ControlLearner)
  bool has_h;        // has second weights h
  bool needs_pi_mu;  // needs pi(A_t|S_t) and b(A_t|S_t), not only rho_t
};

// Every learner, prediction first, in documentation order.
std::span<const LearnerInfo> learners();
// The learner with this canonical name or alias, or nullptr.
const LearnerInfo* find_learner(std::string_view name);
// Whether `info` reads parameter `field` (a LearnerParams field name).
bool uses_param(const LearnerInfo& info, std::string_view field);

struct LearnerSpec {
  std::string algorithm;  // canonical name or alias
  LearnerParams params;
  TraceOptions trace;
};

// Checks that the algorithm exists and that every parameter it reads is in
// range; the message names the parameter and the range expected.
Status validate(const LearnerSpec& spec);

// Builds a prediction learner for a group of n_demons demons over n_features
// features. Fails (InvalidArgument) on an unknown name, a control learner, or
// an invalid spec.
template <typename Real>
Result<std::unique_ptr<PredictionLearner<Real>>> make_prediction_learner(const LearnerSpec& spec,
                                                                         std::size_t n_features,
                                                                         std::size_t n_demons);

}  // namespace horde

#endif  // HORDE_LEARNERS_REGISTRY_H_
