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

#include "horde/questions/horde_spec.h"
#include "horde/util/status.h"

namespace horde {

// The default horde of `horde run`: 1,099 demons on the simulated Critterbot.
inline constexpr const char* kDefaultHordeFile = "critterbot.toml";

// The text of the shipped file with this base name ("critterbot.toml",
// "thesis-collision.toml").
std::optional<std::string_view> shipped_file(std::string_view name);
// The base names of every shipped file.
std::vector<std::string_view> shipped_file_names();

// The shipped horde file of this base name, loaded; messages name it
// "(built in) NAME". NotFound when no such file is built in.
Result<HordeSpec> load_shipped_horde(std::string_view name = kDefaultHordeFile);

}  // namespace horde

#endif  // HORDE_RUN_SHIPPED_H_
