// Running the Python that draws reports: which interpreter, and quoting its
// arguments for the shell.
#ifndef HORDE_SRC_REPORT_PROCESS_H_
#define HORDE_SRC_REPORT_PROCESS_H_

#include <string>

namespace horde {

// $HORDE_PYTHON when set, else Debian's /usr/bin/python3 (the python3 on
// PATH may be a pyenv build without numpy or matplotlib), else "python3".
std::string python_interpreter();

// `s` quoted for POSIX sh.
std::string sh_quote(const std::string& s);

}  // namespace horde

#endif  // HORDE_SRC_REPORT_PROCESS_H_
