// Placeholder until the critterbot model lands (issue 4, in progress this session).
#include "robots/factories.h"

namespace horde {

Result<std::unique_ptr<Robot>> make_critterbot(const RobotOptions&) {
  return Status::NotFound("critterbot: not built yet");
}

}  // namespace horde
