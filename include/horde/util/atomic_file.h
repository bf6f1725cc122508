// Files written so that a reader, or a crash, never sees half of one: the bytes
// go to PATH.tmp-<pid> in the same folder, which is flushed to disk (fsync)
// and renamed over PATH, and then the folder is flushed, so that the rename
// itself survives a crash. A crash leaves the old file or the new one, never a
// mix; a temporary left by a crash is named after its process.
//
//   horde::Result<horde::AtomicFile> f = horde::AtomicFile::create("run/ckpt");
//   if (!f.ok()) return f.status();
//   if (Status s = f.value().write(bytes.data(), bytes.size()); !s.ok()) return s;
//   return f.value().commit();
//
// Every error names PATH, the file that was meant to be written, and what went
// wrong (the temporary is then removed).
#ifndef HORDE_UTIL_ATOMIC_FILE_H_
#define HORDE_UTIL_ATOMIC_FILE_H_

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "horde/util/status.h"

namespace horde {

class AtomicFile {
 public:
  // Opens the temporary next to `path`. NotFound when the folder does not
  // exist; IOError when the temporary cannot be created.
  static Result<AtomicFile> create(std::string path);

  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&& other) noexcept;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  // Removes the temporary unless commit() succeeded.
  ~AtomicFile();

  const std::string& path() const { return path_; }
  const std::string& temporary() const { return temporary_; }

  // Appends bytes to the temporary.
  [[nodiscard]] Status write(const void* data, std::size_t size);
  [[nodiscard]] Status write(std::string_view text) { return write(text.data(), text.size()); }

  // Flushes the temporary to disk, renames it over path() and flushes the
  // folder. After an error the temporary is gone and path() is unchanged
  // (but for the folder's flush: the file is then written and renamed, and
  // the error says the rename may not survive a crash).
  [[nodiscard]] Status commit();

 private:
  AtomicFile(std::string path, std::string temporary, int fd);
  void discard();

  std::string path_;
  std::string temporary_;
  int fd_ = -1;
};

// Writes `contents` to `path` atomically (AtomicFile).
[[nodiscard]] Status write_file_atomically(const std::string& path, std::string_view contents);

// Removes the temporaries PATH.tmp-<pid> that processes no longer running
// left next to `path` (a kill -9 during a write leaves one each time); returns
// their file names. Only names of exactly that form are touched, never the
// temporary of a running process (kill(pid, 0) tells) nor this process's own.
// IOError when the folder cannot be listed.
Result<std::vector<std::string>> remove_stale_temporaries(const std::string& path);

}  // namespace horde

#endif  // HORDE_UTIL_ATOMIC_FILE_H_
