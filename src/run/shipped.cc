#include "horde/run/shipped.h"

#include <fmt/format.h>

#include <string>

#include "horde/questions/horde_file.h"

namespace horde {

Result<HordeSpec> load_shipped_horde(std::string_view name) {
  const std::optional<std::string_view> text = shipped_file(name);
  if (!text) return Status::NotFound(fmt::format("the horde {} is not built in", name));
  return parse_horde_file(std::string(*text), fmt::format("(built in) {}", name));
}

}  // namespace horde
