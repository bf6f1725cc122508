// The excursion method (horde/run/excursions.h) through the Runner, on a
// scripted stream whose every observation and action is known: the learning
// stream is the behaviour's with the excursions cut out, an excursion's
// return is the one computed by hand from the states it visited, a stream
// with fixed actions is refused, and probability 0 changes nothing.
#include "horde/run/excursions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "horde/run/evaluation.h"
#include "horde/run/runner.h"
#include "run/run_test_util.h"

namespace horde {
namespace {

using testing::MakeHorde;
using testing::RandomScript;
using testing::Recorder;
using testing::ScriptRow;
using testing::ScriptStream;
using testing::Slurp;
using testing::TempFolder;

constexpr std::size_t kLeft = 1;  // "left" among ScriptStream's actions ("right", "left")

// The row of the script an observer's step came from (ScriptStream stamps
// row r with time 0.1 (r + 1)).
std::size_t RowOf(const RunStep& s) {
  return static_cast<std::size_t>(std::lround(s.time * 10.0)) - 1;
}

// Each step's values at S_t, by t, and the script row it was.
class ValuesAtSteps final : public RunObserver {
 public:
  Status on_step(const RunStep& s) override {
    row[s.t] = RowOf(s);
    const std::span<const double> v = s.horde->values();
    values[s.t] = std::vector<double>(v.begin(), v.end());
    return Status::Ok();
  }
  std::map<std::uint64_t, std::size_t> row;
  std::map<std::uint64_t, std::vector<double>> values;
};

struct CsvSample {
  std::string demon;
  std::uint64_t step = 0;
  double prediction = 0.0, ret = 0.0;
  std::uint32_t length = 0;
  bool converged = false;
};

std::vector<CsvSample> ReadSamples(const std::string& path) {
  std::istringstream in(Slurp(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "demon,step,prediction,return,length,converged");
  std::vector<CsvSample> out;
  while (std::getline(in, line)) {
    std::istringstream cells(line);
    CsvSample s;
    std::string cell;
    std::getline(cells, s.demon, ',');
    std::getline(cells, cell, ',');
    s.step = std::stoull(cell);
    std::getline(cells, cell, ',');
    s.prediction = std::stod(cell);
    std::getline(cells, cell, ',');
    s.ret = std::stod(cell);
    std::getline(cells, cell, ',');
    s.length = static_cast<std::uint32_t>(std::stoul(cell));
    std::getline(cells, cell, ',');
    s.converged = cell == "1";
    out.push_back(s);
  }
  return out;
}

TEST(Excursions, TheLearningStreamIsTheBehavioursWithTheExcursionsCutOut) {
  const std::vector<ScriptRow> rows = RandomScript(4000, 3, /*with_actions=*/false);
  auto h = MakeHorde();
  ScriptStream stream(rows);
  const ExcursionOptions eo{.policy = "go_left",
                            .probability = 0.02,
                            .steps = 100,
                            .recovery_min = 10,
                            .recovery_max = 20};
  auto runner = Runner::create(*h, {.seed = 5, .excursions = eo}).value();
  std::vector<std::string> log;
  Recorder seen("A", &log);
  runner->add_observer(&seen);
  auto s = runner->run(stream);
  ASSERT_TRUE(s.ok()) << s.status().message();
  const Excursions& e = *runner->excursions();
  ASSERT_GE(e.excursions(), 10u);

  // Every row was either learned from or spent on an excursion or a recovery.
  ASSERT_EQ(stream.acts.size(), rows.size());
  EXPECT_EQ(s.value().rows, rows.size());
  EXPECT_EQ(s.value().learned_rows, seen.steps.size());
  EXPECT_EQ(h->counters().observations, seen.steps.size());
  EXPECT_EQ(rows.size(), seen.steps.size() + e.excursion_steps() + e.recovery_steps());

  // The same horde fed by hand only the learned rows, with the actions the
  // run took, a new trajectory after each cut: the same weights, updates and
  // online returns, so no transition spans an excursion.
  auto by_hand = MakeHorde();
  std::size_t cuts = 0;
  for (std::size_t i = 0; i < seen.steps.size(); ++i) {
    const std::size_t r = RowOf(seen.steps[i]);
    EXPECT_EQ(seen.steps[i].t, i) << "observers see learned steps only, numbered on";
    if (i > 0 && r != RowOf(seen.steps[i - 1]) + 1) {
      by_hand->break_trajectory();
      ++cuts;
      // Each cut holds one excursion (1..steps) and one recovery (10..20).
      const std::size_t gap = r - RowOf(seen.steps[i - 1]) - 1;
      EXPECT_GE(gap, 1u + 10u);
      EXPECT_LE(gap, 100u + 20u);
    }
    const std::vector<double> obs = {rows[r].a, rows[r].c};
    by_hand->observe(obs);
    by_hand->act(1 - stream.acts[r].first, stream.acts[r].second);
  }
  EXPECT_GE(cuts + 1, e.excursions());
  EXPECT_LE(cuts, e.excursions() + 1);
  EXPECT_EQ(h->counters().updates, by_hand->counters().updates);
  for (std::size_t d = 0; d < h->n_demons(); ++d) {
    EXPECT_EQ(h->weights(d), by_hand->weights(d)) << "demon " << d;
    EXPECT_EQ(h->return_stats(d).count, by_hand->return_stats(d).count) << "demon " << d;
  }
}

TEST(Excursions, AReturnIsTheOneComputedByHandFromTheExcursionsStates) {
  // No gaps: every state is usable; c is missing every 10th row and held.
  const std::vector<ScriptRow> rows =
      RandomScript(3000, 11, /*with_actions=*/false, /*with_gaps=*/false);
  TempFolder dir;
  auto h = MakeHorde();
  ScriptStream stream(rows);
  const ExcursionOptions eo{.policy = "go_left",
                            .probability = 0.03,
                            .recovery_min = 5,
                            .recovery_max = 5,
                            .csv = dir / "excursions.csv"};
  auto runner = Runner::create(*h, {.seed = 2, .excursions = eo}).value();
  ValuesAtSteps at;
  runner->add_observer(&at);
  auto s = runner->run(stream);
  ASSERT_TRUE(s.ok()) << s.status().message();
  const std::vector<CsvSample> samples = ReadSamples(dir / "excursions.csv");
  const Excursions& e = *runner->excursions();
  ASSERT_GE(e.excursions(), 10u);
  // The policy's demons: gtd_c (1) and q_left (2), one sample each per excursion.
  EXPECT_EQ(e.demons(), (std::vector<std::size_t>{1, 2}));
  ASSERT_EQ(samples.size(), 2 * e.excursions());
  EXPECT_EQ(e.samples(), samples.size());

  // The held reading of c as the horde saw it (learned rows), by row.
  std::map<std::size_t, double> held_at;
  {
    double held = std::nan("");
    std::size_t r = 0;
    for (const auto& [t, row] : at.row) {
      (void)t;
      r = row;
      if (std::isfinite(rows[r].c)) held = rows[r].c;
      held_at[r] = held;
    }
  }
  std::size_t checked = 0;
  for (const CsvSample& x : samples) {
    ASSERT_TRUE(at.row.count(x.step)) << "a sample at a step the horde learned";
    const std::size_t r = at.row[x.step];
    const bool c_demon = x.demon == "gtd_c";
    ASSERT_TRUE(c_demon || x.demon == "q_left") << x.demon;
    const double gamma = c_demon ? 0.8 : 0.5;
    // G_t = sum_j gamma^(j-1) C_{t+j}, until gamma^j < 1e-3 (the horde's epsilon).
    double g = 0.0, product = 1.0, held = held_at[r];
    std::uint32_t length = 0;
    for (std::size_t j = 1; product >= 1e-3; ++j) {
      ASSERT_LT(r + j, rows.size());
      if (std::isfinite(rows[r + j].c)) held = rows[r + j].c;
      g += product * (c_demon ? held : rows[r + j].a);
      product *= gamma;
      length = static_cast<std::uint32_t>(j);
      // The excursion followed go_left: every action "left", b = 1.
      EXPECT_EQ(stream.acts[r + j - 1].first, kLeft) << "row " << r + j - 1;
      EXPECT_EQ(stream.acts[r + j - 1].second, 1.0);
    }
    EXPECT_EQ(length, c_demon ? 31u : 10u);
    EXPECT_EQ(x.length, length);
    EXPECT_TRUE(x.converged);
    EXPECT_NEAR(x.ret, g, 1e-12 * std::max(1.0, std::abs(g))) << x.demon << " at step " << x.step;
    // The prediction: the demon's value at S_t, as the observers saw it.
    EXPECT_EQ(x.prediction, at.values[x.step][c_demon ? 1 : 2]) << x.demon;
    ++checked;
  }
  EXPECT_EQ(checked, samples.size());

  // The curves hold the same samples.
  const EvaluationCurves& c = e.curves();
  EXPECT_EQ(c.n_demons, h->n_demons());
  EXPECT_EQ(c.total_n[0], 0.0);
  EXPECT_EQ(c.total_n[1], static_cast<double>(e.excursions()));
  double sse = 0.0, ret = 0.0, n = 0.0;
  for (std::size_t w = 0; w < c.window_end.size(); ++w) {
    n += c.n[w * c.n_demons + 1];
    sse += c.sse[w * c.n_demons + 1];
    ret += c.sum_ret[w * c.n_demons + 1];
  }
  double sse_hand = 0.0, ret_hand = 0.0;
  for (const CsvSample& x : samples)
    if (x.demon == "gtd_c") {
      sse_hand += (x.prediction - x.ret) * (x.prediction - x.ret);
      ret_hand += x.ret;
    }
  EXPECT_EQ(n, c.total_n[1]);
  EXPECT_NEAR(sse, sse_hand, 1e-9 * std::max(1.0, sse_hand));
  EXPECT_NEAR(ret, ret_hand, 1e-9 * std::max(1.0, std::abs(ret_hand)));
  EXPECT_NE(e.summary_text(*h).find("gtd_c: "), std::string::npos) << e.summary_text(*h);
}

TEST(Excursions, AnExcursionEndsAtItsStepsNotConverged) {
  const std::vector<ScriptRow> rows = RandomScript(2000, 4, false, false);
  TempFolder dir;
  auto h = MakeHorde();
  ScriptStream stream(rows);
  auto runner = Runner::create(*h, {.excursions = {.policy = "go_left",
                                                   .probability = 0.05,
                                                   .steps = 20,
                                                   .recovery_min = 0,
                                                   .recovery_max = 3,
                                                   .csv = dir / "x.csv"}})
                    .value();
  ASSERT_TRUE(runner->run(stream).ok());
  const Excursions& e = *runner->excursions();
  ASSERT_GE(e.excursions(), 5u);
  for (const CsvSample& x : ReadSamples(dir / "x.csv")) {
    // gtd_c needs 31 steps: cut at 20; q_left converges in 10.
    EXPECT_EQ(x.converged, x.demon == "q_left") << x.demon;
    EXPECT_EQ(x.length, x.demon == "q_left" ? 10u : 20u);
  }
  EXPECT_EQ(e.curves().total_n[1], 0.0);
  EXPECT_EQ(e.curves().cut[1], e.excursions());
  EXPECT_EQ(e.curves().total_n[2], static_cast<double>(e.excursions()));
}

TEST(Excursions, AStreamWhoseActionsAreFixedIsRefused) {
  auto h = MakeHorde();
  auto from_log = Runner::create(*h, {.replay = true, .excursions = {.policy = "go_left"}});
  ASSERT_FALSE(from_log.ok());
  EXPECT_EQ(from_log.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(from_log.status().message().find("a log's actions are fixed"), std::string::npos)
      << from_log.status().message();

  // A robot that chooses its own actions: the run ends at its first step.
  ScriptStream own(RandomScript(50, 1, /*with_actions=*/true));
  auto runner = Runner::create(*h, {.excursions = {.policy = "go_left"}}).value();
  auto s = runner->run(own);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("script: the robot chose its own action at step 0"),
            std::string::npos)
      << s.status().message();
  EXPECT_EQ(h->counters().observations, 0u);
}

TEST(Excursions, BadOptionsAreNamed) {
  auto h = MakeHorde();
  auto unknown = Runner::create(*h, {.excursions = {.policy = "go_up"}});
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find(
                "\"go_up\" is not a policy of run.toml (its policies: random, go_left, "
                "mostly_right)"),
            std::string::npos)
      << unknown.status().message();
  auto unfollowed = Runner::create(*h, {.excursions = {.policy = "mostly_right"}});
  ASSERT_FALSE(unfollowed.ok());
  EXPECT_NE(unfollowed.status().message().find("no demon of run.toml follows"), std::string::npos)
      << unfollowed.status().message();
  auto p = Runner::create(*h, {.excursions = {.policy = "go_left", .probability = 1.5}});
  EXPECT_FALSE(p.ok());
  auto rec = Runner::create(
      *h, {.excursions = {.policy = "go_left", .recovery_min = 9, .recovery_max = 3}});
  ASSERT_FALSE(rec.ok());
  EXPECT_NE(rec.status().message().find("recovery 9:3"), std::string::npos);
}

TEST(Excursions, ProbabilityZeroIsARunWithoutExcursions) {
  const std::vector<ScriptRow> rows = RandomScript(600, 8, false);
  auto plain = MakeHorde();
  auto with = MakeHorde();
  ScriptStream a(rows), b(rows);
  std::vector<std::string> log_a, log_b;
  Recorder ra("R", &log_a, /*wants=*/true), rb("R", &log_b, /*wants=*/true);
  auto runner_a = Runner::create(*plain, {.steps = 500, .seed = 3}).value();
  auto runner_b =
      Runner::create(
          *with, {.steps = 500, .seed = 3, .excursions = {.policy = "go_left", .probability = 0.0}})
          .value();
  runner_a->add_observer(&ra);
  runner_b->add_observer(&rb);
  ASSERT_TRUE(runner_a->run(a).ok());
  ASSERT_TRUE(runner_b->run(b).ok());
  EXPECT_EQ(log_a, log_b);
  EXPECT_EQ(a.acts, b.acts);
  EXPECT_EQ(ra.returns.size(), rb.returns.size());
  for (std::size_t d = 0; d < plain->n_demons(); ++d)
    EXPECT_EQ(plain->weights(d), with->weights(d)) << "demon " << d;
  EXPECT_EQ(runner_b->excursions()->excursions(), 0u);
  EXPECT_EQ(runner_a->excursions(), nullptr);
}

TEST(Excursions, TheStepLimitCountsLearnedSteps) {
  const std::vector<ScriptRow> rows = RandomScript(5000, 9, false);
  auto h = MakeHorde();
  ScriptStream stream(rows);
  auto runner = Runner::create(*h, {.steps = 1000,
                                    .excursions = {.policy = "go_left",
                                                   .probability = 0.05,
                                                   .recovery_min = 5,
                                                   .recovery_max = 10}})
                    .value();
  auto s = runner->run(stream);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s.value().learned_rows, 1000u);
  EXPECT_EQ(h->counters().observations, 1000u);
  const Excursions& e = *runner->excursions();
  EXPECT_GT(e.excursions(), 0u);
  // The run ends at its last learned step: no excursion is left open.
  EXPECT_EQ(s.value().rows, 1000u + e.excursion_steps() + e.recovery_steps());
}

}  // namespace
}  // namespace horde
