// Checkpoint files: the learning state of a horde (weights, traces, counters)
// saved as named, typed flat arrays and read back with full validation.
//
// A checkpoint is one file of named sections. Each section is a flat array of
// float64, float32, int64, uint32 or raw bytes, or a small string. The format
// (little-endian, CRC-32C checksums per section and for the whole file) is
// specified byte by byte in docs/checkpoint.md.
//
// Writing is atomic: the bytes go to DIR/NAME.tmp-<pid>, which is fsynced and
// renamed over DIR/NAME, and then DIR is fsynced. A crash leaves either the old
// checkpoint or the new one, never a mix. Reading checks everything (magic,
// version, sizes, every checksum) before it returns, and fills a new
// Checkpoint object: the caller swaps its state in only when reading succeeded,
// so a bad file is never half-loaded.
//
//   horde::CheckpointWriter writer;
//   writer.add_f64("w", weights);       // std::span<const double>
//   writer.add_u32("n_demons", counts);
//   writer.add_string("horde", horde_file_text);
//   if (horde::Status s = writer.write_atomically("run/ckpt.bin"); !s.ok()) { ... }
//
//   horde::Result<horde::Checkpoint> ckpt = horde::Checkpoint::read("run/ckpt.bin");
//   if (!ckpt.ok()) { ... ckpt.status().message() names the file and the fault }
//   horde::Result<std::span<const double>> w = ckpt.value().f64("w", n_features * n_demons);
//   if (!w.ok()) { ... }  // missing, another type, or another size
//   // Every section checked: copy into a fresh state, then swap it in.
#ifndef HORDE_STATE_CHECKPOINT_H_
#define HORDE_STATE_CHECKPOINT_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "horde/util/status.h"

namespace horde {

// The type of a section's elements. The values are the on-disk type codes.
enum class SectionType : std::uint8_t {
  kFloat64 = 1,  // IEEE 754 binary64, bit-exact (NaN payloads and -0.0 kept)
  kFloat32 = 2,  // IEEE 754 binary32, bit-exact
  kInt64 = 3,    // two's complement
  kUint32 = 4,
  kBytes = 5,   // uninterpreted bytes
  kString = 6,  // bytes meant as text (not validated as UTF-8); short
};

// The name of a type as messages and docs/checkpoint.md spell it ("float64").
std::string_view section_type_name(SectionType type);

// The format version this build writes; it reads versions 1 to this one.
inline constexpr std::uint32_t kCheckpointFormatVersion = 1;
// A section name is 1 to this many bytes of printable ASCII (0x20 to 0x7E).
inline constexpr std::size_t kMaxSectionNameBytes = 255;
// A string section holds at most this many bytes; use bytes for more.
inline constexpr std::size_t kMaxStringBytes = std::size_t{1} << 20;

// Collects the sections of one checkpoint and writes them to a file.
//
// The array sections are views: the writer does not copy the arrays, so a
// checkpoint of large weight matrices needs no second copy in memory. String
// sections are copied. A problem with a section (a bad or duplicate name, a
// string too long) is remembered, and write_atomically reports the first one;
// status() shows it earlier.
class CheckpointWriter {
 public:
  // Add a section of name `name` holding `values`. Sections are written in the
  // order they were added.
  // REQUIRES: the viewed array stays alive and unchanged until the last
  // write_atomically() call.
  void add_f64(std::string name, std::span<const double> values);
  void add_f32(std::string name, std::span<const float> values);
  void add_i64(std::string name, std::span<const std::int64_t> values);
  void add_u32(std::string name, std::span<const std::uint32_t> values);
  void add_bytes(std::string name, std::span<const std::byte> values);
  // Adds a string section; `value` is copied.
  void add_string(std::string name, std::string_view value);

  // A temporary array would be gone before the write: keep it in a variable.
  void add_f64(std::string, std::vector<double>&&) = delete;
  void add_f32(std::string, std::vector<float>&&) = delete;
  void add_i64(std::string, std::vector<std::int64_t>&&) = delete;
  void add_u32(std::string, std::vector<std::uint32_t>&&) = delete;
  void add_bytes(std::string, std::vector<std::byte>&&) = delete;

  // Ok, or the first problem found by an add_*() call.
  const Status& status() const { return status_; }
  // The number of sections added so far (those refused are not counted).
  std::size_t size() const { return sections_.size(); }

  // Writes the checkpoint to `path` atomically (see the file comment): after
  // Ok, `path` holds the new checkpoint and the temporary file is gone; after
  // an error, `path` is as it was (the old checkpoint, or nothing) and the
  // temporary file has been removed. The directory of `path` must exist.
  // Not safe against another thread writing the same path at the same time.
  [[nodiscard]] Status write_atomically(const std::string& path) const;

  // The bytes write_atomically() would write, exactly. For tests and tools.
  // REQUIRES: status().ok().
  std::string serialize() const;

 private:
  struct Section {
    std::string name;
    SectionType type;
    const void* data;          // the viewed array; unused for kString
    std::size_t count;         // number of elements (bytes for kString)
    std::string string_value;  // the copied value of a kString section
  };
  void add(std::string name, SectionType type, const void* data, std::size_t count);

  std::vector<Section> sections_;
  std::set<std::string, std::less<>> names_;
  Status status_;
};

// A checkpoint read from a file and fully validated: every section in memory.
class Checkpoint {
 public:
  // Reads and validates the checkpoint at `path`. The error names the file
  // and the fault, e.g. "ckpt.bin: section 'w' checksum mismatch: stored
  // 0x..., computed 0x...". Codes: NotFound when the file does not
  // exist; IOError when it cannot be read; InvalidArgument when it was written
  // by a newer format version; Corruption for a truncated or damaged file.
  [[nodiscard]] static Result<Checkpoint> read(const std::string& path);

  // The path the checkpoint was read from, as given to read().
  const std::string& path() const { return path_; }
  // The format version of the file.
  std::uint32_t version() const { return version_; }
  // The number of sections.
  std::size_t size() const { return sections_.size(); }
  // The section names, in file order.
  std::vector<std::string> names() const;
  // Whether there is a section of this name (of any type).
  bool has(std::string_view name) const;
  // The type of the section of this name, or nullopt when there is none.
  std::optional<SectionType> type(std::string_view name) const;

  // The values of section `name`: NotFound when there is no such section,
  // InvalidArgument when it has another type or, given `count`, another
  // number of elements. The span stays valid while this Checkpoint, or the
  // one it is moved into, lives.
  [[nodiscard]] Result<std::span<const double>> f64(std::string_view name) const;
  [[nodiscard]] Result<std::span<const double>> f64(std::string_view name, std::size_t count) const;
  [[nodiscard]] Result<std::span<const float>> f32(std::string_view name) const;
  [[nodiscard]] Result<std::span<const float>> f32(std::string_view name, std::size_t count) const;
  [[nodiscard]] Result<std::span<const std::int64_t>> i64(std::string_view name) const;
  [[nodiscard]] Result<std::span<const std::int64_t>> i64(std::string_view name,
                                                          std::size_t count) const;
  [[nodiscard]] Result<std::span<const std::uint32_t>> u32(std::string_view name) const;
  [[nodiscard]] Result<std::span<const std::uint32_t>> u32(std::string_view name,
                                                           std::size_t count) const;
  [[nodiscard]] Result<std::span<const std::byte>> bytes(std::string_view name) const;
  [[nodiscard]] Result<std::span<const std::byte>> bytes(std::string_view name,
                                                         std::size_t count) const;
  [[nodiscard]] Result<std::string_view> string(std::string_view name) const;

 private:
  friend class CheckpointReader;  // in checkpoint.cc: fills path_, version_ and sections_
  using Values = std::variant<std::vector<double>, std::vector<float>, std::vector<std::int64_t>,
                              std::vector<std::uint32_t>, std::vector<std::byte>, std::string>;
  struct Section {
    std::string name;
    SectionType type;
    Values values;
  };
  const Section* find(std::string_view name) const;
  // The section `name` of type `type`, with `count` elements when given.
  Result<const Section*> lookup(std::string_view name, SectionType type,
                                std::optional<std::size_t> count) const;
  template <typename T>
  Result<std::span<const T>> array(std::string_view name, SectionType type,
                                   std::optional<std::size_t> count) const;

  std::string path_;
  std::uint32_t version_ = 0;
  std::vector<Section> sections_;                          // in file order
  std::map<std::string, std::size_t, std::less<>> index_;  // name -> sections_ index
};

}  // namespace horde

#endif  // HORDE_STATE_CHECKPOINT_H_
