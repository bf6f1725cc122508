#include "horde/engine/finite_state.h"

#include <fmt/format.h>

#include <cmath>

namespace horde {

void FiniteStateCheck::fail(std::string_view name, std::string_view problem) {
  if (status_.ok())
    status_ = Status::Corruption("section \"" + std::string(name) + "\": " + std::string(problem));
}

template <typename Real>
void FiniteStateCheck::check(std::string_view name, std::span<Real> values) {
  if (!status_.ok() || (!part_.empty() && name.find(part_) == std::string_view::npos)) return;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double x = static_cast<double>(values[i]);
    if (std::isfinite(x)) continue;
    fail(name, fmt::format("entry {} of {} is {}; learning state is always finite (a diverging "
                           "demon is frozen with its weights zeroed), so the file was altered",
                           i, values.size(), x));
    return;
  }
}

template void FiniteStateCheck::check(std::string_view, std::span<float>);
template void FiniteStateCheck::check(std::string_view, std::span<double>);
template void FiniteStateCheck::check(std::string_view, std::span<const double>);

}  // namespace horde
