// A simulated robot as a stream: next() reads its sensors, act() steps its
// physics by one time step. The robot never chooses an action itself; the
// caller's behaviour policy does.
//
//   auto robot = horde::make_robot("critterbot", {.seed = 3}).value();
//   horde::RobotStream stream(std::move(robot), {.steps = 10000});
#ifndef HORDE_STREAMS_ROBOT_STREAM_H_
#define HORDE_STREAMS_ROBOT_STREAM_H_

#include <cstdint>
#include <memory>

#include "horde/robots/robot.h"
#include "horde/streams/stream.h"

namespace horde {

struct RobotStreamOptions {
  std::uint64_t steps = 0;  // observations to give before ending; 0 = no end
  std::uint64_t seed = 0;   // for StreamInfo::seed (the robot's own seed)
};

class RobotStream final : public Stream {
 public:
  RobotStream(std::unique_ptr<Robot> robot, const RobotStreamOptions& options = {});

  const StreamInfo& info() const override { return info_; }
  Result<bool> next(StreamStep& step) override;
  Status act(std::size_t action, double b) override;
  StreamCounters counters() const override { return counters_; }
  std::vector<std::pair<std::string, std::uint64_t>> events() const override {
    return robot_->counters();
  }

  Robot& robot() { return *robot_; }
  Robot* simulator() override { return robot_.get(); }

 private:
  std::unique_ptr<Robot> robot_;
  RobotStreamOptions options_;
  StreamInfo info_;
  StreamCounters counters_;
};

}  // namespace horde

#endif  // HORDE_STREAMS_ROBOT_STREAM_H_
