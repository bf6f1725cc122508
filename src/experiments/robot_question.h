// One demon's question asked of a simulated robot, state by state, with the
// engine's own pieces, for the experiments that record data or test a
// learned policy outside the engine: the robot's readings wired to the
// horde's sensors by name (SensorWiring), the signals with their
// missing-reading rule (SignalFrame), and the demon's C, Z, gamma and lambda
// at the state, clamped as the engine clamps them (QuestionFrame).
//
//   auto q = RobotQuestion::create("thesis-collision", spec, 0, robot.info()).value();
//   robot.observe(readings);
//   if (Status s = q->observe(readings); !s.ok()) return s;
//   features.compute(q->signals(), &x);   // x(S_t)
//   ... q->cumulant(), q->gamma() ...      // C_t, gamma(S_t)
#ifndef HORDE_SRC_EXPERIMENTS_ROBOT_QUESTION_H_
#define HORDE_SRC_EXPERIMENTS_ROBOT_QUESTION_H_

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "experiments/common.h"
#include "horde/questions/horde_spec.h"
#include "horde/questions/question_frame.h"
#include "horde/robots/robot.h"
#include "horde/util/status.h"

namespace horde::experiments {

// Not movable: the compiled expressions point into the frames.
class RobotQuestion {
 public:
  // The question of demon `demon` of `spec` (which must outlive it) on a
  // robot with these sensors. An error names `experiment` and a sensor the
  // robot lacks, or the expression that does not compile.
  static Result<std::unique_ptr<RobotQuestion>> create(std::string_view experiment,
                                                       const HordeSpec& spec, std::size_t demon,
                                                       const RobotInfo& robot);
  RobotQuestion(const RobotQuestion&) = delete;
  RobotQuestion& operator=(const RobotQuestion&) = delete;

  // S_t from the robot's readings (robot.info().sensors order): the signals,
  // then the question. InvalidArgument when the state is missing (a signal
  // that is not finite and cannot be held) or C, Z, gamma or lambda is not
  // finite there.
  Status observe(std::span<const double> readings);

  // The signals of the last observe(), in the spec's order.
  std::span<const double> signals() const { return signals_->values(); }
  double cumulant() const { return question_.cumulants()[0]; }
  double terminal() const { return question_.terminals()[0]; }
  double gamma() const { return question_.gamma(); }
  double lambda() const { return question_.lambda(); }
  const SensorWiring& wiring() const { return wiring_; }

 private:
  RobotQuestion() = default;

  std::string experiment_;
  SensorWiring wiring_;
  std::vector<double> observation_;   // (horde sensors) S_t
  std::vector<double> demon_values_;  // (demons) NaN: a question here reads no demon
  std::unique_ptr<SignalFrame> signals_;
  QuestionFrame question_;
  SignalCounters signal_counters_;
  QuestionCounters question_counters_;
};

// The robot's index of each of the spec's actions, by name; an error names
// `experiment`, the action and the set's actions.
Result<std::vector<std::size_t>> robot_actions(std::string_view experiment, const HordeSpec& spec,
                                               const ActionSet& set);

}  // namespace horde::experiments

#endif  // HORDE_SRC_EXPERIMENTS_ROBOT_QUESTION_H_
