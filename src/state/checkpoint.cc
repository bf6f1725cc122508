// Checkpoint files; the byte layout is specified in docs/checkpoint.md.
#include "horde/state/checkpoint.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <limits>
#include <system_error>
#include <utility>

#include "horde/util/atomic_file.h"

namespace horde {
namespace {

// ---- the layout (docs/checkpoint.md) ------------------------------------------

constexpr std::array<unsigned char, 8> kMagic = {0x89, 'H', 'C', 'K', 'P', 'T', '\r', '\n'};
constexpr std::size_t kHeaderBytes = 32;         // magic .. header_crc
constexpr std::size_t kSectionHeaderBytes = 16;  // name_length, type, reserved, count
constexpr std::size_t kSectionTrailerBytes = 8;  // section_crc, reserved
constexpr std::size_t kFileTrailerBytes = 4;     // file_crc

constexpr std::uint64_t PadTo8(std::uint64_t n) { return (n + 7) & ~std::uint64_t{7}; }

// The size in bytes of one element of a section of this type.
constexpr std::size_t ElementBytes(SectionType type) {
  switch (type) {
    case SectionType::kFloat64:
    case SectionType::kInt64:
      return 8;
    case SectionType::kFloat32:
    case SectionType::kUint32:
      return 4;
    case SectionType::kBytes:
    case SectionType::kString:
      return 1;
  }
  return 0;
}

bool KnownType(std::uint8_t code) { return code >= 1 && code <= 6; }

// ---- CRC-32C ------------------------------------------------------------------
//
// CRC-32C (Castagnoli): reflected polynomial 0x82F63B78, initial value and final
// xor 0xFFFFFFFF (RFC 3720, section 12.1; the iSCSI and LevelDB checksum). The
// check value of the nine bytes "123456789" is 0xE3069283. Computed eight
// bytes at a time with the "slicing-by-8" tables (Kounavis and Berry, 2008).

using CrcTables = std::array<std::array<std::uint32_t, 256>, 8>;

constexpr CrcTables MakeCrcTables() {
  CrcTables t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    t[0][i] = c;
  }
  for (std::size_t s = 1; s < 8; ++s) {
    for (std::size_t i = 0; i < 256; ++i) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFF];
  }
  return t;
}

constexpr CrcTables kCrcTables = MakeCrcTables();

std::uint32_t Load32(const unsigned char* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 |
         std::uint32_t{p[3]} << 24;
}

// The CRC-32C of the bytes whose CRC-32C is `crc`, followed by p[0, n).
// Crc32cExtend(0, p, n) is the CRC-32C of p[0, n).
std::uint32_t Crc32cExtend(std::uint32_t crc, const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  const CrcTables& t = kCrcTables;
  std::uint32_t c = ~crc;
  for (; n >= 8; n -= 8, p += 8) {
    const std::uint32_t lo = Load32(p) ^ c;
    const std::uint32_t hi = Load32(p + 4);
    c = t[7][lo & 0xFF] ^ t[6][(lo >> 8) & 0xFF] ^ t[5][(lo >> 16) & 0xFF] ^ t[4][lo >> 24] ^
        t[3][hi & 0xFF] ^ t[2][(hi >> 8) & 0xFF] ^ t[1][(hi >> 16) & 0xFF] ^ t[0][hi >> 24];
  }
  for (; n > 0; --n, ++p) c = t[0][(c ^ *p) & 0xFF] ^ (c >> 8);
  return ~c;
}

// ---- little-endian encoding ---------------------------------------------------

void Put32(std::string* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void Put64(std::string* out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
std::uint64_t Load64(const unsigned char* p) {
  return std::uint64_t{Load32(p)} | std::uint64_t{Load32(p + 4)} << 32;
}

constexpr bool kLittleEndian = std::endian::native == std::endian::little;
static_assert(kLittleEndian || std::endian::native == std::endian::big,
              "checkpoints need a little- or big-endian host");
static_assert(std::numeric_limits<double>::is_iec559 && std::numeric_limits<float>::is_iec559,
              "checkpoints store IEEE 754 floats");

// Reverses the bytes of each `width`-byte element of p[0, count * width).
void SwapElements(unsigned char* p, std::size_t count, std::size_t width) {
  if (width == 1) return;
  for (std::size_t i = 0; i < count; ++i) std::reverse(p + i * width, p + (i + 1) * width);
}

// ---- messages -------------------------------------------------------------------

std::string ErrnoText(int err) { return std::error_code(err, std::generic_category()).message(); }

std::string Hex32(std::uint32_t v) { return fmt::format("0x{:08x}", v); }

// A name from a file, quoted, with bytes outside printable ASCII as \xNN.
std::string Quoted(std::string_view name) {
  std::string out = "'";
  for (char ch : name) {
    const auto u = static_cast<unsigned char>(ch);
    if (u >= 0x20 && u <= 0x7E && ch != '\\' && ch != '\'') {
      out.push_back(ch);
    } else {
      out += fmt::format("\\x{:02x}", u);
    }
  }
  out.push_back('\'');
  return out;
}

bool ValidName(std::string_view name) {
  if (name.empty() || name.size() > kMaxSectionNameBytes) return false;
  return std::all_of(name.begin(), name.end(), [](char ch) {
    const auto u = static_cast<unsigned char>(ch);
    return u >= 0x20 && u <= 0x7E;
  });
}

// ---- writing --------------------------------------------------------------------

// Where the encoder puts the file's bytes: a string, or a file descriptor
// behind a buffer. Keeps the running CRC-32C of the file and of the section.
class Output {
 public:
  explicit Output(std::string* target) : target_(target) {}
  explicit Output(AtomicFile* file) : file_(file) { buffer_.reserve(kBufferBytes); }

  // Appends p[0, n) and extends both CRCs over it.
  Status append(const void* p, std::size_t n) {
    file_crc_ = Crc32cExtend(file_crc_, p, n);
    section_crc_ = Crc32cExtend(section_crc_, p, n);
    return raw(p, n);
  }
  Status append(const std::string& s) { return append(s.data(), s.size()); }
  Status zeros(std::size_t n) {
    static constexpr std::array<unsigned char, 8> kZeros{};
    assert(n <= kZeros.size());
    return append(kZeros.data(), n);
  }
  // Appends without touching the CRCs (a stored CRC is not part of itself).
  Status raw(const void* p, std::size_t n) {
    if (target_ != nullptr) {
      target_->append(static_cast<const char*>(p), n);
      return Status::Ok();
    }
    if (buffer_.size() + n > kBufferBytes) {
      if (Status s = flush(); !s.ok()) return s;
    }
    if (n >= kBufferBytes) return write_fd(p, n);
    buffer_.append(static_cast<const char*>(p), n);
    return Status::Ok();
  }
  Status flush() {
    if (target_ != nullptr || buffer_.empty()) return Status::Ok();
    Status s = write_fd(buffer_.data(), buffer_.size());
    buffer_.clear();
    return s;
  }

  void start_section() { section_crc_ = 0; }
  std::uint32_t section_crc() const { return section_crc_; }
  std::uint32_t file_crc() const { return file_crc_; }

 private:
  static constexpr std::size_t kBufferBytes = std::size_t{1} << 20;

  Status write_fd(const void* data, std::size_t n) { return file_->write(data, n); }

  std::string* target_ = nullptr;
  AtomicFile* file_ = nullptr;
  std::string buffer_;
  std::uint32_t file_crc_ = 0;
  std::uint32_t section_crc_ = 0;
};

// Closes fd on every path out of a scope.
class FdCloser {
 public:
  explicit FdCloser(int fd) : fd_(fd) {}
  FdCloser(const FdCloser&) = delete;
  FdCloser& operator=(const FdCloser&) = delete;
  ~FdCloser() {
    if (fd_ >= 0) ::close(fd_);
  }

 private:
  int fd_;
};

// Appends count elements of `width` bytes at `data` in little-endian order.
Status AppendElements(Output* out, const void* data, std::size_t count, std::size_t width) {
  if constexpr (kLittleEndian) {
    return out->append(data, count * width);
  } else {
    constexpr std::size_t kChunk = 8192;
    std::array<unsigned char, kChunk * 8> scratch;
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t done = 0; done < count;) {
      const std::size_t n = std::min(kChunk, count - done);
      std::memcpy(scratch.data(), p + done * width, n * width);
      SwapElements(scratch.data(), n, width);
      if (Status s = out->append(scratch.data(), n * width); !s.ok()) return s;
      done += n;
    }
    return Status::Ok();
  }
}

}  // namespace

std::string_view section_type_name(SectionType type) {
  switch (type) {
    case SectionType::kFloat64:
      return "float64";
    case SectionType::kFloat32:
      return "float32";
    case SectionType::kInt64:
      return "int64";
    case SectionType::kUint32:
      return "uint32";
    case SectionType::kBytes:
      return "bytes";
    case SectionType::kString:
      return "string";
  }
  return "unknown";
}

// ---- CheckpointWriter -------------------------------------------------------------

void CheckpointWriter::add(std::string name, SectionType type, const void* data,
                           std::size_t count) {
  if (!status_.ok()) return;
  if (!ValidName(name)) {
    status_ = Status::InvalidArgument(fmt::format(
        "checkpoint section name {} is invalid: a name is 1 to {} bytes of printable ASCII",
        Quoted(name), kMaxSectionNameBytes));
    return;
  }
  if (names_.count(name) != 0) {
    status_ =
        Status::InvalidArgument(fmt::format("duplicate checkpoint section name {}", Quoted(name)));
    return;
  }
  names_.insert(name);
  sections_.push_back(Section{std::move(name), type, data, count, {}});
}

void CheckpointWriter::add_f64(std::string name, std::span<const double> values) {
  add(std::move(name), SectionType::kFloat64, values.data(), values.size());
}
void CheckpointWriter::add_f32(std::string name, std::span<const float> values) {
  add(std::move(name), SectionType::kFloat32, values.data(), values.size());
}
void CheckpointWriter::add_i64(std::string name, std::span<const std::int64_t> values) {
  add(std::move(name), SectionType::kInt64, values.data(), values.size());
}
void CheckpointWriter::add_u32(std::string name, std::span<const std::uint32_t> values) {
  add(std::move(name), SectionType::kUint32, values.data(), values.size());
}
void CheckpointWriter::add_bytes(std::string name, std::span<const std::byte> values) {
  add(std::move(name), SectionType::kBytes, values.data(), values.size());
}
void CheckpointWriter::add_string(std::string name, std::string_view value) {
  if (status_.ok() && value.size() > kMaxStringBytes) {
    status_ = Status::InvalidArgument(
        fmt::format("checkpoint string section {} has {} bytes; the most is {} (use bytes)",
                    Quoted(name), value.size(), kMaxStringBytes));
    return;
  }
  const std::size_t before = sections_.size();
  add(std::move(name), SectionType::kString, nullptr, value.size());
  // The copy lives in the Section; Encode() takes the bytes from there.
  if (sections_.size() > before) sections_.back().string_value = std::string(value);
}

namespace {

// Writes the whole file described by `sections` to `out`.
template <typename Sections>
Status Encode(const Sections& sections, Output* out) {
  std::uint64_t file_size = kHeaderBytes + kFileTrailerBytes;
  for (const auto& s : sections) {
    file_size += kSectionHeaderBytes + PadTo8(s.name.size()) +
                 PadTo8(std::uint64_t{s.count} * ElementBytes(s.type)) + kSectionTrailerBytes;
  }
  std::string header(kMagic.begin(), kMagic.end());
  Put32(&header, kCheckpointFormatVersion);
  Put32(&header, static_cast<std::uint32_t>(sections.size()));
  Put64(&header, file_size);
  Put32(&header, 0);  // reserved
  Put32(&header, Crc32cExtend(0, header.data(), header.size()));
  if (Status st = out->append(header); !st.ok()) return st;

  for (const auto& s : sections) {
    out->start_section();
    std::string head;
    Put32(&head, static_cast<std::uint32_t>(s.name.size()));
    head.push_back(static_cast<char>(s.type));
    head.append(3, '\0');
    Put64(&head, s.count);
    head += s.name;
    head.append(PadTo8(s.name.size()) - s.name.size(), '\0');
    if (Status st = out->append(head); !st.ok()) return st;
    const std::size_t width = ElementBytes(s.type);
    const void* data = s.type == SectionType::kString ? s.string_value.data() : s.data;
    if (s.count > 0) {
      if (Status st = AppendElements(out, data, s.count, width); !st.ok()) return st;
    }
    const std::uint64_t payload = std::uint64_t{s.count} * width;
    if (Status st = out->zeros(PadTo8(payload) - payload); !st.ok()) return st;
    std::string tail;
    Put32(&tail, out->section_crc());
    if (Status st = out->append(tail); !st.ok()) return st;
    if (Status st = out->zeros(4); !st.ok()) return st;
  }
  std::string trailer;
  Put32(&trailer, out->file_crc());
  if (Status st = out->raw(trailer.data(), trailer.size()); !st.ok()) return st;
  return out->flush();
}

}  // namespace

std::string CheckpointWriter::serialize() const {
  assert(status_.ok());
  std::string bytes;
  Output out(&bytes);
  Status s = Encode(sections_, &out);
  assert(s.ok());
  (void)s;
  return bytes;
}

Status CheckpointWriter::write_atomically(const std::string& path) const {
  if (!status_.ok()) {
    return Status::InvalidArgument(fmt::format("{}: not written: {}", path, status_.message()));
  }
  if (sections_.size() > std::numeric_limits<std::uint32_t>::max()) {
    return Status::InvalidArgument(fmt::format("{}: too many sections", path));
  }
  Result<AtomicFile> file = AtomicFile::create(path);
  if (!file.ok()) return file.status();
  Output out(&file.value());
  if (Status s = Encode(sections_, &out); !s.ok()) return s;
  return file.value().commit();
}

// ---- reading ----------------------------------------------------------------------

// Reads one file front to back, keeping the running CRC-32C of the file.
class CheckpointReader {
 public:
  CheckpointReader(std::string path, int fd, std::uint64_t size)
      : path_(std::move(path)), fd_(fd), size_(size) {}

  Result<Checkpoint> read();

 private:
  Status corrupt(std::string what) const {
    return Status::Corruption(fmt::format("{}: {}", path_, what));
  }
  // Reads exactly n bytes into dst and extends the file CRC (and the section
  // CRC) over them.
  Status fill(void* dst, std::size_t n);
  Status read_section(std::size_t index, Checkpoint* ckpt);

  std::string path_;
  int fd_;
  std::uint64_t size_;     // bytes in the file
  std::uint64_t pos_ = 0;  // bytes read so far
  std::uint32_t file_crc_ = 0;
  std::uint32_t section_crc_ = 0;
};

Status CheckpointReader::fill(void* dst, std::size_t n) {
  auto* p = static_cast<char*>(dst);
  std::size_t left = n;
  while (left > 0) {
    const ssize_t r = ::read(fd_, p, left);
    if (r < 0) {
      if (errno == EINTR) continue;
      return Status::IOError(
          fmt::format("{}: read failed at offset {}: {}", path_, pos_, ErrnoText(errno)));
    }
    if (r == 0) {
      return corrupt(fmt::format("unexpected end of file at offset {} (did it shrink?)", pos_));
    }
    p += r;
    left -= static_cast<std::size_t>(r);
    pos_ += static_cast<std::uint64_t>(r);
  }
  file_crc_ = Crc32cExtend(file_crc_, dst, n);
  section_crc_ = Crc32cExtend(section_crc_, dst, n);
  return Status::Ok();
}

Result<Checkpoint> CheckpointReader::read() {
  Checkpoint ckpt;
  ckpt.path_ = path_;

  // The header. Its fields are checked in the order that gives the most
  // useful message: a file that is not a checkpoint at all, one of a newer
  // version (whose header may differ), then one that is damaged.
  std::array<unsigned char, kHeaderBytes> h{};
  const std::size_t have = static_cast<std::size_t>(std::min<std::uint64_t>(size_, kHeaderBytes));
  if (Status s = fill(h.data(), have); !s.ok()) return s;
  const std::size_t magic_have = std::min(have, kMagic.size());
  if (!std::equal(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(magic_have), kMagic.begin())) {
    return corrupt("not a horde checkpoint (bad magic bytes)");
  }
  if (have >= 12) {
    const std::uint32_t version = Load32(&h[8]);
    if (version > kCheckpointFormatVersion) {
      return Status::InvalidArgument(fmt::format(
          "{}: checkpoint format version {} is newer than this build of horde reads (up to "
          "version {}); read it with a newer horde",
          path_, version, kCheckpointFormatVersion));
    }
    if (version == 0) return corrupt("bad checkpoint format version 0");
    ckpt.version_ = version;
  }
  if (have < kHeaderBytes) {
    return corrupt(fmt::format("truncated: the file has {} bytes, fewer than the {}-byte header",
                               size_, kHeaderBytes));
  }
  const std::uint32_t header_stored = Load32(&h[28]);
  const std::uint32_t header_computed = Crc32cExtend(0, h.data(), 28);
  if (header_stored != header_computed) {
    return corrupt(fmt::format("header checksum mismatch: stored {}, computed {}",
                               Hex32(header_stored), Hex32(header_computed)));
  }
  const std::uint32_t n_sections = Load32(&h[12]);
  const std::uint64_t file_size = Load64(&h[16]);
  if (Load32(&h[24]) != 0) return corrupt("reserved header bytes 24-27 are not zero");
  if (file_size < size_) {
    return corrupt(
        fmt::format("{} bytes follow the end of the checkpoint: the header says {} "
                    "bytes, the file has {}",
                    size_ - file_size, file_size, size_));
  }
  if (file_size > size_) {
    return corrupt(
        fmt::format("truncated: the header says {} bytes, the file has {}", file_size, size_));
  }
  if (file_size < kHeaderBytes + kFileTrailerBytes) {
    return corrupt(fmt::format("the header's file size {} is too small", file_size));
  }

  ckpt.sections_.reserve(std::min<std::uint64_t>(n_sections, size_ / 32));
  for (std::size_t i = 0; i < n_sections; ++i) {
    if (Status s = read_section(i, &ckpt); !s.ok()) return s;
  }
  if (pos_ != size_ - kFileTrailerBytes) {
    return corrupt(fmt::format("the {} sections end at offset {}, but the trailer is at {}",
                               n_sections, pos_, size_ - kFileTrailerBytes));
  }
  const std::uint32_t file_computed = file_crc_;
  std::array<unsigned char, kFileTrailerBytes> t{};
  if (Status s = fill(t.data(), t.size()); !s.ok()) return s;
  const std::uint32_t file_stored = Load32(t.data());
  if (file_stored != file_computed) {
    return corrupt(fmt::format("file checksum mismatch: stored {}, computed {}", Hex32(file_stored),
                               Hex32(file_computed)));
  }
  return ckpt;
}

Status CheckpointReader::read_section(std::size_t index, Checkpoint* ckpt) {
  const std::uint64_t start = pos_;
  const std::uint64_t room = size_ - kFileTrailerBytes - pos_;  // bytes before the trailer
  const std::string where = fmt::format("section #{} (at offset {})", index + 1, start);
  if (room < kSectionHeaderBytes + 8 + kSectionTrailerBytes) {
    return corrupt(fmt::format("{}: only {} bytes are left before the trailer", where, room));
  }
  section_crc_ = 0;
  std::array<unsigned char, kSectionHeaderBytes> h{};
  if (Status s = fill(h.data(), h.size()); !s.ok()) return s;
  const std::uint32_t name_length = Load32(&h[0]);
  const std::uint8_t type_code = h[4];
  const std::uint64_t count = Load64(&h[8]);
  if (name_length == 0 || name_length > kMaxSectionNameBytes) {
    return corrupt(fmt::format("{}: bad name length {}", where, name_length));
  }
  if (!KnownType(type_code)) {
    return corrupt(fmt::format("{}: unknown type code {}", where, type_code));
  }
  const auto type = static_cast<SectionType>(type_code);
  const std::size_t width = ElementBytes(type);
  // Sizes are checked against the bytes left before anything is allocated.
  const std::uint64_t fixed = kSectionHeaderBytes + PadTo8(name_length) + kSectionTrailerBytes;
  if (fixed > room || count > (room - fixed) / width || PadTo8(count * width) > room - fixed) {
    return corrupt(fmt::format("{}: {} {} elements do not fit in the {} bytes left", where, count,
                               section_type_name(type), room));
  }
  const std::uint64_t payload = count * width;

  std::string name(name_length, '\0');
  if (Status s = fill(name.data(), name.size()); !s.ok()) return s;
  std::array<unsigned char, 8> pad{};
  if (Status s = fill(pad.data(), PadTo8(name_length) - name_length); !s.ok()) return s;

  Checkpoint::Values values;
  void* dst = nullptr;
  switch (type) {
    case SectionType::kFloat64:
      dst = values.emplace<std::vector<double>>(count).data();
      break;
    case SectionType::kFloat32:
      dst = values.emplace<std::vector<float>>(count).data();
      break;
    case SectionType::kInt64:
      dst = values.emplace<std::vector<std::int64_t>>(count).data();
      break;
    case SectionType::kUint32:
      dst = values.emplace<std::vector<std::uint32_t>>(count).data();
      break;
    case SectionType::kBytes:
      dst = values.emplace<std::vector<std::byte>>(count).data();
      break;
    case SectionType::kString:
      dst = values.emplace<std::string>(count, '\0').data();
      break;
  }
  if (payload > 0) {
    if (Status s = fill(dst, payload); !s.ok()) return s;
  }
  std::array<unsigned char, 8> payload_pad{};
  if (Status s = fill(payload_pad.data(), PadTo8(payload) - payload); !s.ok()) return s;
  const std::uint32_t computed = section_crc_;
  std::array<unsigned char, kSectionTrailerBytes> t{};
  if (Status s = fill(t.data(), t.size()); !s.ok()) return s;
  const std::uint32_t stored = Load32(t.data());

  const std::string named = fmt::format("section {}", Quoted(name));
  if (stored != computed) {
    return corrupt(fmt::format("{} checksum mismatch: stored {}, computed {}", named, Hex32(stored),
                               Hex32(computed)));
  }
  // The checksum matched: what is wrong now was written so.
  if (h[5] != 0 || h[6] != 0 || h[7] != 0 || Load32(&t[4]) != 0 ||
      std::any_of(pad.begin(), pad.end(), [](unsigned char b) { return b != 0; }) ||
      std::any_of(payload_pad.begin(), payload_pad.end(), [](unsigned char b) { return b != 0; })) {
    return corrupt(fmt::format("{}: reserved or padding bytes are not zero", named));
  }
  if (!ValidName(name)) {
    return corrupt(fmt::format("{}: the name is not printable ASCII", named));
  }
  if (type == SectionType::kString && count > kMaxStringBytes) {
    return corrupt(fmt::format("{}: a string of {} bytes is longer than the {} allowed", named,
                               count, kMaxStringBytes));
  }
  if (ckpt->index_.count(name) != 0) {
    return corrupt(fmt::format("duplicate section name {}", Quoted(name)));
  }
  if constexpr (!kLittleEndian) SwapElements(static_cast<unsigned char*>(dst), count, width);

  ckpt->index_.emplace(name, ckpt->sections_.size());
  ckpt->sections_.push_back(Checkpoint::Section{std::move(name), type, std::move(values)});
  return Status::Ok();
}

Result<Checkpoint> Checkpoint::read(const std::string& path) {
  // O_NONBLOCK: opening a FIFO (or a device) named like the checkpoint must
  // not wait for a writer; fstat below then refuses it. Reads of a regular
  // file ignore the flag.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    const int err = errno;
    std::string m = fmt::format("{}: cannot open checkpoint: {}", path, ErrnoText(err));
    if (err == ENOENT) return Status::NotFound(std::move(m));
    return Status::IOError(std::move(m));
  }
  FdCloser closer(fd);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    return Status::IOError(fmt::format("{}: cannot stat: {}", path, ErrnoText(errno)));
  }
  if (!S_ISREG(st.st_mode)) {
    return Status::IOError(fmt::format("{}: not a regular file", path));
  }
  CheckpointReader reader(path, fd, static_cast<std::uint64_t>(st.st_size));
  return reader.read();
}

// ---- Checkpoint accessors -----------------------------------------------------------

std::vector<std::string> Checkpoint::names() const {
  std::vector<std::string> out;
  out.reserve(sections_.size());
  for (const Section& s : sections_) out.push_back(s.name);
  return out;
}

const Checkpoint::Section* Checkpoint::find(std::string_view name) const {
  auto it = index_.find(name);
  return it == index_.end() ? nullptr : &sections_[it->second];
}

bool Checkpoint::has(std::string_view name) const { return find(name) != nullptr; }

std::optional<SectionType> Checkpoint::type(std::string_view name) const {
  const Section* s = find(name);
  if (s == nullptr) return std::nullopt;
  return s->type;
}

Result<const Checkpoint::Section*> Checkpoint::lookup(std::string_view name, SectionType type,
                                                      std::optional<std::size_t> count) const {
  const Section* s = find(name);
  if (s == nullptr) {
    return Status::NotFound(fmt::format("{}: no section {}", path_, Quoted(name)));
  }
  if (s->type != type) {
    return Status::InvalidArgument(fmt::format("{}: section {} is {}, not {}", path_, Quoted(name),
                                               section_type_name(s->type),
                                               section_type_name(type)));
  }
  const std::size_t n = std::visit([](const auto& v) { return v.size(); }, s->values);
  if (count && n != *count) {
    return Status::InvalidArgument(fmt::format("{}: section {} has {} {} elements, expected {}",
                                               path_, Quoted(name), n, section_type_name(type),
                                               *count));
  }
  return s;
}

template <typename T>
Result<std::span<const T>> Checkpoint::array(std::string_view name, SectionType type,
                                             std::optional<std::size_t> count) const {
  Result<const Section*> s = lookup(name, type, count);
  if (!s.ok()) return s.status();
  return std::span<const T>(std::get<std::vector<T>>(s.value()->values));
}

Result<std::span<const double>> Checkpoint::f64(std::string_view name) const {
  return array<double>(name, SectionType::kFloat64, std::nullopt);
}
Result<std::span<const double>> Checkpoint::f64(std::string_view name, std::size_t count) const {
  return array<double>(name, SectionType::kFloat64, count);
}
Result<std::span<const float>> Checkpoint::f32(std::string_view name) const {
  return array<float>(name, SectionType::kFloat32, std::nullopt);
}
Result<std::span<const float>> Checkpoint::f32(std::string_view name, std::size_t count) const {
  return array<float>(name, SectionType::kFloat32, count);
}
Result<std::span<const std::int64_t>> Checkpoint::i64(std::string_view name) const {
  return array<std::int64_t>(name, SectionType::kInt64, std::nullopt);
}
Result<std::span<const std::int64_t>> Checkpoint::i64(std::string_view name,
                                                      std::size_t count) const {
  return array<std::int64_t>(name, SectionType::kInt64, count);
}
Result<std::span<const std::uint32_t>> Checkpoint::u32(std::string_view name) const {
  return array<std::uint32_t>(name, SectionType::kUint32, std::nullopt);
}
Result<std::span<const std::uint32_t>> Checkpoint::u32(std::string_view name,
                                                       std::size_t count) const {
  return array<std::uint32_t>(name, SectionType::kUint32, count);
}
Result<std::span<const std::byte>> Checkpoint::bytes(std::string_view name) const {
  return array<std::byte>(name, SectionType::kBytes, std::nullopt);
}
Result<std::span<const std::byte>> Checkpoint::bytes(std::string_view name,
                                                     std::size_t count) const {
  return array<std::byte>(name, SectionType::kBytes, count);
}
Result<std::string_view> Checkpoint::string(std::string_view name) const {
  Result<const Section*> s = lookup(name, SectionType::kString, std::nullopt);
  if (!s.ok()) return s.status();
  return std::string_view(std::get<std::string>(s.value()->values));
}

}  // namespace horde
