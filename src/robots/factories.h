// One factory per robot, each defined in its own src/robots/<robot>.cc;
// make_robot() (robot.cc) dispatches to them by name.
#ifndef HORDE_SRC_ROBOTS_FACTORIES_H_
#define HORDE_SRC_ROBOTS_FACTORIES_H_

#include <memory>

#include "horde/robots/robot.h"

namespace horde {

Result<std::unique_ptr<Robot>> make_critterbot(const RobotOptions& options);
Result<std::unique_ptr<Robot>> make_kobuki(const RobotOptions& options);
Result<std::unique_ptr<Robot>> make_dynamixel(const RobotOptions& options);
Result<std::unique_ptr<Robot>> make_lego(const RobotOptions& options);

}  // namespace horde

#endif  // HORDE_SRC_ROBOTS_FACTORIES_H_
