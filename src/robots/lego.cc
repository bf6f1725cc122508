// Placeholder until the lego model lands (issue 4, in progress this session).
#include "robots/factories.h"

namespace horde {

Result<std::unique_ptr<Robot>> make_lego(const RobotOptions&) {
  return Status::NotFound("lego: not built yet");
}

}  // namespace horde
