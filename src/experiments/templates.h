// The Markdown templates of the experiments' reports
// (src/experiments/templates/*.md), built into the library
// (cmake/embed.cmake) so that an experiment writes its report from any
// directory. report_template.h reads them.
#ifndef HORDE_SRC_EXPERIMENTS_TEMPLATES_H_
#define HORDE_SRC_EXPERIMENTS_TEMPLATES_H_

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

namespace horde::experiments {

// The text of the template with this base name ("horde-time-to-stop.md").
std::optional<std::string_view> report_template_file(std::string_view name);
// The base names of every template.
std::vector<std::string_view> report_template_file_names();

}  // namespace horde::experiments

#endif  // HORDE_SRC_EXPERIMENTS_TEMPLATES_H_
