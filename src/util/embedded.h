// Files built into the binary (cmake/embed.cmake): the robots' MJCF models,
// the default horde of `horde run` and the report script, so that the
// `horde` binary works from any directory without its source tree.
#ifndef HORDE_SRC_UTIL_EMBEDDED_H_
#define HORDE_SRC_UTIL_EMBEDDED_H_

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

namespace horde {

// The contents of the embedded file with this base name ("critterbot.xml").
std::optional<std::string_view> embedded_file(std::string_view name);
// The base names of every embedded file.
std::vector<std::string_view> embedded_file_names();

}  // namespace horde

#endif  // HORDE_SRC_UTIL_EMBEDDED_H_
