// Placeholder until the kobuki model lands (issue 4, in progress this session).
#include "robots/factories.h"

namespace horde {

Result<std::unique_ptr<Robot>> make_kobuki(const RobotOptions&) {
  return Status::NotFound("kobuki: not built yet");
}

}  // namespace horde
