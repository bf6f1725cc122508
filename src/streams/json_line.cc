#include "horde/streams/json_line.h"

#include <fmt/format.h>

#include <istream>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

namespace horde {

using nlohmann::json;

namespace {

// At most `max` bytes of `s`, then "... (N more bytes)" when cut.
std::string cut(std::string_view s, std::size_t max) {
  if (s.size() <= max) return std::string(s);
  // Do not end inside a UTF-8 sequence: back up over continuation bytes.
  std::size_t n = max;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return fmt::format("{}... ({} more bytes)", s.substr(0, n), s.size() - n);
}

const char* control_name(unsigned char c) {
  switch (c) {
    case 0x00:
      return " (NUL)";
    case 0x0A:
      return " (line feed)";
    case 0x1B:
      return " (escape)";
    default:
      return "";
  }
}

// The text of a nlohmann exception without its "[json.exception...] parse
// error at line 1, column N: " prefix (a line is always "line 1" to it).
std::string strip_json_prefix(const std::string& what) {
  std::size_t p = what.find("column ");
  if (p != std::string::npos) {
    p = what.find(": ", p);
    if (p != std::string::npos) return what.substr(p + 2);
  }
  p = what.find("] ");
  return p == std::string::npos ? what : what.substr(p + 2);
}

// A SAX handler run on a line that failed to parse, to find the top-level
// field whose value was being read when the parser gave up. The line has
// passed the scan, so its depth is bounded.
class FieldFinder final : public nlohmann::json_sax<json> {
 public:
  bool null() override { return scalar(); }
  bool boolean(bool) override { return scalar(); }
  bool number_integer(number_integer_t) override { return scalar(); }
  bool number_unsigned(number_unsigned_t) override { return scalar(); }
  bool number_float(number_float_t, const string_t&) override { return scalar(); }
  bool string(string_t&) override { return scalar(); }
  bool binary(binary_t&) override { return scalar(); }
  bool start_object(std::size_t) override { return open(); }
  bool key(string_t& k) override {
    if (depth_ == 1) {
      key_ = k;
      in_value_ = true;
    }
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t) override { return open(); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& ex) override {
    position_ = position;
    message_ = strip_json_prefix(ex.what());
    overflow_ = ex.id == 406;
    return false;
  }

  // The field being read at the error, if the error was inside a value.
  std::optional<std::string> field() const {
    if (in_value_ && !key_.empty()) return key_;
    return std::nullopt;
  }
  std::size_t position() const { return position_; }
  const std::string& message() const { return message_; }
  bool overflow() const { return overflow_; }

 private:
  // A value at depth 1 that has been read completely ends the field.
  bool scalar() {
    if (depth_ == 1) in_value_ = false;
    return true;
  }
  bool open() {
    ++depth_;
    return true;
  }
  bool close() {
    if (--depth_ == 1) in_value_ = false;
    return true;
  }

  int depth_ = 0;
  std::string key_;
  bool in_value_ = false;
  std::size_t position_ = 0;
  std::string message_;
  bool overflow_ = false;
};

bool is_number_char(char c) {
  return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E';
}

// One pass over the bytes before nlohmann sees them: the limits of the
// header, with the key whose value breaks one.
class Scanner {
 public:
  explicit Scanner(const JsonLineLimits& limits) : limits_(limits) {}

  // "" when the text is within the limits, else what is wrong.
  std::string scan(std::string_view t) {
    bool in_string = false;
    std::size_t string_begin = 0;
    std::string_view last_string;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const auto c = static_cast<unsigned char>(t[i]);
      if (c < 0x20 && c != '\t' && c != '\r' && !(c == '\n' && !in_string))
        return fmt::format(
            "control byte 0x{:02X}{} at column {}: a line of JSON holds none (inside a string "
            "write it as \\u{:04X})",
            c, control_name(c), i + 1, c);
      if (in_string) {
        if (c == '\\') {
          ++i;
        } else if (c == '"') {
          in_string = false;
          last_string = t.substr(string_begin, i - string_begin);
        }
        continue;
      }
      switch (c) {
        case '"':
          in_string = true;
          string_begin = i + 1;
          break;
        case ':':
          if (!keys_.empty()) keys_.back() = last_string;
          break;
        case '[':
        case '{':
          keys_.emplace_back();
          if (keys_.size() > limits_.max_depth)
            return fmt::format(
                "nested deeper than {} levels at column {}: arrays and objects may hold one "
                "another at most {} deep",
                limits_.max_depth, i + 1, limits_.max_depth);
          break;
        case ']':
        case '}':
          if (!keys_.empty()) keys_.pop_back();
          break;
        default:
          if (c == '-' || (c >= '0' && c <= '9')) {
            std::size_t end = i;
            while (end < t.size() && is_number_char(t[end])) ++end;
            if (std::string bad = check_number(t.substr(i, end - i), i); !bad.empty()) return bad;
            i = end - 1;
          }
          break;
      }
    }
    return {};
  }

  // The top-level key whose value holds the problem, and the innermost one.
  std::string_view top_key() const { return keys_.empty() ? std::string_view() : keys_.front(); }
  std::string_view inner_key() const {
    for (auto it = keys_.rbegin(); it != keys_.rend(); ++it)
      if (!it->empty()) return *it;
    return {};
  }

 private:
  std::string check_number(std::string_view token, std::size_t at) const {
    if (!limits_.exact_integers) return {};
    if (token.find_first_of(".eE") != std::string_view::npos) return {};
    std::string_view digits = token;
    if (digits.starts_with('-')) digits.remove_prefix(1);
    constexpr std::string_view kLimit = "9007199254740992";  // 2^53
    if (digits.find_first_not_of("0123456789") != std::string_view::npos) return {};
    while (digits.size() > 1 && digits.front() == '0') digits.remove_prefix(1);
    if (digits.size() < kLimit.size() || (digits.size() == kLimit.size() && digits <= kLimit))
      return {};
    return fmt::format(
        "the integer {} at column {} is beyond 2^53 = 9007199254740992 in magnitude: a double "
        "cannot hold it exactly",
        cut(token, 40), at + 1);
  }

  const JsonLineLimits& limits_;
  std::vector<std::string_view> keys_;  // per open array or object, the key being read in it
};

}  // namespace

std::string quote_excerpt(std::string_view text, std::size_t max) {
  const std::size_t n = std::min(text.size(), max);
  std::string_view head = text.substr(0, n);
  if (n < text.size())
    while (!head.empty() && (static_cast<unsigned char>(text[head.size()]) & 0xC0) == 0x80)
      head.remove_suffix(1);
  std::string out = json(std::string(head)).dump(-1, ' ', false, json::error_handler_t::replace);
  if (head.size() < text.size())
    out += fmt::format("... ({} more bytes)", text.size() - head.size());
  return out;
}

std::string dump_excerpt(const json& value, std::size_t max) {
  return cut(value.dump(-1, ' ', false, json::error_handler_t::replace), max);
}

Status parse_json_line(std::string_view text, const JsonLineLimits& limits, json* out,
                       std::string* field) {
  const auto refuse = [&](std::string_view top, std::string_view inner, const std::string& what) {
    if (field != nullptr) {
      *field = std::string(top);
      return Status::InvalidArgument(what);
    }
    if (inner.empty()) return Status::InvalidArgument(what);
    return Status::InvalidArgument(fmt::format("field \"{}\": {}", cut(inner, 200), what));
  };
  if (field != nullptr) field->clear();
  if (text.size() > limits.max_bytes)
    return refuse({}, {},
                  fmt::format("the line is {} bytes long, longer than the limit of {} "
                              "bytes: {}",
                              text.size(), limits.max_bytes, quote_excerpt(text)));
  Scanner scanner(limits);
  if (std::string bad = scanner.scan(text); !bad.empty())
    return refuse(scanner.top_key(), scanner.inner_key(), bad);

  *out = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (!out->is_discarded()) return Status::Ok();
  FieldFinder finder;
  json::sax_parse(text.begin(), text.end(), &finder);
  const std::string key = finder.field().value_or("");
  const std::string message = cut(finder.message(), 200);
  if (finder.overflow())
    return refuse(key, key,
                  fmt::format("{}: expected a finite number (a JSON number this large is "
                              "infinite in double precision)",
                              message));
  return refuse(key, key,
                fmt::format("malformed JSON at column {}: {}", finder.position(), message));
}

LineRead read_bounded_line(std::istream& in, std::size_t max_bytes, std::string* line,
                           std::size_t* length) {
  constexpr std::streamsize kChunk = 64 * 1024;
  char buf[kChunk];
  line->clear();
  std::size_t total = 0;
  for (bool first = true;; first = false) {
    in.getline(buf, kChunk);
    if (in.bad()) return LineRead::kError;
    auto n = static_cast<std::size_t>(in.gcount());
    const bool ended = in.eof();
    // The buffer filled before a '\n': the line goes on.
    const bool more = in.fail() && !ended;
    if (!more && !ended) --n;  // getline counted the '\n' it consumed
    if (ended && n == 0 && first) return LineRead::kEnd;
    if (line->size() < max_bytes) line->append(buf, std::min(n, max_bytes - line->size()));
    total += n;
    if (more) {
      in.clear();
      continue;
    }
    if (ended) in.clear(std::ios::eofbit);  // the next call sees the end
    *length = total;
    return total > max_bytes ? LineRead::kTooLong : LineRead::kLine;
  }
}

}  // namespace horde
