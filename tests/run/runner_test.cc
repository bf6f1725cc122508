// The run loop (horde/run/runner.h) on scripted streams, logs and a
// simulated robot: the step order as observers see it, the behaviours, resume,
// checkpoints, recording, and errors that end a run without losing anything.
#include "horde/run/runner.h"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "horde/run/observers.h"
#include "horde/run/sources.h"
#include "horde/streams/log_stream.h"
#include "horde/util/random.h"
#include "run/run_test_util.h"

namespace horde {
namespace {

using testing::FeedByHand;
using testing::MakeHorde;
using testing::RandomScript;
using testing::Recorder;
using testing::ScriptRow;
using testing::ScriptStream;
using testing::Slurp;
using testing::TempFolder;

// The actions the default behaviour takes, computed here as `horde run`
// always drew them: std::mt19937_64 seeded with seed * 2^64/phi + resumed_at,
// one std::uniform_real_distribution draw per step, the first action whose
// cumulative probability exceeds it. `p` is the policy's distribution; a row
// without a state acts uniformly.
std::vector<std::pair<std::size_t, double>> DrawnByHand(const std::vector<ScriptRow>& rows,
                                                        std::uint64_t seed, double p_left) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<std::pair<std::size_t, double>> out;
  for (const ScriptRow& r : rows) {
    const double left = std::isnan(r.a) ? 0.5 : p_left;
    const double u = unit(rng);
    out.push_back(u < left ? std::pair<std::size_t, double>{0, left}
                           : std::pair<std::size_t, double>{1, 1.0 - left});
  }
  return out;
}

// The stream's action indices are the horde's reversed (ScriptStream).
std::vector<std::pair<std::size_t, double>> AsHordeActions(
    const std::vector<std::pair<std::size_t, double>>& acts) {
  std::vector<std::pair<std::size_t, double>> out;
  for (const auto& [a, b] : acts) out.push_back({1 - a, b});
  return out;
}

void ExpectSameLearning(const Horde& a, const Horde& b) {
  ASSERT_EQ(a.n_demons(), b.n_demons());
  EXPECT_EQ(a.counters().observations, b.counters().observations);
  EXPECT_EQ(a.counters().updates, b.counters().updates);
  for (std::size_t d = 0; d < a.n_demons(); ++d) {
    EXPECT_EQ(a.weights(d), b.weights(d)) << "demon " << d;
    EXPECT_EQ(a.return_stats(d).count, b.return_stats(d).count) << "demon " << d;
  }
}

TEST(Runner, ObserversAreCalledInOrderWithEachStepsActionAndB) {
  auto h = MakeHorde();
  const std::vector<ScriptRow> rows = RandomScript(25, 1, /*with_actions=*/false);
  ScriptStream stream(rows);
  auto runner = Runner::create(*h, {.seed = 7}).value();
  std::vector<std::string> log;
  Recorder first("A", &log), second("B", &log);
  runner->add_observer(&first);
  runner->add_observer(&second);
  auto s = runner->run(stream);
  ASSERT_TRUE(s.ok()) << s.status().message();
  const auto drawn = DrawnByHand(rows, 7, 0.5);
  std::vector<std::string> expected = {"A start resumed=0 appending=false steps=0",
                                       "B start resumed=0 appending=false steps=0"};
  for (std::size_t t = 0; t < rows.size(); ++t)
    for (const char* who : {"A", "B"})
      expected.push_back(fmt::format("{} step {} a={} b={} state={}", who, t, drawn[t].first,
                                     drawn[t].second, !std::isnan(rows[t].a)));
  expected.push_back("A end rows=25 ok=true");
  expected.push_back("B end rows=25 ok=true");
  EXPECT_EQ(log, expected);
  // The stream was sent the same actions, in its own indices.
  EXPECT_EQ(AsHordeActions(stream.acts), drawn);
  // The observation is S_t in the horde's sensor order (a, c); c is as read.
  EXPECT_EQ(first.steps[3].observation.size(), 2u);
  EXPECT_EQ(s.value().rows, 25u);
  EXPECT_EQ(s.value().learned_rows, 25u);
  EXPECT_TRUE(s.value().ended_by_stream);
  EXPECT_EQ(s.value().stream.observations, 25u);
}

TEST(Runner, LearnsExactlyWhatAHandFedHordeLearns) {
  auto h = MakeHorde();
  const std::vector<ScriptRow> rows = RandomScript(300, 2, false);
  ScriptStream stream(rows);
  auto runner = Runner::create(*h, {.seed = 3}).value();
  std::vector<std::string> log;
  Recorder returns("R", &log, /*returns=*/true);
  runner->add_observer(&returns);
  ASSERT_TRUE(runner->run(stream).ok());
  auto by_hand = MakeHorde();
  struct Sink : ReturnSink {
    void on_return(const CompletedReturn& r) override { got.push_back(r); }
    std::vector<CompletedReturn> got;
  } sink;
  FeedByHand(*by_hand, rows, DrawnByHand(rows, 3, 0.5), &sink);
  ExpectSameLearning(*h, *by_hand);
  // The online returns reached the observer that wanted them, every one.
  ASSERT_EQ(returns.returns.size(), sink.got.size());
  ASSERT_GT(sink.got.size(), 100u);
  for (std::size_t k = 0; k < sink.got.size(); ++k) {
    EXPECT_EQ(returns.returns[k].demon, sink.got[k].demon);
    EXPECT_EQ(returns.returns[k].t, sink.got[k].t);
    EXPECT_EQ(returns.returns[k].ret, sink.got[k].ret);
    EXPECT_EQ(returns.returns[k].prediction, sink.got[k].prediction);
  }
}

TEST(Runner, BehaviourPolicyNamesAnotherPolicyOfTheFile) {
  auto h = MakeHorde();
  const std::vector<ScriptRow> rows = RandomScript(60, 4, false);
  ScriptStream stream(rows);
  auto runner = Runner::create(*h, {.seed = 11, .behaviour_policy = "mostly_right"}).value();
  ASSERT_TRUE(runner->run(stream).ok());
  EXPECT_EQ(AsHordeActions(stream.acts), DrawnByHand(rows, 11, 0.2));
  auto bad = Runner::create(*h, {.behaviour_policy = "sideways"});
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(),
            "behaviour policy \"sideways\" is not a policy of run.toml (its policies: random, "
            "go_left, mostly_right)");
}

// Chooses left on even steps with b 0.25, right on odd ones with b 0.75.
class Alternate final : public Behaviour {
 public:
  ActionChoice choose(const Horde& horde, std::uint64_t t) override {
    ++calls;
    EXPECT_TRUE(horde.has_state());
    return t % 2 == 0 ? ActionChoice{0, 0.25} : ActionChoice{1, 0.75};
  }
  int calls = 0;
};

TEST(Runner, ACustomBehavioursActionsAndBReachTheHordeAndTheStream) {
  auto h = MakeHorde();
  const std::vector<ScriptRow> rows = RandomScript(200, 5, false);
  ScriptStream stream(rows);
  Alternate behaviour;
  auto runner = Runner::create(*h, {.seed = 1, .behaviour = &behaviour}).value();
  ASSERT_TRUE(runner->run(stream).ok());
  const auto acts = AsHordeActions(stream.acts);
  ASSERT_EQ(acts.size(), rows.size());
  int with_state = 0;
  for (std::size_t t = 0; t < rows.size(); ++t) {
    if (std::isnan(rows[t].a)) {  // no S_t: the runner acts uniformly
      EXPECT_EQ(acts[t].second, 0.5) << t;
      continue;
    }
    ++with_state;
    EXPECT_EQ(acts[t], (t % 2 == 0 ? std::pair<std::size_t, double>{0, 0.25}
                                   : std::pair<std::size_t, double>{1, 0.75}))
        << t;
  }
  EXPECT_EQ(behaviour.calls, with_state);
  // b reached the horde: its off-policy demons learned with rho = pi / b.
  auto by_hand = MakeHorde();
  FeedByHand(*by_hand, rows, acts);
  ExpectSameLearning(*h, *by_hand);
}

TEST(Runner, TheStreamsOwnActionsWinOverTheBehaviour) {
  auto h = MakeHorde();
  const std::vector<ScriptRow> rows = RandomScript(120, 6, /*with_actions=*/true);
  ScriptStream stream(rows);
  Alternate behaviour;
  auto runner = Runner::create(*h, {.behaviour = &behaviour}).value();
  ASSERT_TRUE(runner->run(stream).ok());
  EXPECT_EQ(behaviour.calls, 0);
  std::vector<std::pair<std::size_t, double>> recorded;
  for (const ScriptRow& r : rows) recorded.push_back({r.action, r.b});
  EXPECT_EQ(AsHordeActions(stream.acts), recorded);
  auto by_hand = MakeHorde();
  FeedByHand(*by_hand, rows, recorded);
  ExpectSameLearning(*h, *by_hand);
}

TEST(Runner, ABehaviourOutOfRangeEndsTheRun) {
  struct Bad final : Behaviour {
    ActionChoice choose(const Horde&, std::uint64_t) override { return {0, 0.0}; }
  } bad;
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(10, 1, false));
  auto runner = Runner::create(*h, {.behaviour = &bad}).value();
  auto s = runner->run(stream);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.status().message().find("b = 0"), std::string::npos) << s.status().message();
}

TEST(Runner, CheckpointsAreWrittenEveryNObservationsAndAtTheEnd) {
  TempFolder dir;
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(35, 7, false));
  auto runner = Runner::create(*h, {.checkpoint_dir = dir / "ck", .checkpoint_every = 10}).value();
  // At each step, the observations the checkpoint on disk had seen.
  struct Watch final : RunObserver {
    explicit Watch(std::string p) : path(std::move(p)), scratch(MakeHorde()) {}
    Status on_step(const RunStep&) override {
      seen.push_back(scratch->restore(path).ok() ? scratch->counters().observations : 0);
      return Status::Ok();
    }
    std::string path;
    std::unique_ptr<Horde> scratch;
    std::vector<std::uint64_t> seen;
  } watch(dir / "ck/horde.ckpt");
  runner->add_observer(&watch);
  auto s = runner->run(stream);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(watch.seen.size(), 35u);
  // Observation n sees the save at the last multiple of 10 before it.
  for (std::size_t n = 1; n <= 35; ++n)
    EXPECT_EQ(watch.seen[n - 1], 10 * ((n - 1) / 10)) << "observation " << n;
  EXPECT_EQ(s.value().checkpoint, dir / "ck/horde.ckpt");
  ASSERT_TRUE(watch.scratch->restore(dir / "ck/horde.ckpt").ok());
  EXPECT_EQ(watch.scratch->counters().observations, 35u);
}

TEST(Runner, AResumedLogRunEqualsOneUninterruptedRunBitForBit) {
  TempFolder dir;
  WriteLog(dir / "log.csv", RandomScript(500, 8, /*with_actions=*/true));
  auto spec = MakeHorde()->spec();
  auto run = [&](std::uint64_t steps, const std::string& ck, const std::string& resume,
                 const std::string& out) {
    auto h = Horde::create(spec).value();
    auto runner = Runner::create(*h, {.steps = steps,
                                      .checkpoint_dir = dir / ck,
                                      .resume_dir = resume.empty() ? "" : dir / resume,
                                      .replay = true})
                      .value();
    auto stream = open_source({.log = dir / "log.csv"}, spec, runner->resumed_at()).value();
    const std::vector<std::size_t> demons = {0, 1, 2};
    PredictionCsv pred(dir / out, demons);
    ReturnsCsv returns(dir / (out + ".returns.csv"), demons);
    runner->add_observer(&pred);
    runner->add_observer(&returns);
    auto s = runner->run(*stream);
    ASSERT_TRUE(s.ok()) << s.status().message();
  };
  run(0, "full", "", "full.csv");
  run(180, "part", "", "part.csv");
  run(0, "part", "part", "part.csv");
  EXPECT_EQ(testing::Lines(Slurp(dir / "full.csv")), 501u);
  EXPECT_EQ(Slurp(dir / "full.csv"), Slurp(dir / "part.csv"));
  EXPECT_EQ(Slurp(dir / "full.csv.returns.csv"), Slurp(dir / "part.csv.returns.csv"));
  EXPECT_EQ(Slurp(dir / "full/horde.ckpt"), Slurp(dir / "part/horde.ckpt"));
}

// The Critterbot's sensors ir0 and wheel0_velocity, its "drive" actions.
constexpr const char* kRobotHorde = R"(
[clock]
step = 0.1
[actions]
names = ["forward", "reverse", "rest"]
[[signal]]
name = "ir0"
[[signal]]
name = "wheel0_velocity"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "ir0", min = 0, max = 256, tiles = 8 },
            { signal = "wheel0_velocity", min = -30, max = 30, tiles = 8 }]
  tilings = 4
  layout = "independent"
[[policy]]
name = "random"
uniform = true
[behaviour]
policy = "random"
[[demon]]
name = "ir_next"
policy = "random"
features = "f"
cumulant = "ir0"
gamma = 0.8
lambda = 0.9
learner = { algorithm = "td", alpha = 0.02 }
)";

TEST(Runner, AResumedSimulationIsANewRepeatableEpisodeLearnedApart) {
  TempFolder dir;
  auto run = [&](std::uint64_t steps, const std::string& ck, const std::string& resume) {
    auto h = MakeHorde(kRobotHorde);
    auto runner = Runner::create(*h, {.steps = steps,
                                      .seed = 3,
                                      .checkpoint_dir = dir / ck,
                                      .resume_dir = resume.empty() ? "" : dir / resume})
                      .value();
    auto stream =
        open_source({.robot = "critterbot", .seed = 3}, h->spec(), runner->resumed_at()).value();
    EXPECT_EQ(stream->info().seed, 3 + runner->resumed_at());
    auto s = runner->run(*stream);
    EXPECT_TRUE(s.ok()) << s.status().message();
    return h->counters();
  };
  EXPECT_EQ(run(60, "a", "").updates, 59u);
  std::filesystem::copy(dir / "a", dir / "b");
  const HordeCounters c = run(60, "a", "a");
  EXPECT_EQ(c.observations, 120u);
  EXPECT_EQ(c.updates, 118u);  // nothing learned across the restart
  run(60, "b", "b");
  EXPECT_EQ(Slurp(dir / "a/horde.ckpt"), Slurp(dir / "b/horde.ckpt"));
}

TEST(Runner, RecordingThenReplayingGivesIdenticalPredictions) {
  TempFolder dir;
  const std::vector<ScriptRow> rows = RandomScript(250, 9, false);
  const std::vector<std::size_t> demons = {0, 1, 2};
  {
    auto h = MakeHorde();
    ScriptStream stream(rows);
    auto runner =
        Runner::create(*h, {.seed = 5, .checkpoint_dir = dir / "live", .record = dir / "run.csv"})
            .value();
    PredictionCsv pred(dir / "live.csv", demons);
    runner->add_observer(&pred);
    ASSERT_TRUE(runner->run(stream).ok());
  }
  {
    auto h = MakeHorde();
    auto stream = LogStream::open(dir / "run.csv", h->spec().actions).value();
    auto runner = Runner::create(*h, {.checkpoint_dir = dir / "replay", .replay = true}).value();
    PredictionCsv pred(dir / "replay.csv", demons);
    runner->add_observer(&pred);
    auto s = runner->run(*stream);
    ASSERT_TRUE(s.ok()) << s.status().message();
  }
  EXPECT_EQ(testing::Lines(Slurp(dir / "live.csv")), 251u);
  EXPECT_EQ(Slurp(dir / "live.csv"), Slurp(dir / "replay.csv"));
  EXPECT_EQ(Slurp(dir / "live/horde.ckpt"), Slurp(dir / "replay/horde.ckpt"));
}

TEST(Runner, ABadLogLineEndsTheRunWithOutputsFlushedAndTheStateSaved) {
  TempFolder dir;
  WriteLog(dir / "log.csv", RandomScript(80, 10, true));
  {  // Line 52 (row 51) is damaged.
    std::string text = Slurp(dir / "log.csv");
    std::size_t pos = 0;
    for (int line = 1; line < 52; ++line) pos = text.find('\n', pos) + 1;
    text.insert(pos, "1.0,left,0.5,not-a-number,0.5,7\n");
    std::ofstream(dir / "log.csv", std::ios::binary) << text;
  }
  auto h = MakeHorde();
  auto runner = Runner::create(*h, {.checkpoint_dir = dir / "ck", .replay = true}).value();
  auto stream = open_source({.log = dir / "log.csv"}, h->spec()).value();
  PredictionCsv pred(dir / "pred.csv", {0, 1});
  std::vector<std::string> log;
  Recorder rec("R", &log);
  runner->add_observer(&pred);
  runner->add_observer(&rec);
  auto s = runner->run(*stream);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("log.csv:52"), std::string::npos) << s.status().message();
  EXPECT_EQ(log.back(), "R end rows=50 ok=false");
  EXPECT_EQ(testing::Lines(Slurp(dir / "pred.csv")), 51u);  // the header and 50 rows
  EXPECT_EQ(runner->last_summary().checkpoint, dir / "ck/horde.ckpt");
  auto restored = MakeHorde();
  ASSERT_TRUE(restored->restore(dir / "ck/horde.ckpt").ok());
  ExpectSameLearning(*h, *restored);
  EXPECT_EQ(restored->counters().observations, 50u);
}

TEST(Runner, AnExceptionOfTheStreamIsAnErrorAndLosesNothing) {
  TempFolder dir;
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(100, 11, false));
  stream.throw_at_ = 30;
  auto runner = Runner::create(*h, {.checkpoint_dir = dir / "ck"}).value();
  PredictionCsv pred(dir / "pred.csv", {0});
  runner->add_observer(&pred);
  auto s = runner->run(stream);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(), "script: the physics blew up");
  EXPECT_EQ(testing::Lines(Slurp(dir / "pred.csv")), 31u);
  auto restored = MakeHorde();
  ASSERT_TRUE(restored->restore(dir / "ck/horde.ckpt").ok());
  EXPECT_EQ(restored->counters().observations, 30u);
}

TEST(Runner, AnObserverThatFailsEndsTheRunAndEveryObserverStillEnds) {
  TempFolder dir;
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(10, 12, false));
  auto runner = Runner::create(*h, {.checkpoint_dir = dir / "ck"}).value();
  std::vector<std::string> log;
  Recorder a("A", &log), b("B", &log);
  b.fail_at_step = 1;
  runner->add_observer(&a);
  runner->add_observer(&b);
  auto s = runner->run(stream);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(), "cannot keep up");
  const std::vector<std::string> tail(log.end() - 4, log.end());
  EXPECT_EQ(tail[0].substr(0, 8), "A step 1");
  EXPECT_EQ(tail[1].substr(0, 8), "B step 1");
  EXPECT_EQ(tail[2], "A end rows=2 ok=false");
  EXPECT_EQ(tail[3], "B end rows=2 ok=false");
  EXPECT_FALSE(runner->last_summary().checkpoint.empty());
}

TEST(Runner, SensorsAndActionsTheStreamLacksAreNamedWithWhatItHas) {
  auto h = MakeHorde();
  {
    ScriptStream stream(RandomScript(3, 1, false));
    stream.mutable_info().sensors = {"extra", "a"};
    auto s = Runner::create(*h, {}).value()->run(stream);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.status().message(),
              "script: run.toml reads sensor \"c\", and the stream has no sensor \"c\"; its "
              "sensors: \"extra\", \"a\"");
    EXPECT_TRUE(stream.acts.empty());
  }
  {
    ScriptStream stream(RandomScript(3, 1, false));
    stream.mutable_info().sensors = {"extra", "a"};
    auto s = Runner::create(*h, {.replay = true}).value()->run(stream);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.status().message(),
              "script: run.toml reads sensor \"c\", and the log has no column \"c\"; its "
              "columns: \"extra\", \"a\"");
  }
  {
    ScriptStream stream(RandomScript(3, 1, false));
    stream.mutable_info().actions = {"right", "up"};
    auto s = Runner::create(*h, {}).value()->run(stream);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.status().message(),
              "script: has no action \"left\", an action of run.toml (its actions: right, up)");
  }
  {  // The stream takes an action the horde does not name.
    std::vector<ScriptRow> rows = RandomScript(3, 1, true);
    rows[1].action = static_cast<std::size_t>(-1);  // the stream's index 2: "up"
    ScriptStream stream(rows);
    stream.mutable_info().actions = {"right", "left", "up"};
    auto s = Runner::create(*h, {}).value()->run(stream);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.status().message(),
              "script: the robot took action \"up\", which run.toml does not name");
  }
}

TEST(Runner, AResumeThatCannotBeReadChangesNothing) {
  TempFolder dir;
  auto h = MakeHorde();
  auto r = Runner::create(*h, {.resume_dir = dir / "nowhere"});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("nowhere/horde.ckpt"), std::string::npos)
      << r.status().message();
  EXPECT_EQ(h->counters().observations, 0u);
}

TEST(Runner, WarnsOnceOfATimeStepThatDisagreesAndOfNoBehaviour) {
  std::string text = testing::kRunHorde;
  text.replace(text.find("[behaviour]\npolicy = \"random\"\n"),
               std::string("[behaviour]\npolicy = \"random\"\n").size(), "");
  auto h = MakeHorde(text);
  ScriptStream stream(RandomScript(20, 1, false));
  stream.mutable_info().time_step = 0.5;
  std::vector<std::string> warnings;
  auto runner =
      Runner::create(*h, {.warn = [&](const std::string& m) { warnings.push_back(m); }}).value();
  ASSERT_TRUE(runner->run(stream).ok());
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0],
            "warning: script steps every 0.5 s but run.toml says [clock] step = 0.1 s; "
            "timescales in steps will not mean what the file says");
  EXPECT_EQ(warnings[1], "run.toml has no [behaviour]: acting uniformly at random");
}

}  // namespace
}  // namespace horde
