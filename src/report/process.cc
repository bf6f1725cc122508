#include "report/process.h"

#include <cstdlib>
#include <filesystem>

namespace horde {

std::string python_interpreter() {
  if (const char* p = std::getenv("HORDE_PYTHON"); p != nullptr && *p != '\0') return p;
  std::error_code ec;
  if (std::filesystem::exists("/usr/bin/python3", ec)) return "/usr/bin/python3";
  return "python3";
}

std::string sh_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace horde
