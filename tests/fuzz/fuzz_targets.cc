#include "fuzz/fuzz_targets.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "horde/engine/horde.h"
#include "horde/questions/horde_file.h"
#include "horde/streams/live_stream.h"
#include "horde/streams/log_stream.h"
#include "horde/streams/transition_log.h"

namespace horde::fuzz {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const std::string& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Every file of `dir` whose name ends in `suffix`, sorted by name.
std::vector<std::string> files(const fs::path& dir, std::string_view suffix) {
  std::vector<fs::path> paths;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().string().ends_with(suffix)) paths.push_back(e.path());
  std::sort(paths.begin(), paths.end());
  std::vector<std::string> out;
  for (const fs::path& p : paths) out.push_back(slurp(p));
  return out;
}

fs::path corpus(const Environment& env) { return fs::path(env.source_dir) / "tests/fuzz/corpus"; }

// ---- the values mutations put in -------------------------------------------

constexpr std::array<std::string_view, 24> kNumbers = {"NaN",
                                                       "nan",
                                                       "inf",
                                                       "-inf",
                                                       "1e308",
                                                       "-1e308",
                                                       "1e309",
                                                       "-0",
                                                       "0.0",
                                                       "-1",
                                                       "1e-320",
                                                       "4294967295",
                                                       "4294967296",
                                                       "2147483648",
                                                       "9223372036854775807",
                                                       "9223372036854775808",
                                                       "18446744073709551615",
                                                       "18446744073709551616",
                                                       "9007199254740993",
                                                       "123456789012345678",
                                                       "0x7fffffff",
                                                       "1_000",
                                                       "1e400",
                                                       "-9999999999"};

constexpr std::array<std::string_view, 16> kTokens = {
    "\n", "\"", "{",       "}",    "[",    "]",  ",",    ":",
    "=",  "\\", "\\u0000", "null", "true", "[[", "\r\n", "{\"type\":\"bye\"}\n"};

// ---- CRC-32C (docs/checkpoint.md, "The checksum"), to repair checkpoints -----

std::uint32_t crc32c(const unsigned char* p, std::size_t n) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

std::uint64_t load_le(const std::string& s, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i)
    v = (v << 8) | static_cast<unsigned char>(s[at + static_cast<std::size_t>(i)]);
  return v;
}

void store_le32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s[at + static_cast<std::size_t>(i)] = static_cast<char>(v >> (8 * i));
}

std::size_t pad8(std::uint64_t n) { return static_cast<std::size_t>((n + 7) / 8 * 8); }

// Recomputes every checksum the layout still lets us find, so that the
// structure checks (not the CRCs) meet the mutation.
void repair_checkpoint(std::string& s) {
  const auto* b = reinterpret_cast<const unsigned char*>(s.data());
  if (s.size() < 36) return;
  const std::uint64_t file_size = load_le(s, 16, 8);
  if (file_size != s.size()) {
    // Half the time keep the header's size true to the file.
    if ((s.size() & 1) == 0)
      for (int i = 0; i < 8; ++i)
        s[16 + static_cast<std::size_t>(i)] =
            static_cast<char>(static_cast<std::uint64_t>(s.size()) >> (8 * i));
  }
  store_le32(s, 28, crc32c(b, 28));
  const std::uint64_t sections = load_le(s, 12, 4);
  std::size_t at = 32;
  static constexpr std::array<std::size_t, 7> kWidth = {0, 8, 4, 8, 4, 1, 1};
  for (std::uint64_t k = 0; k < sections && at + 24 <= s.size(); ++k) {
    const std::uint64_t name_length = load_le(s, at, 4);
    const unsigned type = static_cast<unsigned char>(s[at + 4]);
    const std::uint64_t count = load_le(s, at + 8, 8);
    if (type == 0 || type >= kWidth.size() || name_length > 255 || count > (1ull << 40)) return;
    const std::size_t body = 16 + pad8(name_length) + pad8(count * kWidth[type]);
    if (at + body + 8 > s.size() - 4) return;
    store_le32(s, at + body, crc32c(b + at, body));
    at += body + 8;
  }
  store_le32(s, s.size() - 4, crc32c(b, s.size() - 4));
}

// ---- the targets -------------------------------------------------------------

const std::string kSidecarMark = "\n===sidecar===\n";

bool run_horde_file(const std::string& input) { return parse_horde_file(input, "fuzz.toml").ok(); }

bool run_transition_log(const std::string& input) {
  std::istringstream in(input);
  const cli::TransitionLogOptions options{.n_features = (input.size() & 1) ? 0u : 1u << 20};
  return cli::read_transition_log(in, "fuzz.jsonl", options).ok();
}

bool run_sensorimotor_log(const std::string& work, const std::string& input) {
  const std::string csv = work + "/fuzz.csv", sidecar = work + "/fuzz.json";
  const std::size_t mark = input.find(kSidecarMark);
  spit(csv, input.substr(0, mark));
  if (mark == std::string::npos)
    fs::remove(sidecar);
  else
    spit(sidecar, std::string_view(input).substr(mark + kSidecarMark.size()));
  // A log that names its actions is read with the horde's names for them.
  std::vector<std::string> actions;
  if (input.find(",go,") != std::string::npos) actions = {"go", "halt"};
  auto log = LogStream::open(csv, actions);
  if (!log.ok()) return false;
  std::vector<double> sensors(log.value()->info().sensors.size());
  StreamStep step{.sensors = sensors};
  for (;;) {
    Result<bool> more = log.value()->next(step);
    if (!more.ok()) return false;
    if (!more.value()) return true;
    if (!log.value()->act(step.action, step.b).ok()) return false;
  }
}

// Plays a whole live session: every observation is answered with the
// robot's action, or action 0.
bool drive(LiveStream& live) {
  std::vector<double> sensors(live.info().sensors.size());
  StreamStep step{.sensors = sensors};
  for (std::size_t t = 0; t < 1'000'000; ++t) {
    Result<bool> more = live.next(step);
    if (!more.ok()) return false;
    if (!more.value()) return true;
    if (!live.act(step.has_action ? step.action : 0, step.has_action ? step.b : 1.0).ok())
      return false;
  }
  return true;
}

LiveStreamOptions live_options(std::ostream* sink) {
  LiveStreamOptions o;
  o.connect_timeout_s = 2.0;
  o.idle_timeout_s = 2.0;
  o.write_timeout_s = 2.0;
  o.stop = nullptr;
  o.warnings = sink;
  o.max_warnings = 5;
  return o;
}

// The robot's lines come from a file: the parser meets every byte.
bool run_live_lines(const std::string& work, const std::string& input) {
  const std::string path = work + "/fuzz.live";
  spit(path, input);
  const int in = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  const int out = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  if (in < 0 || out < 0) throw std::runtime_error("cannot open the scratch files");
  std::ostringstream sink;
  bool ok = false;
  {
    auto live = LiveStream::open_fds(in, out, "fuzz", live_options(&sink));
    ok = live.ok() && drive(*live.value());
  }
  ::close(in);
  ::close(out);
  return ok;
}

// A fake robot on the other end of a socketpair sends the input (in pieces
// of random size) and reads whatever horde answers.
bool run_live_socket(const std::string& input) {
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
    throw std::runtime_error("socketpair failed");
  std::thread robot([fd = sv[1], &input] {
    std::size_t sent = 0, piece = 1 + input.size() % 4093;
    bool writing = true;
    char sink[4096];
    for (;;) {
      pollfd p{
          .fd = fd, .events = static_cast<short>(POLLIN | (writing ? POLLOUT : 0)), .revents = 0};
      if (::poll(&p, 1, 5000) <= 0) break;
      if (p.revents & POLLIN) {
        const ssize_t n = ::read(fd, sink, sizeof sink);
        if (n <= 0) break;
      }
      if (writing && (p.revents & POLLOUT)) {
        const std::size_t n = std::min(piece, input.size() - sent);
        const ssize_t w = ::send(fd, input.data() + sent, n, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (w > 0) sent += static_cast<std::size_t>(w);
        if (w < 0 && errno != EAGAIN && errno != EINTR) writing = false;
        if (sent == input.size()) {
          ::shutdown(fd, SHUT_WR);
          writing = false;
        }
      } else if (p.revents & (POLLHUP | POLLERR)) {
        break;
      }
    }
    ::close(fd);
  });
  std::ostringstream sink;
  bool ok = false;
  {
    auto live = LiveStream::open_fds(sv[0], sv[0], "fuzz robot", live_options(&sink));
    ok = live.ok() && drive(*live.value());
  }
  ::shutdown(sv[0], SHUT_RDWR);
  robot.join();
  ::close(sv[0]);
  return ok;
}

struct CheckpointState {
  std::unique_ptr<Horde> horde;
  std::string path;
};

// A checkpoint of a shipped horde that has learned from a few observations.
std::string make_checkpoint(const Environment& env, CheckpointState* state) {
  auto spec = load_horde_file(env.source_dir + "/examples/hordes/time_to_stop.toml");
  if (!spec.ok()) throw std::runtime_error(spec.status().message());
  auto horde = Horde::create(spec.value());
  if (!horde.ok()) throw std::runtime_error(horde.status().message());
  std::vector<double> sensors(horde.value()->sensors().size());
  for (int t = 0; t < 20; ++t) {
    for (std::size_t i = 0; i < sensors.size(); ++i) sensors[i] = std::sin(0.3 * t + i);
    horde.value()->observe(sensors);
    horde.value()->act(static_cast<std::size_t>(t % 2), 0.5);
  }
  state->path = env.work_dir + "/fuzz.ckpt";
  if (Status s = horde.value()->save(state->path); !s.ok()) throw std::runtime_error(s.message());
  state->horde = std::move(horde).value();
  return slurp(state->path);
}

}  // namespace

// ---- Mutator -------------------------------------------------------------------

void Mutator::one(std::string& s, const std::string& other) {
  const std::size_t at = below(s.size() + 1);
  switch (below(12)) {
    case 0:  // bit flips
      for (std::size_t k = 1 + below(8); k > 0 && !s.empty(); --k)
        s[below(s.size())] ^= static_cast<char>(1u << below(8));
      break;
    case 1:  // a random byte in
      s.insert(at, 1, static_cast<char>(below(256)));
      break;
    case 2:  // bytes out
      if (!s.empty())
        s.erase(std::min(at, s.size() - 1), 1 + below(std::min<std::size_t>(64, s.size())));
      break;
    case 3: {  // a chunk duplicated elsewhere
      if (s.empty()) break;
      const std::size_t from = below(s.size());
      const std::string chunk =
          s.substr(from, 1 + below(std::min<std::size_t>(256, s.size() - from)));
      s.insert(below(s.size() + 1), chunk);
      break;
    }
    case 4: {  // spliced: this one's head, the other's tail
      const std::size_t tail = below(other.size() + 1);
      s = s.substr(0, at) + other.substr(tail);
      break;
    }
    case 5:
    case 6: {  // a number replaced by an extreme one
      std::size_t d = s.find_first_of("0123456789", at);
      if (d == std::string::npos) d = s.find_first_of("0123456789");
      const std::string_view v = kNumbers[below(kNumbers.size())];
      if (d == std::string::npos) {
        s.insert(at, v);
        break;
      }
      std::size_t e = d;
      while (e < s.size() && std::strchr("0123456789.eE+-", s[e]) != nullptr) ++e;
      s.replace(d, e - d, v);
      break;
    }
    case 7: {  // deep nesting
      const std::size_t depth = below(4) == 0 ? 1 + below(100'000) : 1 + below(100);
      const char* open = below(2) == 0 ? "[" : "{\"a\":";
      std::string nest;
      for (std::size_t k = 0; k < depth; ++k) nest += open;
      s.insert(at, nest);
      break;
    }
    case 8: {  // a long run of one byte
      const std::size_t n = below(8) == 0 ? below(std::size_t{1} << 20) : below(1000);
      s.insert(at, n, below(2) == 0 ? 'a' : static_cast<char>(below(256)));
      break;
    }
    case 9: {  // a line repeated
      const std::size_t begin = s.rfind('\n', at == 0 ? 0 : at - 1);
      const std::size_t b = begin == std::string::npos ? 0 : begin + 1;
      const std::size_t end = s.find('\n', b);
      const std::string line =
          s.substr(b, end == std::string::npos ? std::string::npos : end - b + 1);
      std::size_t k = 1 + below(below(2) == 0 ? 1000 : 10);
      k = std::min(k, max_size_ / (line.size() + 1));
      std::string copies;
      copies.reserve(k * line.size());
      for (; k > 0; --k) copies += line;
      s.insert(b, copies);
      break;
    }
    case 10:  // a token of the formats
      s.insert(at, kTokens[below(kTokens.size())]);
      break;
    default: {  // an 8-byte field overwritten (binary formats)
      if (s.size() < 8) break;
      const std::size_t p = below(s.size() - 7) & ~std::size_t{7};
      const std::array<std::uint64_t, 6> v = {0x7FF8000000000001ull, 0x7FF0000000000000ull,
                                              0xFFFFFFFFFFFFFFFFull, 0x8000000000000000ull,
                                              0x00000000FFFFFFFFull, 0};
      const std::uint64_t x = v[below(v.size())];
      for (int i = 0; i < 8; ++i)
        s[p + static_cast<std::size_t>(i)] = static_cast<char>(x >> (8 * i));
      break;
    }
  }
}

std::string Mutator::mutate(const std::string& input, const std::string& other,
                            std::size_t max_size) {
  std::string s = input;
  max_size_ = max_size;
  for (std::size_t k = 1 + below(4); k > 0; --k) {
    one(s, other);
    if (s.size() > max_size) s.resize(max_size);
  }
  return s;
}

// ---- the targets' list ---------------------------------------------------------

std::vector<std::string> target_names() {
  return {"horde_file", "transition_log", "sensorimotor_log",
          "live_lines", "live_socket",    "checkpoint"};
}

Target make_target(const std::string& name, const Environment& env) {
  Target t;
  t.name = name;
  const fs::path c = corpus(env);
  const std::string work = env.work_dir;
  if (name == "horde_file") {
    t.seeds = files(fs::path(env.source_dir) / "examples/hordes", ".toml");
    for (std::string& s : files(c, ".toml")) t.seeds.push_back(std::move(s));
    t.run = run_horde_file;
  } else if (name == "transition_log") {
    t.seeds = files(c, ".jsonl");
    t.run = run_transition_log;
  } else if (name == "sensorimotor_log") {
    t.seeds = files(c, ".txt");
    std::erase_if(t.seeds,
                  [](const std::string& s) { return s.find(kSidecarMark) == std::string::npos; });
    t.run = [work](const std::string& in) { return run_sensorimotor_log(work, in); };
  } else if (name == "live_lines" || name == "live_socket") {
    t.seeds = files(c, ".txt");
    std::erase_if(t.seeds,
                  [](const std::string& s) { return !s.starts_with("{\"type\":\"hello\""); });
    if (name == "live_lines")
      t.run = [work](const std::string& in) { return run_live_lines(work, in); };
    else
      t.run = run_live_socket;
  } else if (name == "checkpoint") {
    auto state = std::make_shared<CheckpointState>();
    t.seeds = {make_checkpoint(env, state.get())};
    t.repair = repair_checkpoint;
    t.run = [state](const std::string& in) {
      spit(state->path, in);
      return state->horde->restore(state->path).ok();
    };
    t.state = state;
  } else {
    throw std::invalid_argument("no fuzz target " + name);
  }
  if (t.seeds.empty()) throw std::runtime_error("fuzz target " + name + " has no seeds");
  return t;
}

// ---- the driver -----------------------------------------------------------------

namespace {

// What a signal handler or the watchdog needs to report the case at hand:
// fixed storage, written before each input runs.
struct Current {
  const char* data = nullptr;
  std::size_t size = 0;
  std::atomic<std::int64_t> started_ns{0};  // 0: no input running
  std::atomic<bool> done{false};
  char header[256] = {};  // "target T seed S case " for messages
  char path[1024] = {};   // where the input is saved
  std::uint64_t case_index = 0;
};
Current g_current;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

void write_str(const char* s) {
  const ssize_t n = ::write(STDERR_FILENO, s, std::strlen(s));
  (void)n;
}

// Saves the current input and says where: only async-signal-safe calls.
void save_current(const char* what) {
  char number[32];
  int len = 0;
  std::uint64_t c = g_current.case_index;
  do {
    number[len++] = static_cast<char>('0' + c % 10);
    c /= 10;
  } while (c > 0 && len < 31);
  std::reverse(number, number + len);
  number[len] = '\0';
  write_str("\nhorde_fuzz: ");
  write_str(what);
  write_str(": ");
  write_str(g_current.header);
  write_str(number);
  write_str("; the input is saved in ");
  write_str(g_current.path);
  write_str("\n");
  const int fd = ::open(g_current.path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd >= 0) {
    std::size_t off = 0;
    while (off < g_current.size) {
      const ssize_t w = ::write(fd, g_current.data + off, g_current.size - off);
      if (w <= 0) break;
      off += static_cast<std::size_t>(w);
    }
    ::close(fd);
  }
}

void on_fatal_signal(int sig) {
  if (g_current.data != nullptr) save_current("crash");
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void install_handlers() {
  // AddressSanitizer reports SIGSEGV itself and then aborts: SIGABRT saves
  // the input.
#if !defined(__SANITIZE_ADDRESS__)
  ::signal(SIGSEGV, on_fatal_signal);
#endif
  for (int sig : {SIGABRT, SIGBUS, SIGFPE, SIGILL}) ::signal(sig, on_fatal_signal);
}

}  // namespace

std::string run_one(const Target& target, const std::string& input) {
  try {
    target.run(input);
  } catch (const std::exception& e) {
    return fmt::format("exception: {}", e.what());
  } catch (...) {
    return "an exception that is not a std::exception";
  }
  return "";
}

Report fuzz(const Target& target, std::uint64_t seed, const Options& options,
            const Environment& env) {
  const std::string save_dir = options.save_dir.empty() ? env.work_dir : options.save_dir;
  std::snprintf(g_current.header, sizeof g_current.header, "target %s seed %llu case ",
                target.name.c_str(), static_cast<unsigned long long>(seed));
  std::snprintf(g_current.path, sizeof g_current.path, "%s/fuzz-%s-seed%llu.input",
                save_dir.c_str(), target.name.c_str(), static_cast<unsigned long long>(seed));
  install_handlers();
  g_current.done = false;
  const auto deadline_ns = static_cast<std::int64_t>(options.deadline_s * 1e9);
  std::thread watchdog([deadline_ns] {
    while (!g_current.done.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const std::int64_t started = g_current.started_ns.load();
      if (started != 0 && now_ns() - started > deadline_ns) {
        save_current("hang (an input ran past its deadline)");
        std::_Exit(3);
      }
    }
  });

  Report report;
  Mutator mutator(seed);
  std::vector<std::string> pool = target.seeds;
  constexpr std::size_t kMaxPool = 256;
  const auto start = Clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  for (std::uint64_t i = 0; elapsed() < options.seconds; ++i) {
    // The seeds unchanged first, then mutants of the pool.
    std::string input;
    if (i < target.seeds.size()) {
      input = target.seeds[i];
    } else {
      const std::string& a = pool[mutator.next() % pool.size()];
      const std::string& b = pool[mutator.next() % pool.size()];
      input = mutator.mutate(a, b, options.max_size);
      if (target.repair) target.repair(input);
    }
    g_current.data = input.data();
    g_current.size = input.size();
    g_current.case_index = i;
    g_current.started_ns = now_ns();
    bool accepted = false;
    std::string failure;
    try {
      accepted = target.run(input);
    } catch (const std::exception& e) {
      failure = fmt::format("an exception escaped: {}", e.what());
    } catch (...) {
      failure = "an exception escaped (not a std::exception)";
    }
    const double took = static_cast<double>(now_ns() - g_current.started_ns.load()) * 1e-9;
    g_current.started_ns = 0;
    if (took > report.slowest_s) {
      report.slowest_s = took;
      report.slowest_input = input;
    }
    ++report.cases;
    if (!failure.empty()) {
      save_current("failure");
      ++report.failures;
      if (report.message.empty())
        report.message = fmt::format("{} seed {} case {}: {}; the input is saved in {}",
                                     target.name, seed, i, failure, g_current.path);
    }
    if (accepted) {
      ++report.accepted;
      if (i >= target.seeds.size() && input.size() < (64u << 10) &&
          kMaxPool > target.seeds.size()) {
        if (pool.size() < kMaxPool)
          pool.push_back(std::move(input));
        else
          pool[target.seeds.size() + mutator.next() % (kMaxPool - target.seeds.size())] =
              std::move(input);
      }
    }
    g_current.data = nullptr;
  }
  report.seconds = elapsed();
  g_current.done = true;
  watchdog.join();
  return report;
}

}  // namespace horde::fuzz
