// The robots' MJCF models, built into the library (cmake/embed.cmake) so that
// a simulated robot starts from any directory without the source tree.
#ifndef HORDE_SRC_ROBOTS_MODELS_H_
#define HORDE_SRC_ROBOTS_MODELS_H_

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

namespace horde {

// The text of the model with this base name ("critterbot.xml").
std::optional<std::string_view> model_file(std::string_view name);
// The base names of every model.
std::vector<std::string_view> model_file_names();

}  // namespace horde

#endif  // HORDE_SRC_ROBOTS_MODELS_H_
