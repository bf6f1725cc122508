// Checkpointable learning state (state/state_visitor.h): every learner of the
// registry, with float and double weights and sparse and dense traces, is
// saved mid-stream to a checkpoint file, loaded into a fresh learner, and the
// two then take the same steps and must stay bit-identical. A harness check
// shows that leaving out any piece of a learner's state changes the result,
// so a learner that forgot to visit a piece would fail. The loader's errors
// (missing sections, wrong sizes and types, bad trace entries) name the
// section.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cctype>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "horde/learners/control_registry.h"
#include "horde/learners/registry.h"
#include "horde/state/checkpoint.h"
#include "horde/state/state_visitor.h"
#include "horde/traces/dense_trace.h"
#include "horde/traces/sparse_trace.h"
#include "learners/thesis_random_steps.h"

namespace horde {
namespace {

using ::testing::HasSubstr;

constexpr std::size_t kFeatures = 16;
constexpr std::size_t kDemons = 3;
constexpr std::size_t kActions = 3;
constexpr std::size_t kSteps = 50;  // before the checkpoint, and again after it

// Parameters every learner accepts; TDRC's alpha_h * beta = 0.02 < 1.
LearnerSpec SpecFor(std::string_view name, bool dense) {
  LearnerSpec s;
  s.algorithm = std::string(name);
  s.params = {.alpha = 0.05,
              .alpha_h = 0.02,
              .beta = 0.6,
              .zeta = 0.7,
              .psi0 = 0.8,
              .psi_max = 2.5,
              .rho_bar = 1.2,
              .c_bar = 0.9,
              .tdrc_beta = 1.0,
              .epsilon = 0.1};
  if (dense) {
    s.trace.kind = TraceOptions::Kind::kDense;
  } else {
    s.trace.max_entries = 8;  // below the trace's natural support: the cap evicts
  }
  return s;
}

std::string TempPath(const std::string& tag) {
  std::string t = tag;
  for (char& ch : t)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return ::testing::TempDir() + "learner_state_" + t + ".ckpt";
}

// Whether two arrays hold the same bits, element by element.
template <typename T>
::testing::AssertionResult SameBits(std::span<const T> a, std::span<const T> b) {
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << "sizes " << a.size() << " and " << b.size();
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::memcmp(&a[i], &b[i], sizeof(T)) != 0) {
      std::ostringstream o;
      o.precision(17);
      o << "element " << i << ": " << a[i] << " vs " << b[i];
      return ::testing::AssertionFailure() << o.str();
    }
  }
  return ::testing::AssertionSuccess();
}

// Forwards to another visitor, except the visits of one name, which it
// leaves out (so that the object keeps its fresh value there); records every
// name it sees. A trace visits itself as NAME/index, NAME/value,
// NAME/evicted (or NAME/dense): it is one piece of state, NAME, seen once and
// left out whole.
class SkipVisitor final : public StateVisitor {
 public:
  SkipVisitor(StateVisitor& inner, std::string skip) : inner_(&inner), skip_(std::move(skip)) {}
  void visit(std::string_view n, std::span<float> v) override { Forward(n, v); }
  void visit(std::string_view n, std::span<double> v) override { Forward(n, v); }
  void visit(std::string_view n, std::span<std::uint64_t> v) override { Forward(n, v); }
  void visit(std::string_view n, std::span<std::uint32_t> v) override { Forward(n, v); }
  void visit(std::string_view n, double& v) override { Forward(n, v); }
  void visit(std::string_view n, std::uint64_t& v) override { Forward(n, v); }
  void visit(std::string_view n, std::uint32_t& v) override { Forward(n, v); }
  void visit(std::string_view n, bool& v) override { Forward(n, v); }
  void visit(std::string_view n, std::vector<double>& v) override { Forward(n, v); }
  void visit(std::string_view n, std::vector<std::int64_t>& v) override { Forward(n, v); }
  void visit(std::string_view n, std::vector<std::uint32_t>& v) override { Forward(n, v); }
  bool loading() const override { return inner_->loading(); }
  bool ok() const override { return inner_->ok(); }
  void fail(std::string_view n, std::string_view problem) override { inner_->fail(n, problem); }

  std::vector<std::string> seen;

 private:
  template <typename T>
  void Forward(std::string_view n, T&& v) {
    const std::string_view piece = n.substr(0, n.find('/'));
    if (seen.empty() || seen.back() != piece) seen.emplace_back(piece);
    if (piece != skip_) inner_->visit(n, std::forward<T>(v));
  }
  StateVisitor* inner_;
  std::string skip_;
};

// What resuming from a checkpoint gave.
struct Resumed {
  Status load;                     // the loader's status
  std::vector<std::string> names;  // the names the learner visited
  bool same = false;               // bit-identical w, h and predictions
  std::string difference;          // where they first differed
};

// Saves `a` (through a SkipVisitor that leaves out `skip` on loading),
// writes the checkpoint to a file, reads it back and loads it into `b`.
template <typename Learner>
Status SaveLoad(Learner& a, Learner& b, const std::string& tag, const std::string& skip,
                std::vector<std::string>* names) {
  CheckpointWriter writer;
  StateSaver saver("learner/", &writer);
  SkipVisitor record(saver, "");
  a.visit_state(record);
  if (names != nullptr) *names = record.seen;
  const std::string path = TempPath(tag);
  if (Status s = writer.write_atomically(path); !s.ok()) return s;
  Result<Checkpoint> c = Checkpoint::read(path);
  if (!c.ok()) return c.status();
  StateLoader loader("learner/", c.value());
  SkipVisitor skipping(loader, skip);
  b.visit_state(skipping);
  return loader.status();
}

// The comparison of two learners after the same steps.
template <typename Learner>
void Compare(const Learner& a, const Learner& b, Resumed* r) {
  using Real = std::remove_cvref_t<decltype(a.w().data()[0])>;
  ::testing::AssertionResult w = SameBits<Real>(a.w().data(), b.w().data());
  if (!w) {
    r->same = false;
    r->difference = std::string("w: ") + w.message();
    return;
  }
  if (a.has_h()) {
    std::vector<double> ha(a.n_features() * (a.w().n_demons())), hb(ha.size());
    a.copy_h(ha);
    b.copy_h(hb);
    ::testing::AssertionResult h = SameBits<double>(ha, hb);
    if (!h) {
      r->same = false;
      r->difference = std::string("h: ") + h.message();
    }
  }
}

// kSteps random off-policy steps on a prediction learner, a checkpoint, and
// kSteps more on it and on a fresh learner loaded from the checkpoint.
template <typename Real>
Resumed ResumePrediction(const LearnerSpec& spec, const std::string& tag, unsigned seed,
                         const std::string& skip = "") {
  Resumed r;
  auto made_a = make_prediction_learner<Real>(spec, kFeatures, kDemons);
  auto made_b = make_prediction_learner<Real>(spec, kFeatures, kDemons);
  EXPECT_TRUE(made_a.ok() && made_b.ok()) << made_a.status().message();
  if (!made_a.ok() || !made_b.ok()) return r;
  PredictionLearner<Real>& a = *made_a.value();
  PredictionLearner<Real>& b = *made_b.value();
  testing::TrajectoryOptions o;
  o.n_features = kFeatures;
  o.n_demons = kDemons;
  o.random_interest = true;
  o.p_end = 0.08;
  testing::RandomTrajectory trajectory(o, seed);
  const Transition* last = nullptr;  // valid until the next step
  for (std::size_t s = 0; s < kSteps; ++s) {
    const testing::RandomStep& step = trajectory.next();
    a.update(step.t, step.C, step.Z);
    last = &step.t;
  }
  r.load = SaveLoad(a, b, tag, skip, &r.names);
  if (!r.load.ok()) return r;
  r.same = true;
  // What the last update touched, as the loaded learner reports it.
  const double ma0 = a.max_abs_touched(*last), mb0 = b.max_abs_touched(*last);
  if (std::memcmp(&ma0, &mb0, sizeof ma0) != 0) {
    r.same = false;
    r.difference = "max_abs_touched right after loading: " + std::to_string(ma0) + " vs " +
                   std::to_string(mb0);
    return r;
  }
  std::vector<double> ya(kDemons), yb(kDemons);
  for (std::size_t s = 0; s < kSteps && r.same; ++s) {
    const testing::RandomStep& step = trajectory.next();
    a.predict(step.t.x_t, ya);
    b.predict(step.t.x_t, yb);
    if (!SameBits<double>(ya, yb)) {
      r.same = false;
      r.difference = "prediction at step " + std::to_string(s);
      break;
    }
    a.update(step.t, step.C, step.Z);
    b.update(step.t, step.C, step.Z);
    const double ma = a.max_abs_touched(step.t), mb = b.max_abs_touched(step.t);
    if (std::memcmp(&ma, &mb, sizeof ma) != 0) {
      r.same = false;
      r.difference = "max_abs_touched at step " + std::to_string(s) + ": " + std::to_string(ma) +
                     " vs " + std::to_string(mb);
    }
  }
  if (r.same) Compare(a, b, &r);
  return r;
}

// Random control steps: phi(s, a) random and sparse for kActions actions,
// episodes that end at random (sometimes with no next state at all), an
// epsilon-greedy behaviour (greedy in the given learner's weights with
// probability 0.6, so that the greedy learners' traces live for a while) with
// a random probability b_t, a random target distribution.
class RandomControlSteps {
 public:
  explicit RandomControlSteps(unsigned seed) : rng_(seed) {
    for (auto& state : phi_)
      for (SparseVector& v : state) v = SparseVector(kFeatures);
  }

  template <typename Real>
  const ActionTransition& next(const ControlLearner<Real>* behaviour) {
    const double gamma_t = first_ ? 0.0 : t_.gamma_tp1;
    first_ = false;
    if (gamma_t == 0.0) Fill(cur_);
    Fill(1 - cur_);
    t_.phi_t = views_[cur_];
    t_.a_t = U(0, 1) < 0.6 ? behaviour->greedy_action(t_.phi_t) : Action();
    t_.b_t = U(0.2, 1.0);
    t_.pi_t = U(0, 1) < 0.1 ? 0.0 : U(0, 1);
    const bool end = U(0, 1) < 0.1;
    t_.gamma_t = gamma_t;
    t_.gamma_tp1 = end ? 0.0 : U(0.5, 0.99);
    double sum = 0.0;
    for (double& p : pi_tp1_) sum += (p = U(0, 1));
    for (double& p : pi_tp1_) p /= sum;
    if (end && U(0, 1) < 0.5) {
      t_.phi_tp1 = {};
      t_.pi_tp1 = {};
    } else {
      t_.phi_tp1 = views_[1 - cur_];
      t_.pi_tp1 = pi_tp1_;
    }
    t_.a_tp1 = Action();
    t_.lambda = U(0.1, 0.95);
    cumulant = U(-1, 1);
    terminal = U(-1, 1);
    cur_ = 1 - cur_;
    return t_;
  }
  double cumulant = 0.0, terminal = 0.0;

 private:
  double U(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  std::size_t Action() { return std::uniform_int_distribution<std::size_t>(0, kActions - 1)(rng_); }
  void Fill(int s) {
    for (std::size_t a = 0; a < kActions; ++a) {
      SparseVector& v = phi_[s][a];
      v.clear();
      const bool binary = U(0, 1) < 0.5;
      for (std::size_t i = 0; i < kFeatures; ++i) {
        if (U(0, 1) >= 0.3) continue;
        if (binary)
          v.push_back(static_cast<FeatureIndex>(i));
        else
          v.push_back(static_cast<FeatureIndex>(i), U(0, 1) < 0.8 ? U(0.2, 1.5) : -U(0.2, 1.0));
      }
      if (v.empty()) v.push_back(static_cast<FeatureIndex>(Action() * 5));
      views_[s][a] = v;
    }
  }

  std::mt19937 rng_;
  std::array<std::array<SparseVector, kActions>, 2> phi_;
  std::array<std::array<SparseView, kActions>, 2> views_;
  std::array<double, kActions> pi_tp1_{};
  ActionTransition t_;
  int cur_ = 0;
  bool first_ = true;
};

// As ResumePrediction, for a control learner.
template <typename Real>
Resumed ResumeControl(const LearnerSpec& spec, const std::string& tag, unsigned seed,
                      const std::string& skip = "") {
  Resumed r;
  auto made_a = make_control_learner<Real>(spec, kFeatures, kActions);
  auto made_b = make_control_learner<Real>(spec, kFeatures, kActions);
  EXPECT_TRUE(made_a.ok() && made_b.ok()) << made_a.status().message();
  if (!made_a.ok() || !made_b.ok()) return r;
  ControlLearner<Real>& a = *made_a.value();
  ControlLearner<Real>& b = *made_b.value();
  RandomControlSteps steps(seed);
  const ActionTransition* last = nullptr;  // valid until the next step
  for (std::size_t s = 0; s < kSteps; ++s) {
    const ActionTransition& t = steps.next(&a);
    a.update(t, steps.cumulant, steps.terminal);
    last = &t;
  }
  r.load = SaveLoad(a, b, tag, skip, &r.names);
  if (!r.load.ok()) return r;
  r.same = true;
  const double ma0 = a.max_abs_touched(*last), mb0 = b.max_abs_touched(*last);
  if (std::memcmp(&ma0, &mb0, sizeof ma0) != 0) {
    r.same = false;
    r.difference = "max_abs_touched right after loading: " + std::to_string(ma0) + " vs " +
                   std::to_string(mb0);
    return r;
  }
  std::array<double, kActions> qa{}, qb{};
  for (std::size_t s = 0; s < kSteps && r.same; ++s) {
    const ActionTransition& t = steps.next(&a);
    a.action_values(t.phi_t, qa);
    b.action_values(t.phi_t, qb);
    if (!SameBits<double>(qa, qb)) {
      r.same = false;
      r.difference = "action values at step " + std::to_string(s);
      break;
    }
    a.update(t, steps.cumulant, steps.terminal);
    b.update(t, steps.cumulant, steps.terminal);
    const double ma = a.max_abs_touched(t), mb = b.max_abs_touched(t);
    if (std::memcmp(&ma, &mb, sizeof ma) != 0) {
      r.same = false;
      r.difference = "max_abs_touched at step " + std::to_string(s) + ": " + std::to_string(ma) +
                     " vs " + std::to_string(mb);
    }
  }
  if (r.same) Compare(a, b, &r);
  return r;
}

// One case: a learner of the registry, a weight precision and a trace kind.
struct Case {
  std::string name;
  bool control;
  bool is_float;
  bool dense;
};

// How gtest and ctest show a case (instead of its bytes).
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.name << (c.is_float ? " float" : " double") << (c.dense ? " dense" : " sparse");
}

std::vector<Case> AllCases() {
  std::vector<Case> out;
  for (const LearnerInfo& info : learners())
    for (bool is_float : {false, true})
      for (bool dense : {false, true})
        out.push_back({std::string(info.name), info.control, is_float, dense});
  return out;
}

std::string CaseName(const ::testing::TestParamInfo<Case>& p) {
  std::string n = p.param.name + (p.param.is_float ? "_float" : "_double") +
                  (p.param.dense ? "_dense" : "_sparse");
  for (char& ch : n)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return n;
}

Resumed Resume(const Case& c, const std::string& skip, unsigned seed) {
  const LearnerSpec spec = SpecFor(c.name, c.dense);
  const std::string tag = CaseName({c, 0}) + "_" + skip + "_" + std::to_string(seed);
  if (c.control)
    return c.is_float ? ResumeControl<float>(spec, tag, seed, skip)
                      : ResumeControl<double>(spec, tag, seed, skip);
  return c.is_float ? ResumePrediction<float>(spec, tag, seed, skip)
                    : ResumePrediction<double>(spec, tag, seed, skip);
}

class LearnerStateTest : public ::testing::TestWithParam<Case> {};

// Saved after 50 random off-policy steps and loaded into a fresh learner,
// the learner then takes the same 50 steps bit for bit: predictions before
// every step, max_abs_touched after it, and w and h at the end. Several
// streams, so that the checkpoint falls at different points of an episode.
TEST_P(LearnerStateTest, ResumesBitIdenticalFromACheckpointFile) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Resumed r = Resume(GetParam(), "", seed);
    ASSERT_TRUE(r.load.ok()) << r.load.message();
    EXPECT_TRUE(r.same) << "seed " << seed << ": " << r.difference;
    EXPECT_EQ(r.names.front(), "w");
  }
}

// The harness is sensitive to every piece of state: leaving out any one of
// the arrays a learner visits (the loaded learner keeps its fresh value
// there) makes the resumed run differ, or the load fail, on at least one of
// a few streams. The only exceptions are counters and caches that no update
// reads (the trace's eviction count, PTD's renormalisation count, and PTD's
// h_term_max, which only max_abs_touched reads, and only when a row outside
// x, x' and z has the largest weight) and pieces that a short stream need not
// reach (TDRC's epochs, which change only after about 17,000 steps here and
// are tested below with a fast decay).
TEST_P(LearnerStateTest, LeavingOutAnyPieceOfStateChangesTheResult) {
  const Case& c = GetParam();
  const Resumed full = Resume(c, "", 1);
  ASSERT_TRUE(full.load.ok()) << full.load.message();
  const std::set<std::string> may_not_matter = {"renormalisations", "h_epoch", "epoch_now",
                                                "last_epoch_scale", "h_term_max"};
  for (const std::string& name : full.names) {
    if (may_not_matter.count(name) != 0) continue;
    bool detected = false;
    for (unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
      const Resumed r = Resume(c, name, seed);
      if (!r.load.ok() || !r.same) {
        detected = true;
        break;
      }
    }
    EXPECT_TRUE(detected) << "leaving out '" << name << "' did not change the result";
  }
}

INSTANTIATE_TEST_SUITE_P(AllLearners, LearnerStateTest, ::testing::ValuesIn(AllCases()), CaseName);

// Every learner of the catalogue is covered: 15 prediction and 7 control
// learners, each in four variants.
TEST(LearnerStateCoverageTest, EveryLearnerOfTheRegistryIsACase) {
  std::size_t prediction = 0, control = 0;
  for (const LearnerInfo& info : learners()) (info.control ? control : prediction) += 1;
  EXPECT_EQ(prediction, 15u);
  EXPECT_EQ(control, 7u);
  EXPECT_EQ(AllCases().size(), 4 * (prediction + control));
}

// The state each learner visits, by name (docs/checkpoint.md lists it).
TEST(LearnerStateCoverageTest, EachLearnerVisitsItsDocumentedState) {
  const std::map<std::string, std::vector<std::string>> expected = {
      {"td", {"w", "z"}},
      {"gtd", {"w", "z", "h"}},
      {"gtd2", {"w", "z", "h"}},
      {"htd", {"w", "z", "z_b", "h"}},
      {"pgtd", {"w", "z", "h"}},
      {"pgtd2", {"w", "z", "h"}},
      {"etd", {"w", "z", "F", "rho_tm1"}},
      {"etdb", {"w", "z", "F", "rho_tm1"}},
      {"abtd", {"w", "z", "nu_pi_tm1"}},
      {"ptd", {"w", "z", "h_tilde", "h_scale", "h_support", "h_term_max", "renormalisations"}},
      {"tb", {"w", "z", "pi_tm1"}},
      {"vtrace", {"w", "z", "rho_tm1"}},
      {"totd", {"w", "e_hat", "e_is_zero", "v_old"}},
      {"togtd", {"w", "e_hat", "e_grad", "e_hat_h", "e_is_zero", "rho_tm1", "h", "v_old"}},
      {"tdrc", {"w", "z", "h_tilde", "h_scale", "h_epoch", "epoch_now", "last_epoch_scale"}},
      {"gq", {"w", "e", "h"}},
      {"greedy-gq", {"w", "e", "h"}},
      {"q", {"w"}},
      {"watkins-q", {"w", "e"}},
      {"greedy-abq", {"w", "e"}},
      {"sarsa", {"w", "e"}},
      {"expected-sarsa", {"w"}},
  };
  for (const LearnerInfo& info : learners()) {
    const Case c{std::string(info.name), info.control, false, false};
    const Resumed r = Resume(c, "", 1);
    ASSERT_TRUE(expected.count(c.name)) << c.name;
    EXPECT_EQ(r.names, expected.at(c.name)) << c.name;
  }
}

// TDRC's lazy epochs are state too: with alpha_h beta = 0.9999 the scale of h
// falls below 2^-511 (double) or 2^-63 (float) within the first 50 steps,
// new epochs begin, and a resumed learner still matches bit for bit.
TEST(LearnerStateTdrcTest, ResumesAcrossEpochs) {
  for (bool is_float : {false, true}) {
    for (bool dense : {false, true}) {
      LearnerSpec spec = SpecFor("tdrc", dense);
      spec.params.alpha_h = 0.9999;  // the scale of h decays by 1e-4 a step
      spec.params.tdrc_beta = 1.0;
      const std::string tag =
          std::string("tdrc_epochs_") + (is_float ? "f" : "d") + (dense ? "dense" : "sparse");
      const Resumed r =
          is_float ? ResumePrediction<float>(spec, tag, 7) : ResumePrediction<double>(spec, tag, 7);
      ASSERT_TRUE(r.load.ok()) << r.load.message();
      EXPECT_TRUE(r.same) << r.difference;
      Result<Checkpoint> c = Checkpoint::read(TempPath(tag));
      ASSERT_TRUE(c.ok());
      Result<std::span<const std::uint32_t>> epoch = c.value().u32("learner/epoch_now", 1);
      ASSERT_TRUE(epoch.ok()) << epoch.status().message();
      EXPECT_GT(epoch.value()[0], 0u) << "no epoch began: the test does not reach the case";
      // Leaving out the epochs now changes the result.
      bool detected = false;
      for (const char* skip : {"h_epoch", "epoch_now", "last_epoch_scale"}) {
        const Resumed s = is_float ? ResumePrediction<float>(spec, tag, 7, skip)
                                   : ResumePrediction<double>(spec, tag, 7, skip);
        detected = detected || !s.load.ok() || !s.same;
      }
      EXPECT_TRUE(detected);
    }
  }
}

// ---- the loader's errors --------------------------------------------------------

// Writes the state of a GTD learner after a few steps, leaving out `skip`,
// and returns the checkpoint read back.
Checkpoint SavedGtd(const std::string& tag, const std::string& skip = "", bool dense = false,
                    std::size_t n_features = kFeatures) {
  auto l = make_prediction_learner<double>(SpecFor("gtd", dense), n_features, 1).value();
  testing::TrajectoryOptions o;
  o.n_features = n_features;
  testing::RandomTrajectory trajectory(o, 5);
  for (int s = 0; s < 10; ++s) {
    const testing::RandomStep& step = trajectory.next();
    l->update(step.t, step.C, step.Z);
  }
  CheckpointWriter writer;
  StateSaver saver("g/", &writer);
  SkipVisitor skipping(saver, skip);
  l->visit_state(skipping);
  EXPECT_TRUE(writer.write_atomically(TempPath(tag)).ok());
  Result<Checkpoint> c = Checkpoint::read(TempPath(tag));
  EXPECT_TRUE(c.ok()) << c.status().message();
  return std::move(c).value();
}

Status LoadGtd(const Checkpoint& c, bool dense = false, std::size_t n_features = kFeatures) {
  auto l = make_prediction_learner<double>(SpecFor("gtd", dense), n_features, 1).value();
  StateLoader loader("g/", c);
  l->visit_state(loader);
  return loader.status();
}

TEST(LearnerStateLoaderTest, AMissingSectionFailsNamingIt) {
  EXPECT_TRUE(LoadGtd(SavedGtd("complete")).ok());
  for (const char* skip : {"w", "h", "z"}) {
    const Status s = LoadGtd(SavedGtd(std::string("missing_") + skip, skip));
    ASSERT_FALSE(s.ok()) << skip;
    EXPECT_EQ(s.code(), Status::Code::kNotFound);
    const std::string section =
        std::string("'g/") + skip + (skip == std::string("z") ? "/index'" : "'");
    EXPECT_THAT(s.message(), HasSubstr(section)) << s.message();
  }
}

TEST(LearnerStateLoaderTest, AWrongSizeFailsNamingTheSection) {
  const Checkpoint c = SavedGtd("size", "", false, kFeatures);
  const Status s = LoadGtd(c, false, kFeatures + 1);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("'g/w'"));
  EXPECT_THAT(s.message(), HasSubstr("expected 17"));
  // A dense trace of another size, after w of the right size.
  auto l = make_prediction_learner<double>(SpecFor("td", true), kFeatures, 1).value();
  CheckpointWriter writer;
  std::vector<double> w(kFeatures), z(kFeatures - 1, 0.5);
  writer.add_f64("g/w", w);
  writer.add_f64("g/z/dense", z);
  ASSERT_TRUE(writer.write_atomically(TempPath("dense_size2")).ok());
  Result<Checkpoint> c2 = Checkpoint::read(TempPath("dense_size2"));
  ASSERT_TRUE(c2.ok());
  StateLoader loader("g/", c2.value());
  l->visit_state(loader);
  ASSERT_FALSE(loader.status().ok());
  EXPECT_THAT(loader.status().message(), HasSubstr("'g/z/dense'"));
  EXPECT_THAT(loader.status().message(), HasSubstr("15"));
}

TEST(LearnerStateLoaderTest, AnotherPrecisionOrTraceKindFails) {
  // Saved with double weights, loaded with float ones.
  const Checkpoint c = SavedGtd("precision");
  auto f = make_prediction_learner<float>(SpecFor("gtd", false), kFeatures, 1).value();
  StateLoader loader("g/", c);
  f->visit_state(loader);
  ASSERT_FALSE(loader.status().ok());
  EXPECT_THAT(loader.status().message(), HasSubstr("'g/w' is float64, not float32"));
  // Saved with a sparse trace, loaded with a dense one.
  const Status s = LoadGtd(c, /*dense=*/true);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("'g/z/dense'"));
}

TEST(LearnerStateLoaderTest, TheFirstProblemIsKeptAndLaterVisitsDoNothing) {
  const Checkpoint c = SavedGtd("first", "w");
  auto l = make_prediction_learner<double>(SpecFor("gtd", false), kFeatures, 1).value();
  StateLoader loader("g/", c);
  l->visit_state(loader);
  ASSERT_FALSE(loader.status().ok());
  EXPECT_THAT(loader.status().message(), HasSubstr("'g/w'"));
  EXPECT_FALSE(loader.ok());
  // h and z were present but not loaded.
  std::vector<double> h(kFeatures);
  l->copy_h(h);
  for (double v : h) EXPECT_EQ(v, 0.0);
  double value = 1.0;
  loader.visit("h", std::span<double>(&value, 1));
  EXPECT_EQ(value, 1.0);
  loader.fail("z", "a later problem");
  EXPECT_THAT(loader.status().message(), HasSubstr("'g/w'"));
}

// A checkpoint of a TD learner whose sparse trace has the given entries.
Status LoadTdWithTrace(const std::string& tag, std::vector<std::uint32_t> index,
                       std::vector<double> value, std::size_t max_entries = 8) {
  CheckpointWriter writer;
  std::vector<double> w(kFeatures);
  std::vector<std::int64_t> evicted = {0};
  writer.add_f64("t/w", w);
  writer.add_u32("t/z/index", index);
  writer.add_f64("t/z/value", value);
  writer.add_i64("t/z/evicted", evicted);
  EXPECT_TRUE(writer.write_atomically(TempPath(tag)).ok());
  Result<Checkpoint> c = Checkpoint::read(TempPath(tag));
  EXPECT_TRUE(c.ok());
  LearnerSpec spec = SpecFor("td", false);
  spec.trace.max_entries = max_entries;
  auto l = make_prediction_learner<double>(spec, kFeatures, 1).value();
  StateLoader loader("t/", c.value());
  l->visit_state(loader);
  return loader.status();
}

TEST(LearnerStateLoaderTest, SparseTraceEntriesAreChecked) {
  EXPECT_TRUE(LoadTdWithTrace("trace_ok", {3, 1, 7}, {0.5, -1.0, 2.0}).ok());
  Status s = LoadTdWithTrace("trace_range", {3, 16}, {0.5, 1.0});
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("'t/z/index'"));
  EXPECT_THAT(s.message(), HasSubstr("index 16"));
  s = LoadTdWithTrace("trace_dup", {3, 5, 3}, {0.5, 1.0, 2.0});
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("'t/z/index'"));
  EXPECT_THAT(s.message(), HasSubstr("index 3 appears more than once"));
  s = LoadTdWithTrace("trace_cap", {1, 2, 3}, {1.0, 1.0, 1.0}, 2);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("at most 2"));
  s = LoadTdWithTrace("trace_values", {1, 2, 3}, {1.0, 1.0});
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("'t/z/value'"));
}

// The entries come back in their stored order, with the eviction count.
TEST(LearnerStateLoaderTest, SparseTraceKeepsItsOrderAndEvictions) {
  TraceOptions o{.threshold = 0.0, .max_entries = 3};
  SparseTrace z(kFeatures, o);
  SparseVector x(kFeatures);
  for (FeatureIndex i : {9u, 2u, 5u, 11u}) x.push_back(i, 1.0 + i);
  z.add(x, 1.0);  // 4 entries, the cap keeps 3
  ASSERT_EQ(z.evicted(), 1u);
  CheckpointWriter writer;
  StateSaver saver("", &writer);
  z.visit_state(saver, "z");
  ASSERT_TRUE(writer.write_atomically(TempPath("order")).ok());
  Result<Checkpoint> c = Checkpoint::read(TempPath("order"));
  ASSERT_TRUE(c.ok());
  SparseTrace y(kFeatures, o);
  StateLoader loader("", c.value());
  y.visit_state(loader, "z");
  ASSERT_TRUE(loader.status().ok()) << loader.status().message();
  ASSERT_EQ(y.size(), z.size());
  for (std::size_t j = 0; j < z.size(); ++j) {
    EXPECT_EQ(y.entries()[j].index, z.entries()[j].index);
    EXPECT_EQ(y.entries()[j].value, z.entries()[j].value);
    EXPECT_EQ(y.value(z.entries()[j].index), z.entries()[j].value);
  }
  EXPECT_EQ(y.evicted(), 1u);
}

TEST(LearnerStateLoaderTest, DenseTraceAssignKnowsWhenItIsZero) {
  DenseTrace z(4, TraceOptions{.kind = TraceOptions::Kind::kDense});
  const std::vector<double> v = {0.0, 2.0, 0.0, -1.0};
  z.assign(v);
  EXPECT_EQ(z.size(), 2u);
  EXPECT_EQ(z.value(1), 2.0);
  z.assign(std::vector<double>(4, 0.0));
  EXPECT_EQ(z.size(), 0u);
  SparseVector x(4);
  x.push_back(1);
  EXPECT_EQ(z.dot(x), 0.0);
}

TEST(LearnerStateLoaderTest, FlagsAndPtdSupportAreChecked) {
  // A true online TD checkpoint whose flag is 2.
  {
    auto l = make_prediction_learner<double>(SpecFor("totd", false), kFeatures, 1).value();
    std::vector<std::uint32_t> two = {2};
    CheckpointWriter bad;
    std::vector<double> w(kFeatures), v_old(1);
    std::vector<std::uint32_t> none;
    std::vector<double> no_values;
    std::vector<std::int64_t> zero = {0};
    bad.add_f64("w", w);
    bad.add_u32("e_hat/index", none);
    bad.add_f64("e_hat/value", no_values);
    bad.add_i64("e_hat/evicted", zero);
    bad.add_u32("e_is_zero", two);
    bad.add_f64("v_old", v_old);
    ASSERT_TRUE(bad.write_atomically(TempPath("flag")).ok());
    Result<Checkpoint> c = Checkpoint::read(TempPath("flag"));
    ASSERT_TRUE(c.ok());
    StateLoader loader("", c.value());
    l->visit_state(loader);
    ASSERT_FALSE(loader.status().ok());
    EXPECT_THAT(loader.status().message(), HasSubstr("'e_is_zero'"));
    EXPECT_THAT(loader.status().message(), HasSubstr("flag"));
  }
  // A PTD checkpoint whose support lists a row twice, or leaves out a row of h.
  auto ptd = make_prediction_learner<double>(SpecFor("ptd", false), kFeatures, 1).value();
  testing::TrajectoryOptions o;
  o.n_features = kFeatures;
  o.p_end = 0.0;
  o.on_policy = true;  // rho = 1: h is never cut
  testing::RandomTrajectory trajectory(o, 3);
  for (int s = 0; s < 5; ++s) {
    const testing::RandomStep& step = trajectory.next();
    ptd->update(step.t, step.C, step.Z);
  }
  ASSERT_TRUE(ptd->has_h());
  for (int variant = 0; variant < 2; ++variant) {
    CheckpointWriter writer;
    StateSaver saver("", &writer);
    // Tampers with the support on its way to the saver.
    class Tamper final : public StateVisitor {
     public:
      Tamper(StateVisitor& inner, int variant) : inner_(&inner), variant_(variant) {}
      void visit(std::string_view n, std::span<float> v) override { inner_->visit(n, v); }
      void visit(std::string_view n, std::span<double> v) override { inner_->visit(n, v); }
      void visit(std::string_view n, std::span<std::uint64_t> v) override { inner_->visit(n, v); }
      void visit(std::string_view n, std::span<std::uint32_t> v) override { inner_->visit(n, v); }
      void visit(std::string_view n, double& v) override { inner_->visit(n, v); }
      void visit(std::string_view n, std::uint64_t& v) override { inner_->visit(n, v); }
      void visit(std::string_view n, std::uint32_t& v) override { inner_->visit(n, v); }
      void visit(std::string_view n, bool& v) override { inner_->visit(n, v); }
      void visit(std::string_view n, std::vector<double>& v) override { inner_->visit(n, v); }
      void visit(std::string_view n, std::vector<std::int64_t>& v) override { inner_->visit(n, v); }
      void visit(std::string_view n, std::vector<std::uint32_t>& v) override {
        std::vector<std::uint32_t> copy = v;
        if (n == "h_support" && !copy.empty()) {
          if (variant_ == 0)
            copy.push_back(copy.front());
          else
            copy.pop_back();
        }
        inner_->visit(n, copy);
      }
      bool loading() const override { return false; }
      bool ok() const override { return true; }
      void fail(std::string_view, std::string_view) override {}

     private:
      StateVisitor* inner_;
      int variant_;
    } tamper(saver, variant);
    ptd->visit_state(tamper);
    const std::string tag = "ptd_support_" + std::to_string(variant);
    ASSERT_TRUE(writer.write_atomically(TempPath(tag)).ok());
    Result<Checkpoint> c = Checkpoint::read(TempPath(tag));
    ASSERT_TRUE(c.ok());
    auto fresh = make_prediction_learner<double>(SpecFor("ptd", false), kFeatures, 1).value();
    StateLoader loader("", c.value());
    fresh->visit_state(loader);
    ASSERT_FALSE(loader.status().ok()) << variant;
    EXPECT_THAT(loader.status().message(), HasSubstr("'h_support'"));
    EXPECT_THAT(loader.status().message(), HasSubstr(variant == 0 ? "listed twice" : "not listed"));
  }
}

// A prefixed visitor puts its prefix before every name, in both directions.
TEST(LearnerStateLoaderTest, PrefixedVisitorPrefixesEveryName) {
  auto a = make_prediction_learner<double>(SpecFor("etd", false), kFeatures, 2).value();
  CheckpointWriter writer;
  StateSaver saver("all/", &writer);
  PrefixedVisitor part("group7/", saver);
  a->visit_state(part);
  ASSERT_TRUE(writer.write_atomically(TempPath("prefixed")).ok());
  Result<Checkpoint> c = Checkpoint::read(TempPath("prefixed"));
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.value().names(), (std::vector<std::string>{
                                   "all/group7/w", "all/group7/z/index", "all/group7/z/value",
                                   "all/group7/z/evicted", "all/group7/F", "all/group7/rho_tm1"}));
  auto b = make_prediction_learner<double>(SpecFor("etd", false), kFeatures, 2).value();
  StateLoader loader("all/", c.value());
  PrefixedVisitor load_part("group7/", loader);
  EXPECT_TRUE(load_part.loading());
  b->visit_state(load_part);
  EXPECT_TRUE(loader.status().ok()) << loader.status().message();
  load_part.fail("F", "made up");
  EXPECT_THAT(loader.status().message(), HasSubstr("'all/group7/F': made up"));
}

}  // namespace
}  // namespace horde
