// The one table of learners: for each, its catalogue row (name, aliases,
// title, source, the parameters it reads, whether it learns action values)
// and the factories that build it. The registry (registry.cc,
// registry_control.cc) reads nothing else, so a learner is added by one row
// in learner_table.cc.
//
// Internal to the learners: not a public header.
#ifndef HORDE_SRC_LEARNERS_LEARNER_TABLE_H_
#define HORDE_SRC_LEARNERS_LEARNER_TABLE_H_

#include <cstddef>
#include <memory>
#include <span>
#include <string_view>
#include <type_traits>

#include "horde/learners/control_learner.h"
#include "horde/learners/prediction_learner.h"
#include "horde/learners/registry.h"

namespace horde {

// Builds the learner for a spec that validate() accepted; the second size is
// n_demons (prediction) or n_actions (control).
template <typename Real>
using PredictionFactory = std::unique_ptr<PredictionLearner<Real>> (*)(const LearnerSpec& spec,
                                                                       std::size_t n_features,
                                                                       std::size_t n_demons);
template <typename Real>
using ControlFactory = std::unique_ptr<ControlLearner<Real>> (*)(const LearnerSpec& spec,
                                                                 std::size_t n_features,
                                                                 std::size_t n_actions);

// A prediction learner has the prediction factories, a control learner the
// control ones; the others are null.
struct LearnerFactories {
  PredictionFactory<float> prediction_float = nullptr;
  PredictionFactory<double> prediction_double = nullptr;
  ControlFactory<float> control_float = nullptr;
  ControlFactory<double> control_double = nullptr;

  template <typename Real>
  PredictionFactory<Real> prediction() const {
    if constexpr (std::is_same_v<Real, float>)
      return prediction_float;
    else
      return prediction_double;
  }
  template <typename Real>
  ControlFactory<Real> control() const {
    if constexpr (std::is_same_v<Real, float>)
      return control_float;
    else
      return control_double;
  }
};

struct LearnerRow {
  LearnerInfo info;
  LearnerFactories make;
};

// Every learner, prediction first, in documentation order (the order of
// horde::learners(), `horde learn --help` and horde.learners() in Python).
std::span<const LearnerRow> learner_table();

// Whether every row has the factories of its kind and only those, and the
// prediction learners come first.
bool learner_table_is_consistent();
// The row of the learner with this canonical name, or nullptr.
const LearnerRow* learner_row(std::string_view name);

}  // namespace horde

#endif  // HORDE_SRC_LEARNERS_LEARNER_TABLE_H_
