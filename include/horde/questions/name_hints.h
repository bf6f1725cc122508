// Hints for a name that is not among those there are: the names it is
// probably a typo of, and a short list of the names there are, so that a
// robot's 3,609 camera channels make a message of one line.
//
//   horde::did_you_mean("ir9", sensors);  // ` (did you mean "ir0" or "ir1"?)`
//   horde::name_list(sensors, 10);        // `"ir0", ..., "ir9" and 3599 more`
#ifndef HORDE_QUESTIONS_NAME_HINTS_H_
#define HORDE_QUESTIONS_NAME_HINTS_H_

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

namespace horde {

// Up to three of `candidates` close to `name` (edit distance, common prefix),
// formatted as ` (did you mean "a" or "b"?)`, or "".
std::string did_you_mean(std::string_view name, std::span<const std::string> candidates);

// `"a", "b", "c"`, or the first `max_shown` and " and N more".
std::string name_list(std::span<const std::string> names, std::size_t max_shown = 12);

}  // namespace horde

#endif  // HORDE_QUESTIONS_NAME_HINTS_H_
