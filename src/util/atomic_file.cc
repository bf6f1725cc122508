#include "horde/util/atomic_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <system_error>
#include <utility>

namespace horde {
namespace {

std::string errno_text(int err) { return std::error_code(err, std::generic_category()).message(); }

std::string folder_of(const std::string& path) {
  std::string dir = std::filesystem::path(path).parent_path().string();
  return dir.empty() ? "." : dir;
}

}  // namespace

AtomicFile::AtomicFile(std::string path, std::string temporary, int fd)
    : path_(std::move(path)), temporary_(std::move(temporary)), fd_(fd) {}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
    : path_(std::move(other.path_)), temporary_(std::move(other.temporary_)), fd_(other.fd_) {
  other.fd_ = -1;
  other.temporary_.clear();
}

AtomicFile& AtomicFile::operator=(AtomicFile&& other) noexcept {
  if (this != &other) {
    discard();
    path_ = std::move(other.path_);
    temporary_ = std::move(other.temporary_);
    fd_ = other.fd_;
    other.fd_ = -1;
    other.temporary_.clear();
  }
  return *this;
}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::discard() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!temporary_.empty()) ::unlink(temporary_.c_str());
  temporary_.clear();
}

Result<AtomicFile> AtomicFile::create(std::string path) {
  std::string temporary = fmt::format("{}.tmp-{}", path, ::getpid());
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    const std::string dir = folder_of(path);
    std::string hint;
    if (err == ENOENT) hint = fmt::format(" (directory '{}' does not exist)", dir);
    if (err == ENOTDIR) hint = fmt::format(" ('{}' is not a directory)", dir);
    std::string m = fmt::format("{}: cannot create temporary file '{}': {}{}", path, temporary,
                                errno_text(err), hint);
    if (err == ENOENT) return Status::NotFound(std::move(m));
    return Status::IOError(std::move(m));
  }
  return AtomicFile(std::move(path), std::move(temporary), fd);
}

Status AtomicFile::write(const void* data, std::size_t size) {
  if (fd_ < 0) return Status::IOError(fmt::format("{}: written after it was finished", path_));
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd_, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      const std::string tmp = temporary_;
      discard();
      return Status::IOError(fmt::format("{}: cannot write '{}': {}", path_, tmp, errno_text(err)));
    }
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return Status::Ok();
}

Status AtomicFile::commit() {
  if (fd_ < 0) return Status::IOError(fmt::format("{}: written after it was finished", path_));
  const std::string tmp = temporary_;
  if (::fsync(fd_) != 0) {
    const int err = errno;
    discard();
    return Status::IOError(fmt::format("{}: cannot fsync '{}': {}", path_, tmp, errno_text(err)));
  }
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int err = errno;
    discard();
    return Status::IOError(fmt::format("{}: cannot close '{}': {}", path_, tmp, errno_text(err)));
  }
  if (::rename(tmp.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    discard();
    return Status::IOError(
        fmt::format("{}: cannot rename '{}' over it: {}", path_, tmp, errno_text(err)));
  }
  temporary_.clear();  // renamed: nothing left to remove
  const std::string dir = folder_of(path_);
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0 || ::fsync(dir_fd) != 0) {
    const int err = errno;
    if (dir_fd >= 0) ::close(dir_fd);
    return Status::IOError(fmt::format(
        "{}: written and renamed, but cannot fsync directory '{}' (the rename may not survive a "
        "crash): {}",
        path_, dir, errno_text(err)));
  }
  ::close(dir_fd);
  return Status::Ok();
}

Status write_file_atomically(const std::string& path, std::string_view contents) {
  Result<AtomicFile> f = AtomicFile::create(path);
  if (!f.ok()) return f.status();
  if (Status s = f.value().write(contents); !s.ok()) return s;
  return f.value().commit();
}

Result<std::vector<std::string>> remove_stale_temporaries(const std::string& path) {
  const std::filesystem::path p(path);
  const std::string prefix = p.filename().string() + ".tmp-";
  const std::string dir = folder_of(path);
  std::vector<std::string> removed;
  std::error_code ec;
  std::filesystem::directory_iterator it(dir, ec), end;
  if (ec)
    return Status::IOError(fmt::format("{}: cannot list folder '{}': {}", path, dir, ec.message()));
  for (; it != end; it.increment(ec)) {
    if (ec) break;
    const std::string name = it->path().filename().string();
    if (!name.starts_with(prefix)) continue;
    const std::string digits = name.substr(prefix.size());
    // A pid_t has at most 10 digits; anything else is not ours to remove.
    if (digits.empty() || digits.size() > 10 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    const long long pid = std::stoll(digits);
    if (pid <= 0 || pid > INT32_MAX || pid == ::getpid()) continue;
    // ESRCH: no such process. EPERM means it runs under another user.
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    if (!it->is_regular_file(ec)) continue;
    if (::unlink(it->path().c_str()) == 0) removed.push_back(name);
  }
  std::sort(removed.begin(), removed.end());
  return removed;
}

}  // namespace horde
