// One line of JSON, parsed within limits (docs/robustness.md, "Limits of the
// inputs"): every JSON input of horde (the transition log, the log sidecars,
// the live protocol) goes through parse_json_line, so that no input can nest
// deep enough to exhaust the stack, hide text behind a NUL byte, or carry an
// integer that a double would silently round.
//
//   nlohmann::json j;
//   std::string field;
//   horde::Status s = horde::parse_json_line(text, horde::kTransitionLogLimits, &j, &field);
//   if (!s.ok()) { ... "log.jsonl:3: field \"r\": " + s.message() ... }
#ifndef HORDE_STREAMS_JSON_LINE_H_
#define HORDE_STREAMS_JSON_LINE_H_

#include <cstddef>
#include <iosfwd>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>

#include "horde/util/status.h"

namespace horde {

struct JsonLineLimits {
  std::size_t max_bytes = std::size_t{16} << 20;  // the longest line accepted
  std::size_t max_depth = 64;                     // arrays and objects inside one another
  // Refuse integer literals beyond 2^53 in magnitude (the largest a double
  // holds exactly). Off only where every integer is read as a 64-bit integer.
  bool exact_integers = true;
};

// A transition log's line (docs/transition-log.md).
inline constexpr JsonLineLimits kTransitionLogLimits{};
// A sidecar, read whole (docs/sensorimotor-log.md): its seed is a 64-bit integer.
inline constexpr JsonLineLimits kSidecarLimits{
    .max_bytes = std::size_t{16} << 20, .max_depth = 64, .exact_integers = false};
// A line of the live protocol (docs/live-robot.md).
inline constexpr JsonLineLimits kLiveLineLimits{.max_bytes = std::size_t{1} << 20};

// 2^53: every integer up to it in magnitude is exactly a double.
inline constexpr double kMaxExactInteger = 9007199254740992.0;

// Parses `text` as one JSON value. A line is refused, before it is parsed,
// when it is longer than limits.max_bytes, nests deeper than
// limits.max_depth, holds a control byte (below 0x20, other than tab and
// carriage return; a NUL would end nlohmann's input early), or an integer
// literal a double cannot hold. Then it must be valid JSON. The message of
// an InvalidArgument names the column (1-based byte) and quotes at most
// about 200 bytes; it has no file or line, which the caller prefixes.
// `field`, when given, gets the top-level key whose value holds the problem
// ("" when none); when null, the message itself starts with
// `field "KEY": `.
Status parse_json_line(std::string_view text, const JsonLineLimits& limits, nlohmann::json* out,
                       std::string* field = nullptr);

// `text` as a JSON string, cut to at most `max` bytes and followed by
// "... (N more bytes)" when longer: for quoting input in messages.
std::string quote_excerpt(std::string_view text, std::size_t max = 200);
// A JSON value's text, cut the same way.
std::string dump_excerpt(const nlohmann::json& value, std::size_t max = 200);

// Reads one '\n'-terminated line of `in` into `line` (less the '\n'),
// holding at most max_bytes of it: a longer line is consumed to its end,
// `line` gets its first max_bytes, and `length` its whole length.
enum class LineRead { kLine, kTooLong, kEnd, kError };
LineRead read_bounded_line(std::istream& in, std::size_t max_bytes, std::string* line,
                           std::size_t* length);

}  // namespace horde

#endif  // HORDE_STREAMS_JSON_LINE_H_
