// Rollout evaluation (run/evaluation.h): evaluating leaves the learning
// stream and every prediction bit-identical; a rollout's return is the one
// computed by hand from the robot stepped from the same snapshot; the budget
// bounds the rollouts deterministically; a robot that lacks a sensor is
// named.
#include "horde/run/evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

#include "horde/robots/robot.h"
#include "horde/run/sources.h"
#include "run/run_test_util.h"

namespace horde::testing {
namespace {

// On the Critterbot: an on-policy nexting demon, an off-policy one toward
// "forward", the Horde paper's time to obstacle (GQ), a demon whose cumulant
// is another demon's value, and a control demon.
constexpr const char* kEvalHorde = R"(
[clock]
step = 0.1
[actions]
names = ["forward", "reverse", "left", "right", "stop"]
[[signal]]
name = "ir0"
missing = "hold"
[[signal]]
name = "light0"
[[signal]]
name = "rot_vel"
[[signal]]
name = "bump"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "ir0", min = 0, max = 256, tiles = 8 },
            { signal = "light0", min = 0, max = 1024, tiles = 8 },
            { signal = "rot_vel", min = -2, max = 2, tiles = 8 }]
  tilings = 4
  layout = "independent"
  memory = 512
  [[feature_set.component]]
  type = "bias"
[[policy]]
name = "wander"
weights = { forward = "ir0 < 120 ? 4 : 1", reverse = "bump > 0.5 ? 6 : 1", left = 1.5, right = 1.5, stop = 1 }
[[policy]]
name = "forward"
action = "forward"
[behaviour]
policy = "wander"
[[demon]]
name = "ir0_next"
policy = "wander"
features = "f"
cumulant = "ir0"
gamma = 0.8
lambda = 0.9
learner = { algorithm = "td", alpha = 0.01 }
returns = "on-policy"
[[demon]]
name = "light_if_forward"
policy = "forward"
features = "f"
cumulant = "light0"
gamma = 0.5
lambda = 0.2
learner = { algorithm = "gtd", alpha = 0.005, alpha_h = 0.0005 }
[[demon]]
name = "time_to_obstacle"
policy = "forward"
features = "f"
values = "action"
cumulant = 1
gamma = "ir0 <= 200"
lambda = 0.4
learner = { algorithm = "gq", alpha = 0.1, alpha_h = 0.0001 }
[[demon]]
name = "echo"
policy = "wander"
features = "f"
cumulant = "ir0_next / 100"
gamma = 0.5
lambda = 0.5
learner = { algorithm = "td", alpha = 0.01 }
[[control]]
name = "max_light0"
features = "f"
cumulant = "light0 / 1023"
gamma = 0.8
lambda = 0.4
learner = { algorithm = "greedy-gq", alpha = 0.01, alpha_h = 0.0001 }
)";

// Every step's predictions, copied.
class Recorder final : public RunObserver {
 public:
  Status on_step(const RunStep& s) override {
    rows.emplace_back(s.horde->predictions().begin(), s.horde->predictions().end());
    return Status::Ok();
  }
  std::vector<std::vector<double>> rows;
};

// Takes the robot's snapshot at step `at`, then hands over to the evaluator.
class SnapshotThenEvaluate final : public StateHook {
 public:
  SnapshotThenEvaluate(Robot* robot, StateHook* next, std::uint64_t at)
      : robot_(robot), next_(next), at_(at) {}
  Status at_state(const Horde& h, std::uint64_t t) override {
    if (t == at_) snapshot = robot_->snapshot();
    return next_ != nullptr ? next_->at_state(h, t) : Status::Ok();
  }
  RobotSnapshot snapshot;

 private:
  Robot* robot_;
  StateHook* next_;
  std::uint64_t at_;
};

struct EvalRun {
  std::vector<std::vector<double>> predictions;
  std::string checkpoint;
  std::unique_ptr<RolloutEvaluator> evaluator;
  RobotSnapshot snapshot;
  std::unique_ptr<Horde> horde;
};

EvalRun RunOnCritterbot(std::uint64_t steps, const EvaluationOptions* eval, const TempFolder& dir,
                        const std::string& name, std::uint64_t snapshot_at = 0) {
  EvalRun out;
  out.horde = MakeHorde(kEvalHorde);
  Horde& h = *out.horde;
  auto stream = open_source({.robot = "critterbot", .seed = 5}, h.spec()).value();
  Robot* robot = stream->simulator();
  EXPECT_NE(robot, nullptr);
  if (eval != nullptr) out.evaluator = RolloutEvaluator::create(h, *robot, *eval).value();
  SnapshotThenEvaluate hook(robot, out.evaluator.get(), snapshot_at);
  auto runner = Runner::create(h, {.steps = steps, .seed = 5, .state_hook = &hook}).value();
  Recorder rec;
  runner->add_observer(&rec);
  auto s = runner->run(*stream);
  EXPECT_TRUE(s.ok()) << s.status().message();
  if (out.evaluator) {
    EXPECT_TRUE(out.evaluator->finish().ok());
  }
  EXPECT_TRUE(h.save(dir / (name + ".ckpt")).ok());
  out.checkpoint = Slurp(dir / (name + ".ckpt"));
  out.predictions = std::move(rec.rows);
  out.snapshot = hook.snapshot;
  return out;
}

// demon -> step -> (return, length) from the evaluator's CSV.
std::map<std::string, std::map<std::uint64_t, std::pair<double, int>>> ReadSamples(
    const std::string& path) {
  std::map<std::string, std::map<std::uint64_t, std::pair<double, int>>> out;
  std::istringstream in(Slurp(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "demon,step,prediction,return,length,converged");
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string demon, step, pred, ret, length, converged;
    std::getline(row, demon, ',');
    std::getline(row, step, ',');
    std::getline(row, pred, ',');
    std::getline(row, ret, ',');
    std::getline(row, length, ',');
    std::getline(row, converged, ',');
    out[demon][std::stoull(step)] = {std::stod(ret), std::stoi(length)};
  }
  return out;
}

TEST(RolloutEvaluation, LeavesEveryPredictionAndTheLearnedStateBitIdentical) {
  TempFolder dir;
  const EvaluationOptions eval{.every = 25, .budget = 100.0, .csv = dir / "eval.csv"};
  const EvalRun without = RunOnCritterbot(600, nullptr, dir, "without");
  const EvalRun with = RunOnCritterbot(600, &eval, dir, "with");
  ASSERT_EQ(without.predictions.size(), 600u);
  ASSERT_EQ(with.predictions.size(), 600u);
  for (std::size_t t = 0; t < 600; ++t) {
    ASSERT_EQ(without.predictions[t].size(), with.predictions[t].size());
    ASSERT_EQ(0, std::memcmp(without.predictions[t].data(), with.predictions[t].data(),
                             without.predictions[t].size() * sizeof(double)))
        << "step " << t;
  }
  EXPECT_EQ(without.checkpoint, with.checkpoint);
  EXPECT_EQ(with.evaluator->states(), 24u);  // t = 0, 25, ..., 575
  EXPECT_EQ(with.evaluator->skipped(), 0u);
  EXPECT_GT(with.evaluator->rollout_steps(), 24u * 3);
  // Every demon was judged: the control demon's greedy rollouts included.
  for (std::size_t k = 0; k < with.horde->n_demons(); ++k)
    EXPECT_EQ(with.evaluator->curves().total_n[k], 24.0) << with.horde->spec().demons[k].name;
  const std::vector<std::string> policies = with.evaluator->policies();
  EXPECT_EQ(policies, (std::vector<std::string>{"wander", "forward", "greedy in max_light0"}));
  EXPECT_TRUE(std::isfinite(with.evaluator->greedy_score(4)));
  EXPECT_TRUE(std::isnan(with.evaluator->greedy_score(0)));
}

TEST(RolloutEvaluation, AReturnIsTheOneComputedByHandFromTheSameSnapshot) {
  TempFolder dir;
  const std::uint64_t at = 300;
  const EvaluationOptions eval{.every = 100, .budget = 100.0, .csv = dir / "eval.csv"};
  EvalRun run = RunOnCritterbot(400, &eval, dir, "hand", at);
  ASSERT_FALSE(run.snapshot.empty());
  const auto samples = ReadSamples(dir / "eval.csv");

  // Step a robot of the same configuration forward from the snapshot and
  // sum the returns of the two "forward" demons by their definitions.
  auto robot = make_robot("critterbot", {.seed = 5, .action_set = "move"}).value();
  ASSERT_TRUE(robot->restore(run.snapshot).ok())
      << robot->configuration() << " vs " << run.snapshot.configuration();
  const RobotInfo& info = robot->info();
  auto index = [&](const std::string& name) {
    for (std::size_t i = 0; i < info.sensors.size(); ++i)
      if (info.sensors[i].name == name) return i;
    ADD_FAILURE() << name;
    return std::size_t{0};
  };
  const std::size_t ir0 = index("ir0"), light0 = index("light0");
  const auto& acts = robot->action_set().actions;
  const std::size_t forward =
      static_cast<std::size_t>(std::find(acts.begin(), acts.end(), "forward") - acts.begin());
  std::vector<double> s(info.sensors.size());
  double light = 0.0, product = 1.0;  // gamma = 0.5: converged once 0.5^j < 1e-3
  int light_length = 0, steps_to_wall = 0;
  bool at_wall = false;
  for (int j = 1; j <= 2000 && (!at_wall || product >= 1e-3); ++j) {
    robot->step(forward);
    robot->observe(s);
    if (product >= 1e-3) {
      light += product * s[light0];
      product *= 0.5;
      light_length = j;
    }
    if (!at_wall) {
      steps_to_wall = j;  // C = 1 on every step until gamma = (ir0 <= 200) is 0
      at_wall = s[ir0] > 200;
    }
  }
  ASSERT_TRUE(at_wall);
  const auto& l = samples.at("light_if_forward").at(at);
  EXPECT_NEAR(l.first, light, 1e-8 * std::abs(light));
  EXPECT_EQ(l.second, light_length);
  EXPECT_EQ(l.second, 10);  // 0.5^10 < 1e-3 <= 0.5^9
  const auto& w = samples.at("time_to_obstacle").at(at);
  EXPECT_EQ(w.first, static_cast<double>(steps_to_wall));
  EXPECT_EQ(w.second, steps_to_wall);
}

TEST(RolloutEvaluation, TheBudgetSkipsStatesTheSameWayOnEveryRun) {
  TempFolder dir;
  const EvaluationOptions eval{.every = 10, .budget = 0.5, .csv = dir / "a.csv"};
  EvalRun a = RunOnCritterbot(300, &eval, dir, "a");
  EvaluationOptions eval_b = eval;
  eval_b.csv = dir / "b.csv";
  EvalRun b = RunOnCritterbot(300, &eval_b, dir, "b");
  EXPECT_GT(a.evaluator->skipped(), 0u);
  EXPECT_EQ(a.evaluator->states() + a.evaluator->skipped(), 30u);
  EXPECT_EQ(a.evaluator->states(), b.evaluator->states());
  EXPECT_EQ(Slurp(dir / "a.csv"), Slurp(dir / "b.csv"));
  // Never more than one state's rollouts beyond the budget.
  const double longest = 2000.0 * 3;
  EXPECT_LE(static_cast<double>(a.evaluator->rollout_steps()), 0.5 * 300 + longest);
}

TEST(RolloutEvaluation, TheSamplesAndTheFloorDoNotDependOnTheThreads) {
  TempFolder dir;
  const EvaluationOptions one{.every = 20, .budget = 100.0, .csv = dir / "one.csv"};
  EvaluationOptions two = one;
  two.threads = 2;
  two.csv = dir / "two.csv";
  EvalRun a = RunOnCritterbot(200, &one, dir, "one");
  EvalRun b = RunOnCritterbot(200, &two, dir, "two");
  EXPECT_EQ(a.checkpoint, b.checkpoint);
  EXPECT_EQ(Slurp(dir / "one.csv"), Slurp(dir / "two.csv"));
  const EvaluationCurves& ca = a.evaluator->curves();
  const EvaluationCurves& cb = b.evaluator->curves();
  EXPECT_EQ(ca.floor_sum, cb.floor_sum);
  EXPECT_EQ(ca.floor_n, cb.floor_n);
  // "wander" is stochastic: its demons are rolled out twice per state and
  // get a floor; "forward" and the greedy policy are deterministic: none.
  EXPECT_EQ(ca.floor_n[0], 10.0);  // ir0_next
  EXPECT_GT(ca.floor_sum[0], 0.0);
  EXPECT_EQ(ca.floor_n[1], 0.0);  // light_if_forward
  EXPECT_EQ(ca.floor(1), 0.0);
  EXPECT_GT(ca.floor(0), 0.0);
  EXPECT_LT(ca.floor(0), 2.0);
}

TEST(RolloutEvaluation, ARobotWithoutAnActionOfTheHordeIsNamed) {
  auto h = MakeHorde(kEvalHorde);
  auto kobuki = make_robot("kobuki").value();
  auto made = RolloutEvaluator::create(*h, *kobuki, {});
  ASSERT_FALSE(made.ok());
  EXPECT_NE(made.status().message().find("kobuki"), std::string::npos) << made.status().message();
}

}  // namespace
}  // namespace horde::testing
