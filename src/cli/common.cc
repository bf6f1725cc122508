#include "cli/common.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>

namespace horde::cli {

void print_error(std::string_view command, std::string_view message) {
  if (command.empty())
    std::cerr << "horde: " << message << "\n";
  else
    std::cerr << "horde " << command << ": " << message << "\n";
}

int exit_code_for(const Status& status) {
  return status.code() == Status::Code::kDiverged ? kExitDiverged : kExitUsage;
}

Result<std::unique_ptr<Input>> Input::open(const std::string& path) {
  std::unique_ptr<Input> in(new Input());
  if (path == "-") {
    in->stream_ = &std::cin;
    in->name_ = "stdin";
    return in;
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    return Status::IOError(fmt::format("cannot read '{}': it is a directory", path));
  errno = 0;
  in->file_.open(path, std::ios::in | std::ios::binary);
  if (!in->file_.is_open()) {
    const int e = errno;
    return Status::IOError(
        fmt::format("cannot open '{}': {}", path, e != 0 ? std::strerror(e) : "unknown error"));
  }
  in->stream_ = &in->file_;
  in->name_ = path;
  return in;
}

}  // namespace horde::cli
