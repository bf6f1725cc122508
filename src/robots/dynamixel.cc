// Placeholder until the dynamixel model lands (issue 4, in progress this session).
#include "robots/factories.h"

namespace horde {

Result<std::unique_ptr<Robot>> make_dynamixel(const RobotOptions&) {
  return Status::NotFound("dynamixel: not built yet");
}

}  // namespace horde
