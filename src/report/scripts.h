// The Python scripts that draw reports, built into the library
// (cmake/embed.cmake) so that reports are drawn from any directory.
#ifndef HORDE_SRC_REPORT_SCRIPTS_H_
#define HORDE_SRC_REPORT_SCRIPTS_H_

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

namespace horde {

// The text of the script with this base name ("plot.py").
std::optional<std::string_view> report_script(std::string_view name);
std::vector<std::string_view> report_script_names();

}  // namespace horde

#endif  // HORDE_SRC_REPORT_SCRIPTS_H_
