#include "horde/state/checkpoint.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <grp.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace horde {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// ---- helpers ----------------------------------------------------------------------

// CRC-32C one bit at a time, straight from the definition (RFC 3720, 12.1):
// independent of the table-driven code under test.
std::uint32_t ReferenceCrc32c(std::string_view bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (char ch : bytes) {
    c ^= static_cast<unsigned char>(ch);
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
  }
  return ~c;
}

std::uint32_t Get32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = v << 8 | static_cast<unsigned char>(b[at + i]);
  return v;
}
std::uint64_t Get64(const std::string& b, std::size_t at) {
  return std::uint64_t{Get32(b, at)} | std::uint64_t{Get32(b, at + 4)} << 32;
}
void Put32(std::string* b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b->push_back(static_cast<char>(v >> (8 * i)));
}
void Put64(std::string* b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b->push_back(static_cast<char>(v >> (8 * i)));
}
void Set32(std::string* b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) (*b)[at + i] = static_cast<char>(v >> (8 * i));
}

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary | std::ios::ate);
  std::string bytes(static_cast<std::size_t>(in.tellg()), '\0');
  in.seekg(0);
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return bytes;
}
void WriteBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << p;
}

// Where one section lies in a file, found by walking the layout of
// docs/checkpoint.md.
struct SectionSpan {
  std::size_t start = 0;    // offset of name_length
  std::size_t payload = 0;  // offset of the first payload byte
  std::size_t payload_bytes = 0;
  std::size_t crc = 0;  // offset of section_crc
  std::string name;
};

std::size_t Pad8(std::size_t n) { return (n + 7) / 8 * 8; }

std::vector<SectionSpan> WalkSections(const std::string& b) {
  std::vector<SectionSpan> out;
  std::size_t at = 32;
  for (std::uint32_t i = 0; i < Get32(b, 12); ++i) {
    SectionSpan s;
    s.start = at;
    const std::uint32_t name_length = Get32(b, at);
    const int type = static_cast<unsigned char>(b[at + 4]);
    const std::size_t width = type <= 1 || type == 3 ? 8 : (type == 2 || type == 4 ? 4 : 1);
    s.name = b.substr(at + 16, name_length);
    s.payload = at + 16 + Pad8(name_length);
    s.payload_bytes = Get64(b, at + 8) * width;
    s.crc = s.payload + Pad8(s.payload_bytes);
    at = s.crc + 8;
    out.push_back(s);
  }
  return out;
}

template <typename T>
std::vector<T> AsVector(std::span<const T> s) {
  return std::vector<T>(s.begin(), s.end());
}

double F64(std::uint64_t bits) { return std::bit_cast<double>(bits); }
float F32(std::uint32_t bits) { return std::bit_cast<float>(bits); }

// Runs `check`, as user nobody when the test runs as root (root ignores file
// permissions), in a child process. Returns 0 when `check` held, 1 when not,
// 77 when privileges could not be dropped.
int RunUnprivileged(const std::function<bool()>& check) {
  if (::geteuid() != 0) return check() ? 0 : 1;
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    constexpr uid_t kNobody = 65534;
    if (::setgroups(0, nullptr) != 0 || ::setgid(kNobody) != 0 || ::setuid(kNobody) != 0) {
      ::_exit(77);
    }
    const bool held = check();
    std::fflush(nullptr);
    ::_exit(held ? 0 : 1);
  }
  int status = 0;
  if (pid < 0 || ::waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return 1;
  return WEXITSTATUS(status);
}

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("horde_checkpoint_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    Clean();
    fs::create_directories(dir_);
  }
  void TearDown() override { Clean(); }
  void Clean() {
    std::error_code ec;
    if (fs::exists(dir_, ec)) {
      for (const auto& e : fs::recursive_directory_iterator(dir_, ec)) {
        fs::permissions(e.path(), fs::perms::owner_all, fs::perm_options::add, ec);
      }
      fs::remove_all(dir_, ec);
    }
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> Listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }
  std::string TmpPath(const std::string& path) const {
    return path + ".tmp-" + std::to_string(::getpid());
  }

  // A small checkpoint with one section of every type.
  std::string SmallCheckpoint() {
    CheckpointWriter w;
    w.add_f64("w", small_f64_);
    w.add_f32("h", small_f32_);
    w.add_i64("t", small_i64_);
    w.add_u32("n", small_u32_);
    w.add_bytes("rng", small_bytes_);
    w.add_string("horde", "[demon]\nname = \"a\"\n");
    EXPECT_TRUE(w.status().ok()) << w.status().message();
    return w.serialize();
  }

  fs::path dir_;
  std::vector<double> small_f64_ = {1.5, -0.0, F64(0x7FF8DEADBEEF0001ull)};
  std::vector<float> small_f32_ = {2.25f};
  std::vector<std::int64_t> small_i64_ = {-7, 1ll << 40};
  std::vector<std::uint32_t> small_u32_ = {3, 0xFFFFFFFFu, 0};
  std::vector<std::byte> small_bytes_ = {std::byte{0x00}, std::byte{0xFF}, std::byte{0x42}};
};

// ---- the checksum and the exact bytes ------------------------------------------------

TEST_F(CheckpointTest, ReferenceCrcHasTheStandardCheckValue) {
  EXPECT_EQ(ReferenceCrc32c("123456789"), 0xE3069283u);
  EXPECT_EQ(ReferenceCrc32c(""), 0u);
}

// The bytes of a one-section file, built by hand from docs/checkpoint.md.
TEST_F(CheckpointTest, WritesTheDocumentedBytes) {
  const std::vector<std::uint32_t> n = {1, 0x01020304u};
  CheckpointWriter w;
  w.add_u32("n", n);

  std::string expected = std::string("\x89HCKPT\r\n", 8);
  Put32(&expected, 1);                          // version
  Put32(&expected, 1);                          // section_count
  Put64(&expected, 76);                         // file_size: 32 + (16 + 8 + 8 + 8) + 4
  Put32(&expected, 0);                          // reserved
  Put32(&expected, ReferenceCrc32c(expected));  // header_crc
  const std::size_t section = expected.size();
  Put32(&expected, 1);                            // name_length
  expected += std::string("\x04\0\0\0", 4);       // type uint32, reserved
  Put64(&expected, 2);                            // count
  expected += std::string("n\0\0\0\0\0\0\0", 8);  // name, padded to 8
  Put32(&expected, 1);                            // payload
  Put32(&expected, 0x01020304u);
  Put32(&expected, ReferenceCrc32c(expected.substr(section)));  // section_crc
  Put32(&expected, 0);                                          // reserved
  Put32(&expected, ReferenceCrc32c(expected));                  // file_crc
  ASSERT_EQ(expected.size(), 76u);

  EXPECT_EQ(w.serialize(), expected);
  const std::string path = Path("ckpt.bin");
  ASSERT_TRUE(w.write_atomically(path).ok());
  EXPECT_EQ(ReadBytes(path), expected);
}

TEST_F(CheckpointTest, EveryChecksumInAFileMatchesTheReference) {
  const std::string b = SmallCheckpoint();
  EXPECT_EQ(Get64(b, 16), b.size());
  EXPECT_EQ(Get32(b, 28), ReferenceCrc32c(b.substr(0, 28)));
  EXPECT_EQ(Get32(b, b.size() - 4), ReferenceCrc32c(b.substr(0, b.size() - 4)));
  const std::vector<SectionSpan> sections = WalkSections(b);
  ASSERT_EQ(sections.size(), 6u);
  for (const SectionSpan& s : sections) {
    EXPECT_EQ(s.payload % 8, 0u) << s.name;
    EXPECT_EQ(Get32(b, s.crc), ReferenceCrc32c(b.substr(s.start, s.crc - s.start))) << s.name;
  }
  EXPECT_EQ(sections.back().crc + 8 + 4, b.size());
}

// ---- round trips ------------------------------------------------------------------

TEST_F(CheckpointTest, RoundTripsEveryTypeBitExactly) {
  const std::vector<double> f64 = {
      0.0,
      -0.0,
      1.0 / 3.0,
      -1e300,
      std::numeric_limits<double>::infinity(),
      -std::numeric_limits<double>::infinity(),
      std::numeric_limits<double>::denorm_min(),
      std::numeric_limits<double>::max(),
      F64(0x7FF8000000000000ull),  // the default quiet NaN
      F64(0xFFF8DEADBEEF0001ull),  // a negative quiet NaN with a payload
      F64(0x7FF0000000000001ull),  // a signalling NaN
  };
  const std::vector<float> f32 = {0.0f,
                                  -0.0f,
                                  1.0f / 3.0f,
                                  std::numeric_limits<float>::denorm_min(),
                                  F32(0x7FC00001u),
                                  F32(0xFFA00001u),
                                  F32(0x7F800001u)};
  const std::vector<std::int64_t> i64 = {0, -1, std::numeric_limits<std::int64_t>::min(),
                                         std::numeric_limits<std::int64_t>::max()};
  const std::vector<std::uint32_t> u32 = {0, 1, 0xDEADBEEFu, 0xFFFFFFFFu};
  std::vector<std::byte> bytes;
  for (int i = 0; i < 256; ++i) bytes.push_back(static_cast<std::byte>(i));
  const std::string text = std::string("line 1\nnul \0 here, \xC3\xA9t\xC3\xA9", 24);

  CheckpointWriter w;
  w.add_f64("demons/0/w", f64);
  w.add_f32("demons/0/e", f32);
  w.add_i64("t", i64);
  w.add_u32("counts", u32);
  w.add_bytes("rng state", bytes);
  w.add_string("horde file", text);
  ASSERT_TRUE(w.status().ok());
  EXPECT_EQ(w.size(), 6u);
  const std::string path = Path("ckpt.bin");
  ASSERT_TRUE(w.write_atomically(path).ok());

  Result<Checkpoint> r = Checkpoint::read(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Checkpoint& c = r.value();
  EXPECT_EQ(c.path(), path);
  EXPECT_EQ(c.version(), kCheckpointFormatVersion);
  EXPECT_EQ(c.size(), 6u);
  EXPECT_EQ(c.names(), (std::vector<std::string>{"demons/0/w", "demons/0/e", "t", "counts",
                                                 "rng state", "horde file"}));
  EXPECT_TRUE(c.has("t"));
  EXPECT_FALSE(c.has("T"));
  EXPECT_TRUE(c.type("counts") == SectionType::kUint32);
  EXPECT_FALSE(c.type("nothing").has_value());

  Result<std::span<const double>> rf64 = c.f64("demons/0/w", f64.size());
  ASSERT_TRUE(rf64.ok()) << rf64.status().message();
  ASSERT_EQ(rf64.value().size(), f64.size());
  for (std::size_t i = 0; i < f64.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(rf64.value()[i]), std::bit_cast<std::uint64_t>(f64[i]))
        << i;
  }
  Result<std::span<const float>> rf32 = c.f32("demons/0/e");
  ASSERT_TRUE(rf32.ok());
  ASSERT_EQ(rf32.value().size(), f32.size());
  for (std::size_t i = 0; i < f32.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint32_t>(rf32.value()[i]), std::bit_cast<std::uint32_t>(f32[i]))
        << i;
  }
  Result<std::span<const std::int64_t>> ri64 = c.i64("t", 4);
  ASSERT_TRUE(ri64.ok());
  EXPECT_THAT(AsVector(ri64.value()), ::testing::ElementsAreArray(i64));
  Result<std::span<const std::uint32_t>> ru32 = c.u32("counts");
  ASSERT_TRUE(ru32.ok());
  EXPECT_THAT(AsVector(ru32.value()), ::testing::ElementsAreArray(u32));
  Result<std::span<const std::byte>> rbytes = c.bytes("rng state", 256);
  ASSERT_TRUE(rbytes.ok());
  EXPECT_THAT(AsVector(rbytes.value()), ::testing::ElementsAreArray(bytes));
  Result<std::string_view> rtext = c.string("horde file");
  ASSERT_TRUE(rtext.ok());
  EXPECT_EQ(rtext.value(), text);
}

TEST_F(CheckpointTest, RoundTripsEmptySectionsAndAnEmptyCheckpoint) {
  CheckpointWriter w;
  w.add_f64("f64", std::span<const double>());
  w.add_f32("f32", std::span<const float>());
  w.add_i64("i64", std::span<const std::int64_t>());
  w.add_u32("u32", std::span<const std::uint32_t>());
  w.add_bytes("bytes", std::span<const std::byte>());
  w.add_string("string", "");
  const std::string path = Path("empty.bin");
  ASSERT_TRUE(w.write_atomically(path).ok());
  Result<Checkpoint> r = Checkpoint::read(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().size(), 6u);
  EXPECT_TRUE(r.value().f64("f64", 0).ok());
  EXPECT_TRUE(r.value().f32("f32", 0).ok());
  EXPECT_TRUE(r.value().i64("i64", 0).ok());
  EXPECT_TRUE(r.value().u32("u32", 0).ok());
  EXPECT_TRUE(r.value().bytes("bytes", 0).ok());
  ASSERT_TRUE(r.value().string("string").ok());
  EXPECT_EQ(r.value().string("string").value(), "");

  const std::string none = Path("none.bin");
  ASSERT_TRUE(CheckpointWriter().write_atomically(none).ok());
  EXPECT_EQ(fs::file_size(none), 36u);
  Result<Checkpoint> rn = Checkpoint::read(none);
  ASSERT_TRUE(rn.ok()) << rn.status().message();
  EXPECT_EQ(rn.value().size(), 0u);
}

// Large enough for the buffered and the direct write paths and for many
// eight-byte steps of the checksum.
TEST_F(CheckpointTest, RoundTripsALargeArray) {
  std::mt19937_64 rng(7);
  std::vector<double> w(3'000'001);
  for (double& x : w) x = F64(rng());
  std::vector<std::uint32_t> small(5, 9);
  CheckpointWriter writer;
  writer.add_u32("before", small);
  writer.add_f64("w", w);
  writer.add_u32("after", small);
  const std::string path = Path("large.bin");
  ASSERT_TRUE(writer.write_atomically(path).ok());
  Result<Checkpoint> r = Checkpoint::read(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  Result<std::span<const double>> got = r.value().f64("w", w.size());
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(std::memcmp(got.value().data(), w.data(), w.size() * sizeof(double)), 0);
  EXPECT_TRUE(r.value().u32("after", 5).ok());
}

TEST_F(CheckpointTest, WritesToAPathWithoutADirectory) {
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  CheckpointWriter w;
  w.add_i64("t", small_i64_);
  const Status s = w.write_atomically("here.bin");
  fs::current_path(cwd);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_TRUE(Checkpoint::read(Path("here.bin")).ok());
}

// ---- reading: what the accessors refuse -------------------------------------------------

TEST_F(CheckpointTest, AccessorsNameTheMissingSectionTheTypeAndTheSize) {
  const std::string path = Path("ckpt.bin");
  WriteBytes(path, SmallCheckpoint());
  Result<Checkpoint> r = Checkpoint::read(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Checkpoint& c = r.value();

  Result<std::span<const double>> missing = c.f64("v");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), Status::Code::kNotFound);
  EXPECT_EQ(missing.status().message(), path + ": no section 'v'");

  Result<std::span<const float>> wrong_type = c.f32("w");
  ASSERT_FALSE(wrong_type.ok());
  EXPECT_EQ(wrong_type.status().code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(wrong_type.status().message(), path + ": section 'w' is float64, not float32");

  Result<std::span<const double>> wrong_size = c.f64("w", 4);
  ASSERT_FALSE(wrong_size.ok());
  EXPECT_EQ(wrong_size.status().code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(wrong_size.status().message(),
            path + ": section 'w' has 3 float64 elements, expected 4");

  EXPECT_FALSE(c.string("w").ok());
  EXPECT_FALSE(c.bytes("horde").ok());
  EXPECT_FALSE(c.u32("t").ok());
  EXPECT_FALSE(c.i64("n").ok());
}

// ---- reading: what the reader refuses -----------------------------------------------------

TEST_F(CheckpointTest, RefusesAFileTruncatedAtEveryOffset) {
  const std::string good = SmallCheckpoint();
  const std::string path = Path("cut.bin");
  for (std::size_t n = 0; n < good.size(); ++n) {
    WriteBytes(path, good.substr(0, n));
    Result<Checkpoint> r = Checkpoint::read(path);
    ASSERT_FALSE(r.ok()) << "truncated to " << n << " bytes was accepted";
    EXPECT_EQ(r.status().code(), Status::Code::kCorruption) << n;
    EXPECT_THAT(r.status().message(), StartsWith(path + ": truncated")) << n;
  }
  WriteBytes(path, good);
  EXPECT_TRUE(Checkpoint::read(path).ok());
}

TEST_F(CheckpointTest, RefusesEveryFlippedBit) {
  const std::string good = SmallCheckpoint();
  const std::string path = Path("flip.bin");
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      std::string bad = good;
      bad[i] = static_cast<char>(bad[i] ^ (1 << bit));
      WriteBytes(path, bad);
      Result<Checkpoint> r = Checkpoint::read(path);
      ASSERT_FALSE(r.ok()) << "bit " << bit << " of byte " << i << " flipped was accepted";
      EXPECT_THAT(r.status().message(), StartsWith(path + ": ")) << i;
    }
  }
}

TEST_F(CheckpointTest, AFlippedBitInASectionNamesTheSectionAndBothChecksums) {
  const std::string good = SmallCheckpoint();
  const std::string path = Path("flip.bin");
  for (const SectionSpan& s : WalkSections(good)) {
    // A reserved byte of the section header, and a payload byte when there is one.
    std::vector<std::size_t> offsets = {s.start + 5};
    if (s.payload_bytes > 0) offsets.push_back(s.payload + s.payload_bytes - 1);
    for (std::size_t at : offsets) {
      std::string bad = good;
      bad[at] = static_cast<char>(bad[at] ^ 0x10);
      WriteBytes(path, bad);
      Result<Checkpoint> r = Checkpoint::read(path);
      ASSERT_FALSE(r.ok()) << s.name << " at " << at;
      EXPECT_EQ(r.status().code(), Status::Code::kCorruption);
      const std::string stored = fmt::format("0x{:08x}", Get32(good, s.crc));
      const std::string computed =
          fmt::format("0x{:08x}", ReferenceCrc32c(bad.substr(s.start, s.crc - s.start)));
      EXPECT_EQ(r.status().message(), path + ": section '" + s.name +
                                          "' checksum mismatch: stored " + stored + ", computed " +
                                          computed);
    }
  }
}

TEST_F(CheckpointTest, RefusesABadFileChecksumAndTrailingBytes) {
  std::string bad = SmallCheckpoint();
  bad.back() = static_cast<char>(bad.back() ^ 1);
  const std::string path = Path("bad.bin");
  WriteBytes(path, bad);
  Result<Checkpoint> r = Checkpoint::read(path);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), StartsWith(path + ": file checksum mismatch: stored 0x"));

  WriteBytes(path, SmallCheckpoint() + std::string(1, '\0'));
  Result<Checkpoint> extra = Checkpoint::read(path);
  ASSERT_FALSE(extra.ok());
  EXPECT_EQ(extra.status().code(), Status::Code::kCorruption);
  EXPECT_THAT(extra.status().message(), HasSubstr("1 bytes follow the end of the checkpoint"));
}

TEST_F(CheckpointTest, RefusesWrongMagic) {
  const std::string path = Path("magic.bin");
  std::string bad = SmallCheckpoint();
  bad[1] = 'h';
  WriteBytes(path, bad);
  Result<Checkpoint> r = Checkpoint::read(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kCorruption);
  EXPECT_EQ(r.status().message(), path + ": not a horde checkpoint (bad magic bytes)");

  WriteBytes(path, "{\"x\": [0], \"xp\": [1], \"r\": 0, \"gamma\": 0.9}\n");
  Result<Checkpoint> text = Checkpoint::read(path);
  ASSERT_FALSE(text.ok());
  EXPECT_THAT(text.status().message(), HasSubstr("bad magic bytes"));
}

TEST_F(CheckpointTest, RefusesANewerVersionWithAClearMessage) {
  const std::string path = Path("v2.bin");
  std::string v2 = SmallCheckpoint();
  Set32(&v2, 8, 2);
  Set32(&v2, 28, ReferenceCrc32c(v2.substr(0, 28)));
  WriteBytes(path, v2);
  Result<Checkpoint> r = Checkpoint::read(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(r.status().message(),
            path +
                ": checkpoint format version 2 is newer than this build of horde reads (up to "
                "version 1); read it with a newer horde");

  // A newer version may lay its header out differently: the version is
  // checked before the header checksum, and a short file of a newer version
  // is still reported as newer.
  Set32(&v2, 8, 7);
  WriteBytes(path, v2.substr(0, 12));
  Result<Checkpoint> short_v7 = Checkpoint::read(path);
  ASSERT_FALSE(short_v7.ok());
  EXPECT_THAT(short_v7.status().message(), HasSubstr("version 7 is newer"));

  std::string v0 = SmallCheckpoint();
  Set32(&v0, 8, 0);
  WriteBytes(path, v0);
  Result<Checkpoint> r0 = Checkpoint::read(path);
  ASSERT_FALSE(r0.ok());
  EXPECT_EQ(r0.status().code(), Status::Code::kCorruption);
  EXPECT_THAT(r0.status().message(), HasSubstr("bad checkpoint format version 0"));
}

// A damaged count must not make the reader allocate what the file cannot hold.
TEST_F(CheckpointTest, RefusesASectionLargerThanTheFileBeforeAllocating) {
  std::string bad = SmallCheckpoint();
  const std::size_t count_at = 32 + 8;  // the count of the first section, "w"
  for (int i = 0; i < 8; ++i) bad[count_at + i] = i == 7 ? '\x10' : '\0';
  const std::string path = Path("huge.bin");
  WriteBytes(path, bad);
  Result<Checkpoint> r = Checkpoint::read(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kCorruption);
  EXPECT_THAT(r.status().message(),
              StartsWith(path + ": section #1 (at offset 32): 1152921504606846976 float64 "
                                "elements do not fit in the "));
}

TEST_F(CheckpointTest, RefusesADuplicateNameOnRead) {
  // Two sections named "n": a file this writer cannot produce, built by hand
  // with correct checksums.
  CheckpointWriter w;
  const std::vector<std::uint32_t> one = {1};
  w.add_u32("n", one);
  w.add_u32("m", one);
  std::string b = w.serialize();
  const std::vector<SectionSpan> s = WalkSections(b);
  b[s[1].start + 16] = 'n';
  Set32(&b, s[1].crc, ReferenceCrc32c(b.substr(s[1].start, s[1].crc - s[1].start)));
  Set32(&b, b.size() - 4, ReferenceCrc32c(b.substr(0, b.size() - 4)));
  const std::string path = Path("dup.bin");
  WriteBytes(path, b);
  Result<Checkpoint> r = Checkpoint::read(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), path + ": duplicate section name 'n'");
}

TEST_F(CheckpointTest, RefusesAMissingFileAndADirectory) {
  const std::string path = Path("absent.bin");
  Result<Checkpoint> r = Checkpoint::read(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kNotFound);
  EXPECT_EQ(r.status().message(), path + ": cannot open checkpoint: No such file or directory");

  Result<Checkpoint> d = Checkpoint::read(dir_.string());
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), Status::Code::kIOError);
  EXPECT_THAT(d.status().message(), HasSubstr("not a regular file"));
}

TEST_F(CheckpointTest, RefusesToReadFromAnUnreadableDirectory) {
  const fs::path locked = dir_ / "locked";
  fs::create_directories(locked);
  const std::string path = (locked / "ckpt.bin").string();
  WriteBytes(path, SmallCheckpoint());
  fs::permissions(locked, fs::perms::none);
  const int held = RunUnprivileged([&] {
    Result<Checkpoint> r = Checkpoint::read(path);
    if (r.ok()) return false;
    const bool clear = r.status().code() == Status::Code::kIOError &&
                       r.status().message() == path + ": cannot open checkpoint: Permission denied";
    if (!clear) std::fprintf(stderr, "message: %s\n", r.status().message().c_str());
    return clear;
  });
  fs::permissions(locked, fs::perms::owner_all);
  if (held == 77) GTEST_SKIP() << "running as root and cannot become nobody";
  EXPECT_EQ(held, 0);
}

// ---- writing: what the writer refuses -----------------------------------------------------

TEST_F(CheckpointTest, RefusesDuplicateAndInvalidNamesOnWrite) {
  const std::vector<double> w = {1.0};
  const std::vector<std::uint32_t> n = {1};
  CheckpointWriter dup;
  dup.add_f64("w", w);
  dup.add_u32("w", n);
  dup.add_u32("n", n);  // after the first problem, nothing more is added
  ASSERT_FALSE(dup.status().ok());
  EXPECT_EQ(dup.status().message(), "duplicate checkpoint section name 'w'");
  EXPECT_EQ(dup.size(), 1u);
  const std::string path = Path("dup.bin");
  const Status s = dup.write_atomically(path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(s.message(), path + ": not written: duplicate checkpoint section name 'w'");
  EXPECT_TRUE(Listing().empty());

  for (const std::string& bad : {std::string(), std::string(256, 'a'), std::string("a\nb")}) {
    CheckpointWriter writer;
    writer.add_f64(bad, w);
    ASSERT_FALSE(writer.status().ok());
    EXPECT_THAT(writer.status().message(), HasSubstr("is invalid"));
  }
  CheckpointWriter longest;
  longest.add_f64(std::string(kMaxSectionNameBytes, '~'), w);
  EXPECT_TRUE(longest.status().ok());
  ASSERT_TRUE(longest.write_atomically(path).ok());
  EXPECT_TRUE(Checkpoint::read(path).ok());
}

TEST_F(CheckpointTest, RefusesAStringThatIsNotSmall) {
  CheckpointWriter w;
  w.add_string("s", std::string(kMaxStringBytes + 1, 'x'));
  ASSERT_FALSE(w.status().ok());
  EXPECT_THAT(w.status().message(), HasSubstr("'s' has 1048577 bytes"));
  CheckpointWriter ok;
  ok.add_string("s", std::string(kMaxStringBytes, 'x'));
  EXPECT_TRUE(ok.status().ok());
}

TEST_F(CheckpointTest, RefusesToWriteIntoANonexistentDirectory) {
  CheckpointWriter w;
  w.add_f64("w", small_f64_);
  const std::string path = Path("missing/ckpt.bin");
  const Status s = w.write_atomically(path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), Status::Code::kNotFound);
  EXPECT_EQ(s.message(), path + ": cannot create temporary file '" + TmpPath(path) +
                             "': No such file or directory (directory '" + Path("missing") +
                             "' does not exist)");
  EXPECT_TRUE(Listing().empty());
}

TEST_F(CheckpointTest, RefusesToWriteUnderAPathThatIsNotADirectory) {
  WriteBytes(Path("file"), "not a directory");
  CheckpointWriter w;
  w.add_f64("w", small_f64_);
  const std::string path = Path("file/ckpt.bin");
  const Status s = w.write_atomically(path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), Status::Code::kIOError);
  EXPECT_THAT(s.message(),
              HasSubstr("Not a directory ('" + Path("file") + "' is not a directory)"));
}

TEST_F(CheckpointTest, RefusesToWriteIntoAnUnwritableDirectoryAndKeepsTheOld) {
  const fs::path ro = dir_ / "ro";
  fs::create_directories(ro);
  const std::string path = (ro / "ckpt.bin").string();
  WriteBytes(path, SmallCheckpoint());
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                          fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  const int held = RunUnprivileged([&] {
    CheckpointWriter w;
    const std::vector<double> v = {9.0};
    w.add_f64("w", v);
    const Status s = w.write_atomically(path);
    if (s.ok()) return false;
    const bool clear = s.code() == Status::Code::kIOError &&
                       s.message().find("Permission denied") != std::string::npos &&
                       s.message().rfind(path + ": cannot create temporary file", 0) == 0;
    if (!clear) std::fprintf(stderr, "message: %s\n", s.message().c_str());
    return clear;
  });
  fs::permissions(ro, fs::perms::owner_all);
  if (held == 77) GTEST_SKIP() << "running as root and cannot become nobody";
  EXPECT_EQ(held, 0);
  Result<Checkpoint> old = Checkpoint::read(path);
  ASSERT_TRUE(old.ok()) << old.status().message();
  EXPECT_TRUE(old.value().f64("w", 3).ok());
}

// ---- atomicity -----------------------------------------------------------------------

TEST_F(CheckpointTest, ACrashBeforeTheRenameLeavesTheOldCheckpointReadable) {
  const std::string path = Path("ckpt.bin");
  const std::vector<double> v1 = {1.0, 2.0};
  const std::vector<double> v2 = {3.0, 4.0, 5.0};
  CheckpointWriter first;
  first.add_f64("w", v1);
  ASSERT_TRUE(first.write_atomically(path).ok());

  // The second write "crashes" after writing half its temporary file: the
  // temporary file is left behind and the rename never happens. Another
  // process's leftover temporary file is there too.
  CheckpointWriter second;
  second.add_f64("w", v2);
  const std::string bytes = second.serialize();
  WriteBytes(TmpPath(path), bytes.substr(0, bytes.size() / 2));
  WriteBytes(path + ".tmp-999999999", bytes);

  Result<Checkpoint> r = Checkpoint::read(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_TRUE(r.value().f64("w", 2).ok());
  EXPECT_EQ(r.value().f64("w").value()[1], 2.0);
  EXPECT_FALSE(Checkpoint::read(TmpPath(path)).ok());

  // The next write succeeds over the leftover of this process and removes
  // it; it leaves another process's leftover alone.
  ASSERT_TRUE(second.write_atomically(path).ok());
  EXPECT_EQ(Listing(), (std::vector<std::string>{"ckpt.bin", "ckpt.bin.tmp-999999999"}));
  Result<Checkpoint> r2 = Checkpoint::read(path);
  ASSERT_TRUE(r2.ok()) << r2.status().message();
  EXPECT_TRUE(r2.value().f64("w", 3).ok());
}

TEST_F(CheckpointTest, ASuccessfulWriteReplacesTheOldAndLeavesNoTemporaryFile) {
  const std::string path = Path("ckpt.bin");
  for (std::uint32_t round = 0; round < 3; ++round) {
    const std::vector<std::uint32_t> t = {round};
    CheckpointWriter w;
    w.add_u32("round", t);
    ASSERT_TRUE(w.write_atomically(path).ok());
    EXPECT_EQ(Listing(), std::vector<std::string>{"ckpt.bin"});
    Result<Checkpoint> r = Checkpoint::read(path);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.value().u32("round", 1).value()[0], round);
  }
}

TEST_F(CheckpointTest, AFailedRenameRemovesTheTemporaryFile) {
  // The target is a non-empty directory, so the rename fails.
  const std::string path = Path("occupied");
  fs::create_directories(fs::path(path) / "inside");
  CheckpointWriter w;
  w.add_f64("w", small_f64_);
  const Status s = w.write_atomically(path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), Status::Code::kIOError);
  EXPECT_THAT(s.message(), StartsWith(path + ": cannot rename '" + TmpPath(path) + "' over it: "));
  EXPECT_EQ(Listing(), std::vector<std::string>{"occupied"});
}

// The pattern the engine follows: read into a new object, swap in on success.
TEST_F(CheckpointTest, ABadFileLeavesTheCallersStateUntouched) {
  struct State {
    std::vector<double> w = {7.0, 7.0, 7.0};
  };
  auto restore = [](const std::string& path, State* state) -> Status {
    Result<Checkpoint> r = Checkpoint::read(path);
    if (!r.ok()) return r.status();
    Result<std::span<const double>> w = r.value().f64("w", state->w.size());
    if (!w.ok()) return w.status();
    State fresh;
    fresh.w.assign(w.value().begin(), w.value().end());
    std::swap(*state, fresh);
    return Status::Ok();
  };
  const std::string path = Path("ckpt.bin");
  std::string bytes = SmallCheckpoint();
  const std::vector<SectionSpan> sections = WalkSections(bytes);
  // Damage the last section: the first ("w") is intact, and still nothing loads.
  bytes[sections.back().payload] = static_cast<char>(bytes[sections.back().payload] ^ 4);
  WriteBytes(path, bytes);
  State state;
  EXPECT_FALSE(restore(path, &state).ok());
  EXPECT_EQ(state.w, (std::vector<double>{7.0, 7.0, 7.0}));

  WriteBytes(path, SmallCheckpoint());
  ASSERT_TRUE(restore(path, &state).ok());
  EXPECT_EQ(std::bit_cast<std::uint64_t>(state.w[2]), 0x7FF8DEADBEEF0001ull);
}

}  // namespace
}  // namespace horde
