#include "horde/questions/name_hints.h"

#include "questions/loader.h"

namespace horde {

std::string did_you_mean(std::string_view name, std::span<const std::string> candidates) {
  return questions_internal::did_you_mean(name, candidates);
}

std::string name_list(std::span<const std::string> names, std::size_t max_shown) {
  return questions_internal::name_list(names, max_shown);
}

}  // namespace horde
