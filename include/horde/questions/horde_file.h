// Loading a horde file (TOML, docs/horde-file.md) into a HordeSpec.
//
// The loader parses the TOML with toml++, the expressions with muParser,
// expands the demon generators, resolves every name to an index and checks
// everything the engine relies on. Every error is one message that starts with
// "file:line:column: " (the position of the offending value or key) and says
// what was expected:
//
//   nexting.toml:14:12: demon "ir_5": gamma: unknown signal or demon "ir5" (did you mean
//       "ir_5"?); signals are: ...
//   nexting.toml:3:1: dependency cycle: demon "a" -> "b" -> "a" (...)
//
//   horde::Result<horde::HordeSpec> spec = horde::load_horde_file("run.toml");
#ifndef HORDE_QUESTIONS_HORDE_FILE_H_
#define HORDE_QUESTIONS_HORDE_FILE_H_

#include <string>
#include <string_view>

#include "horde/questions/horde_spec.h"
#include "horde/util/status.h"

namespace horde {

// Reads and loads the file at `path`. IOError when it cannot be read;
// InvalidArgument, with the position, for anything wrong inside.
Result<HordeSpec> load_horde_file(const std::string& path);

// Loads a horde file's text; `file` names it in messages and in spec.file.
Result<HordeSpec> parse_horde_file(std::string_view text, const std::string& file);

}  // namespace horde

#endif  // HORDE_QUESTIONS_HORDE_FILE_H_
