// What the run layer's tests share: a small horde file, a scripted stream,
// an observer that writes down what it sees, and a temporary folder.
// Header-only.
#ifndef HORDE_TESTS_RUN_RUN_TEST_UTIL_H_
#define HORDE_TESTS_RUN_RUN_TEST_UTIL_H_

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/questions/horde_file.h"
#include "horde/run/runner.h"
#include "horde/streams/sensorimotor_log.h"
#include "horde/streams/stream.h"

namespace horde::testing {

// Two sensors a, c (c held when missing; a skips the observation), two
// actions, a uniform behaviour, and three demons: on-policy TD, off-policy
// GTD toward "left", and an action-value GQ demon.
constexpr const char* kRunHorde = R"(
[clock]
step = 0.1
[actions]
names = ["left", "right"]
[engine]
precision = "double"
[[signal]]
name = "a"
[[signal]]
name = "c"
missing = "hold"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "a", min = 0, max = 1, tiles = 4 }, { signal = "c", min = 0, max = 1, tiles = 4 }]
  tilings = 4
  layout = "independent"
  [[feature_set.component]]
  type = "bias"
[[policy]]
name = "random"
probabilities = { left = 0.5, right = 0.5 }
[[policy]]
name = "go_left"
action = "left"
[[policy]]
name = "mostly_right"
probabilities = { left = 0.2, right = 0.8 }
[behaviour]
policy = "random"
[[demon]]
name = "td_a"
policy = "random"
features = "f"
cumulant = "a"
gamma = 0.9
lambda = 0.8
learner = { algorithm = "td", alpha = 0.05 }
[[demon]]
name = "gtd_c"
policy = "go_left"
features = "f"
cumulant = "c"
gamma = 0.8
lambda = 0.5
learner = { algorithm = "gtd", alpha = 0.05, alpha_h = 0.005 }
[[demon]]
name = "q_left"
policy = "go_left"
features = "f"
values = "action"
cumulant = "a"
gamma = 0.5
lambda = 0.3
learner = { algorithm = "gq", alpha = 0.05, alpha_h = 0.001 }
)";

inline std::unique_ptr<Horde> MakeHorde(const std::string& text = kRunHorde) {
  auto spec = parse_horde_file(text, "run.toml");
  EXPECT_TRUE(spec.ok()) << spec.status().message();
  if (!spec.ok()) return nullptr;
  auto h = Horde::create(spec.value());
  EXPECT_TRUE(h.ok()) << h.status().message();
  return h.ok() ? std::move(h).value() : nullptr;
}

// One observation of the scripted stream: sensors a, c and "extra".
struct ScriptRow {
  double a = 0.5, c = 0.5;
  bool has_action = false;
  std::size_t action = 0;
  double b = 1.0;
};

// Random-walk readings in [0, 1]; every 10th row from row 5 has no `c` (held),
// and, with gaps, every 25th from row 20 no `a` (a skipped observation, which
// ends every open return).
inline std::vector<ScriptRow> RandomScript(std::size_t rows, unsigned seed, bool with_actions,
                                           bool with_gaps = true) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> step(0.0, 0.1);
  std::vector<ScriptRow> out;
  double a = 0.5, c = 0.5;
  for (std::size_t t = 0; t < rows; ++t) {
    a = std::clamp(a + step(rng), 0.0, 1.0);
    c = std::clamp(c + step(rng), 0.0, 1.0);
    ScriptRow r{.a = with_gaps && t % 25 == 20 ? std::nan("") : a,
                .c = t % 10 == 5 ? std::nan("") : c};
    if (with_actions) {
      r.has_action = true;
      r.action = rng() % 2;
      r.b = 0.5;
    }
    out.push_back(r);
  }
  return out;
}

// A stream that plays a script: sensors "extra", "c", "a" (not the horde's
// order) and actions "right", "left" (nor these), and writes down every
// act(). It can fail or throw at a given row.
class ScriptStream final : public Stream {
 public:
  explicit ScriptStream(std::vector<ScriptRow> rows) : rows_(std::move(rows)) {
    info_.source = "script";
    info_.sensors = {"extra", "c", "a"};
    info_.actions = {"right", "left"};
    info_.time_step = 0.1;
  }
  StreamInfo& mutable_info() { return info_; }
  const StreamInfo& info() const override { return info_; }
  Result<bool> next(StreamStep& step) override {
    if (next_ == fail_at_) return Status::Corruption("script: row " + std::to_string(next_));
    if (next_ == throw_at_) throw std::runtime_error("the physics blew up");
    if (next_ >= rows_.size()) return false;
    const ScriptRow& r = rows_[next_++];
    step.time = 0.1 * static_cast<double>(next_);
    step.sensors[0] = 7.0;
    step.sensors[1] = r.c;
    step.sensors[2] = r.a;
    step.has_action = r.has_action;
    // The script's actions are the horde's indices; the stream's are reversed.
    step.action = 1 - r.action;
    step.b = r.b;
    return true;
  }
  Status act(std::size_t action, double b) override {
    acts.push_back({action, b});
    return Status::Ok();
  }
  StreamCounters counters() const override { return {.observations = next_}; }

  std::vector<std::pair<std::size_t, double>> acts;  // (the stream's action, b) per act()
  std::size_t fail_at_ = static_cast<std::size_t>(-1);
  std::size_t throw_at_ = static_cast<std::size_t>(-1);

 private:
  std::vector<ScriptRow> rows_;
  StreamInfo info_;
  std::size_t next_ = 0;
};

// Feeds the script to a horde by hand, as the runner should: the horde's
// sensors are a, c; the actions those the runner chose (`actions`, b).
inline void FeedByHand(Horde& h, const std::vector<ScriptRow>& rows,
                       const std::vector<std::pair<std::size_t, double>>& actions,
                       ReturnSink* sink = nullptr) {
  for (std::size_t t = 0; t < rows.size() && t < actions.size(); ++t) {
    const std::vector<double> obs = {rows[t].a, rows[t].c};
    h.observe(obs, sink);
    h.act(actions[t].first, actions[t].second);
  }
}

// Writes down every call, as text, into a shared list.
class Recorder final : public RunObserver {
 public:
  Recorder(std::string name, std::vector<std::string>* log, bool wants = false)
      : name_(std::move(name)), log_(log), returns_(wants) {}
  Status on_start(const RunStart& s) override {
    log_->push_back(fmt::format("{} start resumed={} appending={} steps={}", name_, s.resumed_at,
                                s.appending, s.steps));
    return Status::Ok();
  }
  Status on_step(const RunStep& s) override {
    log_->push_back(
        fmt::format("{} step {} a={} b={} state={}", name_, s.t, s.action, s.b, s.has_state));
    steps.push_back(s);
    return fail_at_step == s.t ? Status::IOError("cannot keep up") : Status::Ok();
  }
  bool wants_returns() const override { return returns_; }
  void on_return(const CompletedReturn& r) override { returns.push_back(r); }
  Status on_end(const RunSummary& s, const Status& status) override {
    log_->push_back(fmt::format("{} end rows={} ok={}", name_, s.rows, status.ok()));
    return Status::Ok();
  }

  std::vector<RunStep> steps;
  std::vector<CompletedReturn> returns;
  std::uint64_t fail_at_step = static_cast<std::uint64_t>(-1);

 private:
  std::string name_;
  std::vector<std::string>* log_;
  bool returns_;
};

// A temporary folder, removed with its contents.
class TempFolder {
 public:
  TempFolder() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "horde_run_XXXXXX").string();
    if (mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
  }
  ~TempFolder() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

inline std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::size_t Lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

// A sensorimotor log of the script's rows (sensors a, c, extra; actions by name).
inline void WriteLog(const std::string& path, const std::vector<ScriptRow>& rows) {
  auto w =
      SensorimotorLogWriter::create(path, {"a", "c", "extra"}, {.action_names = {"left", "right"}});
  ASSERT_TRUE(w.ok()) << w.status().message();
  for (std::size_t t = 0; t < rows.size(); ++t) {
    std::vector<double> s = {rows[t].a, rows[t].c, 7.0};
    ASSERT_TRUE(w.value()
                    .write({.time = 0.1 * static_cast<double>(t + 1),
                            .action = rows[t].action,
                            .b = rows[t].b,
                            .sensors = s})
                    .ok());
  }
  ASSERT_TRUE(w.value().close().ok());
}

}  // namespace horde::testing

#endif  // HORDE_TESTS_RUN_RUN_TEST_UTIL_H_
