// PLACEHOLDER: replaced by the sweep runner (issue 5).
#include "horde/experiments/sweep.h"

namespace horde {
Result<SweepSpec> parse_sweep_file(std::string_view, const std::string& file) {
  return Status::InvalidArgument(file + ": sweeps are not implemented yet");
}
Result<SweepSpec> load_sweep_file(const std::string& path) { return parse_sweep_file("", path); }
}  // namespace horde
