#include "horde/streams/transition_log.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <istream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "horde/streams/json_line.h"

namespace horde::cli {

using nlohmann::json;

SparseView TransitionLog::view(const LoggedVector& v) const {
  SparseView out;
  out.indices = std::span<const FeatureIndex>(indices_.data() + v.index_begin, v.size);
  if (!v.binary) out.values = std::span<const double>(values_.data() + v.value_begin, v.size);
  return out;
}

namespace {

constexpr std::string_view kFields[] = {"x",  "xp", "r", "gamma",  "rho",
                                        "pi", "mu", "z", "lambda", "interest"};

// A short rendering of a JSON value for messages.
std::string show(const json& v) {
  std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

}  // namespace

// Reads and validates one line at a time, appending to a TransitionLog.
class TransitionLogReader {
 public:
  TransitionLogReader(std::string_view name, const TransitionLogOptions& options)
      : name_(name), options_(options) {}

  Status read(std::istream& in, TransitionLog* log) {
    log_ = log;
    std::string text;
    for (;;) {
      std::size_t length = 0;
      const LineRead got = read_bounded_line(in, kTransitionLogLimits.max_bytes, &text, &length);
      if (got == LineRead::kEnd) return Status::Ok();
      if (got == LineRead::kError)
        return Status::IOError(fmt::format("{}: cannot read after line {}", name_, line_));
      ++line_;
      if (got == LineRead::kTooLong)
        return error(fmt::format("the line is {} bytes long, longer than the limit of {} bytes: {}",
                                 length, kTransitionLogLimits.max_bytes, quote_excerpt(text)));
      if (line_ == 1 && text.starts_with("\xEF\xBB\xBF")) text.erase(0, 3);  // UTF-8 BOM
      if (text.find_first_not_of(" \t\r\n") == std::string::npos) continue;
      if (Status s = read_line(text); !s.ok()) return s;
    }
  }

 private:
  Status error(std::string_view message) const {
    return Status::InvalidArgument(fmt::format("{}:{}: {}", name_, line_, message));
  }
  Status field_error(std::string_view field, std::string_view message) const {
    return error(fmt::format("field \"{}\": {}", field, message));
  }

  // A required or optional number; must be finite.
  Status number(const json& obj, std::string_view field, std::optional<double>* out) const {
    const auto it = obj.find(field);
    if (it == obj.end()) {
      out->reset();
      return Status::Ok();
    }
    if (!it->is_number())
      return field_error(field,
                         fmt::format("expected a number, got {} ({})", show(*it), it->type_name()));
    const double v = it->get<double>();
    if (!std::isfinite(v)) return field_error(field, "expected a finite number");
    *out = v;
    return Status::Ok();
  }

  Status required_number(const json& obj, std::string_view field, double* out) const {
    std::optional<double> v;
    if (Status s = number(obj, field, &v); !s.ok()) return s;
    if (!v) return field_error(field, "missing: every line needs this field");
    *out = *v;
    return Status::Ok();
  }

  Status in_unit_interval(std::string_view field, double v, std::string_view what) const {
    if (v >= 0.0 && v <= 1.0) return Status::Ok();
    return field_error(
        field, fmt::format("{} = {} is out of range: expected a number in [0, 1]", what, v));
  }

  // One feature index: `where` names it in messages, e.g. x[2] or x[2][0].
  Status index(const json& v, std::string_view field, std::string_view where,
               FeatureIndex* out) const {
    constexpr FeatureIndex kMax = std::numeric_limits<FeatureIndex>::max() - 1;
    if (!v.is_number_integer())
      return field_error(field, fmt::format("{} is {}: expected a feature index, a non-negative "
                                            "integer",
                                            where, show(v)));
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() > kMax)
      return field_error(field, fmt::format("{} is {}: out of range: a feature index is an "
                                            "integer in [0, {}]",
                                            where, show(v), kMax));
    const std::uint64_t i = v.get<std::uint64_t>();
    if (options_.n_features != 0 && i >= options_.n_features)
      return field_error(field, fmt::format("{}: feature index {} is out of range: --features "
                                            "is {}, so indices must be below {}",
                                            where, i, options_.n_features, options_.n_features));
    *out = static_cast<FeatureIndex>(i);
    return Status::Ok();
  }

  Status features(const json& obj, std::string_view field, LoggedVector* out) {
    const auto it = obj.find(field);
    if (it == obj.end()) return field_error(field, "missing: every line needs this field");
    const json& a = *it;
    constexpr std::string_view kExpected = "expected an array of indices or [index, value] pairs";
    if (!a.is_array()) return field_error(field, fmt::format("{}, got {}", kExpected, show(a)));
    out->index_begin = log_->indices_.size();
    out->value_begin = log_->values_.size();
    out->size = static_cast<std::uint32_t>(a.size());
    out->binary = a.empty() || !a.front().is_array();
    for (std::size_t k = 0; k < a.size(); ++k) {
      const json& e = a[k];
      const std::string where = fmt::format("{}[{}]", field, k);
      FeatureIndex i = 0;
      if (out->binary) {
        if (e.is_array())
          return field_error(field, fmt::format("{}: {} is a pair but {}[0] is an index (the two "
                                                "forms cannot be mixed)",
                                                kExpected, where, field));
        if (Status s = index(e, field, where, &i); !s.ok()) return s;
      } else {
        if (!e.is_array() || e.size() != 2)
          return field_error(field, fmt::format("{}: {} is {}, not an [index, value] pair",
                                                kExpected, where, show(e)));
        if (Status s = index(e[0], field, where + "[0]", &i); !s.ok()) return s;
        if (!e[1].is_number())
          return field_error(field, fmt::format("{}[1] is {}: expected a number (the feature's "
                                                "value)",
                                                where, show(e[1])));
        const double x = e[1].get<double>();
        if (!std::isfinite(x))
          return field_error(field, fmt::format("{}[1]: expected a finite number", where));
        log_->values_.push_back(x);
      }
      log_->indices_.push_back(i);
      log_->extent_ = std::max<std::size_t>(log_->extent_, std::size_t{i} + 1);
    }
    // Indices of one vector are distinct (sparse_vector.h).
    scratch_.assign(log_->indices_.begin() + static_cast<std::ptrdiff_t>(out->index_begin),
                    log_->indices_.end());
    std::sort(scratch_.begin(), scratch_.end());
    const auto dup = std::adjacent_find(scratch_.begin(), scratch_.end());
    if (dup != scratch_.end())
      return field_error(field, fmt::format("feature index {} is listed twice", *dup));
    return Status::Ok();
  }

  Status read_line(const std::string& text) {
    json obj;
    std::string field;
    if (Status st = parse_json_line(text, kTransitionLogLimits, &obj, &field); !st.ok())
      return field.empty() ? error(st.message()) : field_error(field, st.message());
    if (!obj.is_object())
      return error(
          fmt::format("expected a JSON object with fields \"x\", \"xp\", \"r\", "
                      "\"gamma\" and \"rho\" (or \"pi\" and \"mu\"), got {}",
                      show(obj)));
    for (const auto& [key, value] : obj.items()) {
      if (std::find(std::begin(kFields), std::end(kFields), key) == std::end(kFields))
        return field_error(key,
                           "unknown field: expected only x, xp, r, gamma, rho, pi, mu, z, "
                           "lambda and interest");
    }
    LoggedStep s;
    s.line = line_;
    if (Status st = features(obj, "x", &s.x); !st.ok()) return st;
    if (Status st = features(obj, "xp", &s.xp); !st.ok()) return st;
    if (Status st = required_number(obj, "r", &s.r); !st.ok()) return st;
    if (Status st = required_number(obj, "gamma", &s.gamma); !st.ok()) return st;
    if (Status st = in_unit_interval("gamma", s.gamma, "gamma"); !st.ok()) return st;

    std::optional<double> rho, pi, mu, z, lambda, interest;
    if (Status st = number(obj, "rho", &rho); !st.ok()) return st;
    if (Status st = number(obj, "pi", &pi); !st.ok()) return st;
    if (Status st = number(obj, "mu", &mu); !st.ok()) return st;
    if (rho && (pi || mu))
      return field_error("rho", "give either \"rho\" or \"pi\" and \"mu\", not both");
    if (!rho && !pi && !mu) {
      if (options_.require_pi_mu)
        return field_error("pi", fmt::format("missing: algorithm {} needs \"pi\" and \"mu\" "
                                             "on every line",
                                             options_.algorithm));
      return field_error("rho", "missing: every line needs \"rho\", or \"pi\" and \"mu\"");
    }
    if (rho) {
      if (options_.require_pi_mu)
        return field_error("pi", fmt::format("missing: algorithm {} needs \"pi\" and \"mu\" on "
                                             "every line, not \"rho\"",
                                             options_.algorithm));
      if (*rho < 0.0)
        return field_error("rho",
                           fmt::format("rho = {} is out of range: expected a number >= 0", *rho));
      s.rho = *rho;
    } else {
      if (!pi) return field_error("pi", "missing: \"mu\" is given, so \"pi\" is needed too");
      if (!mu) return field_error("mu", "missing: \"pi\" is given, so \"mu\" is needed too");
      if (Status st = in_unit_interval("pi", *pi, "pi"); !st.ok()) return st;
      if (Status st = in_unit_interval("mu", *mu, "mu"); !st.ok()) return st;
      if (*mu == 0.0)
        return field_error("mu",
                           "mu = 0: the behaviour policy cannot have taken an action "
                           "it never takes (expected a number in (0, 1])");
      s.pi = *pi;
      s.mu = *mu;
      s.rho = *pi / *mu;
    }

    if (Status st = number(obj, "z", &z); !st.ok()) return st;
    if (Status st = number(obj, "lambda", &lambda); !st.ok()) return st;
    if (Status st = number(obj, "interest", &interest); !st.ok()) return st;
    s.z = z.value_or(0.0);
    s.lambda = lambda.value_or(options_.lambda);
    if (lambda)
      if (Status st = in_unit_interval("lambda", s.lambda, "lambda"); !st.ok()) return st;
    s.interest = interest.value_or(1.0);
    if (s.interest < 0.0)
      return field_error("interest", fmt::format("interest = {} is out of range: expected a "
                                                 "number >= 0",
                                                 s.interest));
    log_->steps_.push_back(s);
    return Status::Ok();
  }

  std::string_view name_;
  const TransitionLogOptions& options_;
  TransitionLog* log_ = nullptr;
  std::size_t line_ = 0;
  std::vector<FeatureIndex> scratch_;
};

Result<TransitionLog> read_transition_log(std::istream& in, std::string_view input_name,
                                          const TransitionLogOptions& options) {
  TransitionLog log;
  TransitionLogReader reader(input_name, options);
  if (Status s = reader.read(in, &log); !s.ok()) return s;
  return log;
}

}  // namespace horde::cli
