// The horde, experiment and sweep files shipped in examples/ (hordes/,
// experiments/, sweeps/), built into the library (cmake/embed.cmake): the
// default horde of `horde run`, the experiments' files and the Python module's
// built-in hordes, available from any directory.
#ifndef HORDE_RUN_SHIPPED_H_
#define HORDE_RUN_SHIPPED_H_

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

namespace horde {

// The text of the shipped file with this base name ("critterbot.toml",
// "thesis-collision.toml").
std::optional<std::string_view> shipped_file(std::string_view name);
// The base names of every shipped file.
std::vector<std::string_view> shipped_file_names();

}  // namespace horde

#endif  // HORDE_RUN_SHIPPED_H_
