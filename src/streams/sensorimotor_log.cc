#include "horde/streams/sensorimotor_log.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <system_error>
#include <unordered_map>
#include <utility>

#include "horde/streams/json_line.h"

namespace horde {

namespace {

constexpr std::string_view kTime = "time";
constexpr std::string_view kAction = "action";
constexpr std::string_view kB = "b";
constexpr std::string_view kBPrefix = "b_";
constexpr double kSumTolerance = 1e-6;
constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

bool is_blank(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

bool starts_with_b_prefix(std::string_view name) { return name.starts_with(kBPrefix); }

bool reserved(std::string_view name) {
  return name == kTime || name == kAction || name == kB || starts_with_b_prefix(name);
}

// A cell's text for a message: quoted, and cut short when long.
std::string show(std::string_view s) {
  constexpr std::size_t kMax = 40;
  if (s.size() > kMax) return fmt::format("\"{}...\"", s.substr(0, kMax - 3));
  return fmt::format("\"{}\"", s);
}

enum class Number { kFinite, kNonFinite, kEmpty, kBad, kOutOfRange };

// Parses a whole cell, less blanks around it, as a decimal number
// (std::from_chars, general format, with an optional leading '+'). `nan`, `inf` and `infinity` in
// any case are kNonFinite; a magnitude a double cannot hold is kOutOfRange.
Number parse_number(std::string_view s, double& out) {
  s = trim(s);  // a quoted cell keeps its blanks
  if (s.empty()) return Number::kEmpty;
  std::string_view digits = s;
  if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-' && digits[1] != '+')
    digits.remove_prefix(1);
  const char* end = digits.data() + digits.size();
  const auto [ptr, ec] = std::from_chars(digits.data(), end, out, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) return Number::kOutOfRange;
  if (ec != std::errc() || ptr != end) return Number::kBad;
  return std::isfinite(out) ? Number::kFinite : Number::kNonFinite;
}

// Parses a whole cell, less blanks around it, as a non-negative decimal
// integer (digits only).
bool parse_index(std::string_view s, std::size_t& out) {
  s = trim(s);
  if (s.empty() || s.front() < '0' || s.front() > '9') return false;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && ptr == end;
}

// The shortest text that std::from_chars reads back to exactly `v`.
void append_number(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  assert(ec == std::errc());
  out.append(buf, ptr);
}

// Whether a CSV field must be quoted to read back as itself.
bool needs_quotes(std::string_view s) {
  return s.empty() || s.find_first_of(",\"") != std::string_view::npos || is_blank(s.front()) ||
         is_blank(s.back());
}

void append_field(std::string& out, std::string_view s) {
  if (!needs_quotes(s)) {
    out += s;
    return;
  }
  out += '"';
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

// Checks a list of names given by the caller (action or sensor names).
Status check_names(const std::vector<std::string>& names, std::string_view what) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i].empty()) return Status::InvalidArgument(fmt::format("{} {} is empty", what, i));
    if (names[i].find_first_of("\r\n") != std::string::npos)
      return Status::InvalidArgument(fmt::format("{} {} holds a line break", what, i));
    for (std::size_t j = 0; j < i; ++j)
      if (names[j] == names[i])
        return Status::InvalidArgument(
            fmt::format("{} {} and {} are both named {}", what, j, i, show(names[i])));
  }
  return Status::Ok();
}

// The number of actions the options describe; 0 when they do not say.
Result<std::size_t> count_actions(const std::vector<std::string>& names, std::size_t n_actions) {
  if (Status s = check_names(names, "action"); !s.ok()) return s;
  if (!names.empty() && n_actions != 0 && n_actions != names.size())
    return Status::InvalidArgument(
        fmt::format("{} action names given for {} actions", names.size(), n_actions));
  return names.empty() ? n_actions : names.size();
}

}  // namespace

// ---- reader -------------------------------------------------------------------

Result<SensorimotorLogReader> SensorimotorLogReader::open(const std::string& path,
                                                          std::vector<std::string> action_names) {
  return open(path, SensorimotorLogOptions{.action_names = std::move(action_names)});
}

Result<SensorimotorLogReader> SensorimotorLogReader::open(const std::string& path,
                                                          SensorimotorLogOptions options) {
  SensorimotorLogReader r;
  r.path_ = path;
  r.in_.open(path, std::ios::in | std::ios::binary);
  if (!r.in_.is_open())
    return Status::IOError(fmt::format("{}: cannot open: {}", path, std::strerror(errno)));
  if (Status s = r.read_header(std::move(options)); !s.ok()) return s;
  return r;
}

std::string SensorimotorLogReader::where(std::size_t column) const {
  if (column < header_.size())
    return fmt::format("{}:{}: column {} ({}): ", path_, line_number_, show(header_[column]),
                       column + 1);
  return fmt::format("{}:{}: column {}: ", path_, line_number_, column + 1);
}

Result<bool> SensorimotorLogReader::advance() {
  // A line is held whole to be split: one without a '\n' for gigabytes must
  // not be (docs/sensorimotor-log.md, "Encoding").
  constexpr std::size_t kMaxLine = std::size_t{16} << 20;
  for (;;) {
    std::size_t length = 0;
    const LineRead got = read_bounded_line(in_, kMaxLine, &line_, &length);
    if (got == LineRead::kEnd) return false;
    if (got == LineRead::kError) break;
    ++line_number_;
    if (got == LineRead::kTooLong)
      return Status::Corruption(
          fmt::format("{}:{}: the line is {} bytes long, longer than the "
                      "limit of {} bytes",
                      path_, line_number_, length, kMaxLine));
    if (!line_.empty() && line_.back() == '\r') line_.pop_back();
    if (line_number_ == 1 && line_.starts_with("\xEF\xBB\xBF")) line_.erase(0, 3);
    if (std::all_of(line_.begin(), line_.end(), is_blank)) continue;
    return true;
  }
  return Status::IOError(fmt::format("{}:{}: read error", path_, line_number_ + 1));
}

Status SensorimotorLogReader::split() {
  cells_.clear();
  char* data = line_.data();
  const std::size_t n = line_.size();
  std::size_t i = 0;
  for (;;) {
    const std::size_t column = cells_.size();
    while (i < n && is_blank(data[i])) ++i;
    if (i < n && data[i] == '"') {
      // RFC 4180 quoted field: "" stands for ", anything else is literal. The
      // unescaped text is never longer, so it is written over the raw text.
      const std::size_t begin = i;
      std::size_t out = i;
      bool closed = false;
      for (++i; i < n;) {
        if (data[i] == '"') {
          if (i + 1 < n && data[i + 1] == '"') {
            data[out++] = '"';
            i += 2;
            continue;
          }
          closed = true;
          ++i;
          break;
        }
        data[out++] = data[i++];
      }
      if (!closed)
        return Status::Corruption(where(column) +
                                  "unterminated quoted field (a quoted field may not span lines)");
      cells_.emplace_back(data + begin, out - begin);
      while (i < n && is_blank(data[i])) ++i;
      if (i < n && data[i] != ',')
        return Status::Corruption(where(column) + "unexpected text after a closing quote");
    } else {
      const std::size_t begin = i;
      while (i < n && data[i] != ',') {
        if (data[i] == '"')
          return Status::Corruption(where(column) +
                                    "a quote inside an unquoted field (quote the whole field, "
                                    "doubling the quotes inside)");
        ++i;
      }
      cells_.push_back(trim(std::string_view(data + begin, i - begin)));
    }
    if (i >= n) return Status::Ok();
    ++i;  // the ','
  }
}

Status SensorimotorLogReader::read_header(SensorimotorLogOptions options) {
  Result<std::size_t> n = count_actions(options.action_names, options.n_actions);
  if (!n.ok()) return n.status();
  n_actions_ = n.value();
  action_names_ = std::move(options.action_names);

  Result<bool> got = advance();
  if (!got.ok()) return got.status();
  if (!got.value())
    return Status::Corruption(fmt::format("{}:1: empty file: expected a header line", path_));
  if (Status s = split(); !s.ok()) return s;

  header_.assign(cells_.begin(), cells_.end());
  std::size_t time = kNone, action = kNone, b = kNone;
  std::vector<std::size_t> b_columns(n_actions_, kNone);
  std::size_t n_b_columns = 0;
  // Without a known action count, the column of b_<i> by index i. The indices
  // must run 0..n-1, so one at or past the number of columns leaves a gap.
  std::vector<std::size_t> b_indices;
  bool b_index_beyond = false;
  std::unordered_map<std::string_view, std::size_t> seen;  // name -> first column
  seen.reserve(header_.size());
  for (std::size_t c = 0; c < header_.size(); ++c) {
    const std::string& name = header_[c];
    if (name.empty())
      return Status::Corruption(
          fmt::format("{}:{}: column {}: empty column name", path_, line_number_, c + 1));
    if (const auto [it, fresh] = seen.emplace(name, c); !fresh)
      return Status::Corruption(fmt::format("{}duplicate column {} (also column {})", where(c),
                                            show(name), it->second + 1));
    if (name == kTime) {
      time = c;
    } else if (name == kAction) {
      action = c;
    } else if (name == kB) {
      b = c;
    } else if (starts_with_b_prefix(name)) {
      const std::string_view suffix = std::string_view(name).substr(kBPrefix.size());
      std::size_t a = kNone;
      if (!action_names_.empty()) {
        const auto it = std::find(action_names_.begin(), action_names_.end(), suffix);
        if (it == action_names_.end())
          return Status::Corruption(fmt::format("{}unknown action {} (actions: {})", where(c),
                                                show(suffix), join(action_names_)));
        a = static_cast<std::size_t>(it - action_names_.begin());
      } else if (!parse_index(suffix, a) || fmt::format("{}", a) != suffix) {
        return Status::Corruption(where(c) +
                                  "without action names, behaviour columns are b_0, b_1, ...");
      } else if (n_actions_ != 0 && a >= n_actions_) {
        return Status::Corruption(fmt::format(
            "{}action index {} out of range: there are {} actions", where(c), a, n_actions_));
      }
      if (n_actions_ != 0) {
        b_columns[a] = c;
      } else if (a < header_.size()) {
        if (a >= b_indices.size()) b_indices.resize(a + 1, kNone);
        b_indices[a] = c;
      } else {
        b_index_beyond = true;
      }
      ++n_b_columns;
    } else {
      sensor_columns_.push_back(c);
      sensors_.push_back(name);
    }
  }

  const std::string at = fmt::format("{}:{}: ", path_, line_number_);
  if (time == kNone) return Status::Corruption(at + "missing column \"time\"");
  if (action == kNone) return Status::Corruption(at + "missing column \"action\"");
  if (b == kNone && n_b_columns == 0)
    return Status::Corruption(at + "missing column \"b\" (or one column b_<action> per action)");
  if (b != kNone && n_b_columns != 0)
    return Status::Corruption(
        at + "both a column \"b\" and b_<action> columns: give one form, not both");
  time_column_ = time;
  action_column_ = action;
  b_column_ = b;
  has_distribution_ = n_b_columns != 0;
  if (has_distribution_) {
    if (n_actions_ == 0) {
      b_columns = std::move(b_indices);
      n_actions_ = b_columns.size();
    }
    for (std::size_t a = 0; a < n_actions_; ++a)
      if (b_columns[a] == kNone)
        return Status::Corruption(
            fmt::format("{}missing column \"b_{}\"", at,
                        action_names_.empty() ? fmt::format("{}", a) : action_names_[a]));
    if (b_index_beyond)
      return Status::Corruption(fmt::format("{}missing column \"b_{}\"", at, n_actions_));
    b_columns_ = std::move(b_columns);
  }
  missing_counts_.assign(sensors_.size(), 0);

  const std::size_t header_line = line_number_;
  got = advance();
  if (!got.ok()) return got.status();
  if (!got.value())
    return Status::Corruption(fmt::format("{}:{}: a header but no rows", path_, header_line));
  pending_ = true;
  return Status::Ok();
}

Result<bool> SensorimotorLogReader::next(SensorimotorRow& row) {
  if (row.sensors.size() != sensors_.size())
    return Status::InvalidArgument(
        fmt::format("{}: the row has room for {} sensors, the log has {}", path_,
                    row.sensors.size(), sensors_.size()));
  if (!row.distribution.empty() && (!has_distribution_ || row.distribution.size() != n_actions_))
    return Status::InvalidArgument(
        fmt::format("{}: the row has room for a distribution over {} actions, the log gives {}",
                    path_, row.distribution.size(), has_distribution_ ? n_actions_ : 0));
  if (!pending_) {
    if (in_.eof() || !in_.is_open()) return false;
    Result<bool> got = advance();
    if (!got.ok()) {
      in_.close();
      return got.status();
    }
    if (!got.value()) return false;
  }
  pending_ = false;
  // Every error below leaves the reader at its end.
  auto fail = [this](std::string message) -> Result<bool> {
    in_.close();
    return Status::Corruption(std::move(message));
  };

  if (Status s = split(); !s.ok()) return fail(s.message());
  if (cells_.size() != header_.size())
    return fail(fmt::format("{}:{}: expected {} columns (as in the header), got {}", path_,
                            line_number_, header_.size(), cells_.size()));

  // A number a required column must hold: finite and present.
  auto required = [this](std::size_t column, double& v) -> std::string {
    const std::string_view cell = cells_[column];
    switch (parse_number(cell, v)) {
      case Number::kFinite:
        return {};
      case Number::kEmpty:
        return where(column) + "missing value (required column)";
      case Number::kNonFinite:
        return where(column) + "expected a finite number, got " + show(cell);
      case Number::kOutOfRange:
        return where(column) + "number out of range, got " + show(cell);
      case Number::kBad:
        break;
    }
    return where(column) + "expected a number, got " + show(cell);
  };

  // time
  double time = 0.0;
  if (std::string e = required(time_column_, time); !e.empty()) return fail(std::move(e));
  if (rows_read_ > 0 && !(time > last_time_))
    return fail(fmt::format("{}expected a time after {} (times strictly increase), got {}",
                            where(time_column_), last_time_, time));

  // action
  const std::string_view action_cell = cells_[action_column_];
  std::size_t action = kNone;
  for (std::size_t a = 0; a < action_names_.size(); ++a)
    if (action_names_[a] == action_cell) {
      action = a;
      break;
    }
  if (action == kNone) {
    if (action_cell.empty()) return fail(where(action_column_) + "missing value (required column)");
    if (!parse_index(action_cell, action)) {
      if (!action_names_.empty())
        return fail(fmt::format("{}unknown action {} (actions: {})", where(action_column_),
                                show(action_cell), join(action_names_)));
      return fail(where(action_column_) +
                  "expected an action index (a non-negative integer), got " + show(action_cell));
    }
    if (n_actions_ != 0 && action >= n_actions_)
      return fail(fmt::format("{}action index {} out of range: there are {} actions",
                              where(action_column_), action, n_actions_));
  }

  // b(A_t|S_t), or the whole distribution b(.|S_t)
  double b = 0.0;
  if (!has_distribution_) {
    if (std::string e = required(b_column_, b); !e.empty()) return fail(std::move(e));
    if (!(b > 0.0 && b <= 1.0))
      return fail(fmt::format("{}expected a probability in (0, 1], got {}", where(b_column_),
                              show(cells_[b_column_])));
  } else {
    double sum = 0.0;
    for (std::size_t a = 0; a < n_actions_; ++a) {
      const std::size_t c = b_columns_[a];
      double p = 0.0;
      if (std::string e = required(c, p); !e.empty()) return fail(std::move(e));
      if (!(p >= 0.0 && p <= 1.0))
        return fail(
            fmt::format("{}expected a probability in [0, 1], got {}", where(c), show(cells_[c])));
      if (!row.distribution.empty()) row.distribution[a] = p;
      if (a == action) b = p;
      sum += p;
    }
    if (!(std::abs(sum - 1.0) <= kSumTolerance))
      return fail(
          fmt::format("{}:{}: behaviour distribution (columns b_...) sums to {}, "
                      "expected 1 within {}",
                      path_, line_number_, sum, kSumTolerance));
    if (!(b > 0.0))
      return fail(fmt::format("{}the behaviour took action {} with probability 0",
                              where(b_columns_[action]), show(action_cell)));
  }

  // sensors
  for (std::size_t i = 0; i < sensor_columns_.size(); ++i) {
    const std::size_t c = sensor_columns_[i];
    double v = 0.0;
    switch (parse_number(cells_[c], v)) {
      case Number::kFinite:
        break;
      case Number::kEmpty:
      case Number::kNonFinite:
        v = std::numeric_limits<double>::quiet_NaN();
        break;
      case Number::kOutOfRange:
        return fail(where(c) + "number out of range, got " + show(cells_[c]));
      case Number::kBad:
        return fail(where(c) + "expected a number, got " + show(cells_[c]));
    }
    row.sensors[i] = v;
  }

  std::size_t n_missing = 0;
  for (std::size_t i = 0; i < row.sensors.size(); ++i) {
    if (std::isnan(row.sensors[i])) {
      ++missing_counts_[i];
      ++n_missing;
    }
  }
  missing_total_ += n_missing;
  row.time = time;
  row.action = action;
  row.b = b;
  row.line = line_number_;
  row.n_missing = n_missing;
  last_time_ = time;
  ++rows_read_;
  return true;
}

// ---- writer -------------------------------------------------------------------

Result<SensorimotorLogWriter> SensorimotorLogWriter::create(const std::string& path,
                                                            std::vector<std::string> sensors,
                                                            SensorimotorLogWriterOptions options) {
  if (Status s = check_names(sensors, "sensor"); !s.ok()) return s;
  for (const std::string& name : sensors)
    if (reserved(name))
      return Status::InvalidArgument(
          fmt::format("sensor {}: the names time, action, b and b_... are reserved", show(name)));
  Result<std::size_t> n = count_actions(options.action_names, options.n_actions);
  if (!n.ok()) return n.status();
  options.n_actions = n.value();
  if (options.distribution && options.n_actions == 0)
    return Status::InvalidArgument("writing the distribution needs the number of actions");

  SensorimotorLogWriter w;
  w.path_ = path;
  w.n_sensors_ = sensors.size();
  w.options_ = std::move(options);
  w.out_.open(path, std::ios::out | std::ios::trunc | std::ios::binary);
  if (!w.out_.is_open())
    return Status::IOError(fmt::format("{}: cannot create: {}", path, std::strerror(errno)));

  std::string& h = w.buffer_;
  h += kTime;
  h += ',';
  h += kAction;
  if (!w.options_.distribution) {
    h += ',';
    h += kB;
  } else {
    for (std::size_t a = 0; a < w.options_.n_actions; ++a) {
      h += ',';
      append_field(
          h, fmt::format("b_{}", w.options_.action_names.empty() ? fmt::format("{}", a)
                                                                 : w.options_.action_names[a]));
    }
  }
  for (const std::string& name : sensors) {
    h += ',';
    append_field(h, name);
  }
  h += '\n';
  w.out_.write(h.data(), static_cast<std::streamsize>(h.size()));
  if (!w.out_) return Status::IOError(fmt::format("{}: write failed", path));
  return w;
}

Status SensorimotorLogWriter::write(const SensorimotorRow& row) {
  if (!out_.is_open()) return Status::IOError(fmt::format("{}: write after close", path_));
  const std::size_t n_actions = options_.n_actions;
  auto at = [this] { return fmt::format("{}: row {}: ", path_, rows_written_ + 1); };
  if (row.sensors.size() != n_sensors_)
    return Status::InvalidArgument(
        fmt::format("{}{} sensor values for {} sensors", at(), row.sensors.size(), n_sensors_));
  if (!std::isfinite(row.time) || (rows_written_ > 0 && !(row.time > last_time_)))
    return Status::InvalidArgument(fmt::format(
        "{}time {} is not finite or not after the last row's {}", at(), row.time, last_time_));
  if (n_actions != 0 && row.action >= n_actions)
    return Status::InvalidArgument(fmt::format(
        "{}action index {} out of range: there are {} actions", at(), row.action, n_actions));
  if (!options_.distribution) {
    if (!(row.b > 0.0 && row.b <= 1.0))
      return Status::InvalidArgument(fmt::format("{}b = {} is not in (0, 1]", at(), row.b));
  } else {
    if (row.distribution.size() != n_actions)
      return Status::InvalidArgument(fmt::format("{}a distribution over {} actions, expected {}",
                                                 at(), row.distribution.size(), n_actions));
    double sum = 0.0;
    for (double p : row.distribution) {
      if (!(p >= 0.0 && p <= 1.0))
        return Status::InvalidArgument(fmt::format("{}probability {} is not in [0, 1]", at(), p));
      sum += p;
    }
    if (!(std::abs(sum - 1.0) <= kSumTolerance))
      return Status::InvalidArgument(fmt::format("{}the distribution sums to {}", at(), sum));
    if (!(row.distribution[row.action] > 0.0))
      return Status::InvalidArgument(fmt::format("{}the action taken has probability 0", at()));
  }

  std::string& line = buffer_;
  line.clear();
  append_number(line, row.time);
  line += ',';
  if (options_.action_names.empty())
    fmt::format_to(std::back_inserter(line), "{}", row.action);
  else
    append_field(line, options_.action_names[row.action]);
  if (!options_.distribution) {
    line += ',';
    append_number(line, row.b);
  } else {
    for (double p : row.distribution) {
      line += ',';
      append_number(line, p);
    }
  }
  for (double v : row.sensors) {
    line += ',';
    append_number(line, v);
  }
  line += '\n';
  out_.write(line.data(), static_cast<std::streamsize>(line.size()));
  if (!out_) return Status::IOError(fmt::format("{}: write failed", path_));
  last_time_ = row.time;
  ++rows_written_;
  return Status::Ok();
}

Status SensorimotorLogWriter::close() {
  if (!out_.is_open()) return Status::Ok();
  out_.close();
  if (out_.fail()) return Status::IOError(fmt::format("{}: close failed", path_));
  return Status::Ok();
}

}  // namespace horde
