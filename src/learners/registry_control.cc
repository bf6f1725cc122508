#include <fmt/format.h>

#include "horde/learners/control_registry.h"
#include "learners/learner_table.h"

namespace horde {

template <typename Real>
Result<std::unique_ptr<ControlLearner<Real>>> make_control_learner(const LearnerSpec& spec,
                                                                   std::size_t n_features,
                                                                   std::size_t n_actions) {
  if (Status s = validate(spec); !s.ok()) return s;
  const LearnerInfo* info = find_learner(spec.algorithm);
  if (!info->control)
    return Status::InvalidArgument(fmt::format(
        "algorithm '{}' learns state values: it is a prediction learner, not a control learner",
        info->name));
  if (n_features == 0 || n_actions == 0)
    return Status::InvalidArgument("a control learner needs at least one feature and one action");
  const LearnerRow* row = learner_row(info->name);
  if (row == nullptr)
    return Status::InvalidArgument(fmt::format("no factory for '{}'", info->name));
  return row->make.control<Real>()(spec, n_features, n_actions);
}

template Result<std::unique_ptr<ControlLearner<float>>> make_control_learner<float>(
    const LearnerSpec&, std::size_t, std::size_t);
template Result<std::unique_ptr<ControlLearner<double>>> make_control_learner<double>(
    const LearnerSpec&, std::size_t, std::size_t);

}  // namespace horde
