// Runs stopped from outside (RunnerOptions::stop, Runner::request_stop) and
// the run's files on odd disks: a FIFO named like the checkpoint, the
// temporaries that killed processes left, a thinned predictions file.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <string>
#include <vector>

#include "horde/run/observers.h"
#include "horde/run/runner.h"
#include "horde/run/stop_signals.h"
#include "run/run_test_util.h"

namespace horde {
namespace {

using testing::MakeHorde;
using testing::RandomScript;
using testing::ScriptStream;
using testing::Slurp;
using testing::TempFolder;

std::size_t Lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

// Calls `act` when the run reaches step `at`.
struct AtStep final : RunObserver {
  AtStep(std::uint64_t t, std::function<void()> f) : at(t), act(std::move(f)) {}
  Status on_step(const RunStep& step) override {
    ++steps;
    if (step.t == at) act();
    return Status::Ok();
  }
  std::uint64_t at;
  std::function<void()> act;
  std::uint64_t steps = 0;
};

TEST(RunnerStop, TheStopFlagEndsTheRunAfterAWholeStepWithTheStateSaved) {
  TempFolder dir;
  auto h = MakeHorde();
  ScriptStream stream(RandomScript(50, 3, false));
  std::atomic<int> flag{0};
  auto runner = Runner::create(*h, {.checkpoint_dir = dir / "ck", .stop = &flag}).value();
  PredictionCsv csv(dir / "p.csv", {0, 1});
  AtStep at(9, [&] { flag.store(SIGTERM); });
  runner->add_observer(&csv);
  runner->add_observer(&at);
  auto s = runner->run(stream);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s.value().learned_rows, 10u);  // step 9 was finished, step 10 never read
  EXPECT_EQ(at.steps, 10u);
  EXPECT_EQ(s.value().stop_signal, SIGTERM);
  EXPECT_FALSE(s.value().ended_by_stream);
  EXPECT_EQ(s.value().checkpoint, dir / "ck/horde.ckpt");
  EXPECT_EQ(Lines(Slurp(dir / "p.csv")), 11u);  // the header and 10 whole rows
  auto resumed = MakeHorde();
  ASSERT_TRUE(resumed->restore(dir / "ck/horde.ckpt").ok());
  EXPECT_EQ(resumed->counters().observations, 10u);
  EXPECT_EQ(stop_text(s.value(), dir / "ck"),
            "stopped by SIGTERM after 10 steps; the state is saved to " + (dir / "ck/horde.ckpt") +
                " (resume with --resume " + (dir / "ck") + ")");
}

TEST(RunnerStop, RequestStopEndsTheRunItStopsAndIsThenUsedUp) {
  auto h = MakeHorde();
  auto runner = Runner::create(*h, {}).value();
  AtStep at(4, [&] { runner->request_stop(SIGINT); });
  runner->add_observer(&at);
  ScriptStream first(RandomScript(30, 4, false));
  auto s = runner->run(first);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s.value().learned_rows, 5u);
  EXPECT_EQ(s.value().stop_signal, SIGINT);
  EXPECT_EQ(stop_text(s.value(), ""),
            "stopped by SIGINT after 5 steps; no --checkpoint: the 5 steps learned are not saved");
  at.at = 1000;  // the next run goes to the end of its stream
  ScriptStream second(RandomScript(30, 5, false));
  auto s2 = runner->run(second);
  ASSERT_TRUE(s2.ok()) << s2.status().message();
  EXPECT_EQ(s2.value().learned_rows, 30u);
  EXPECT_EQ(s2.value().stop_signal, 0);
  EXPECT_TRUE(s2.value().ended_by_stream);
}

TEST(RunnerStop, AFlagSetBeforeTheRunStopsItBeforeItsFirstStep) {
  TempFolder dir;
  auto h = MakeHorde();
  std::atomic<int> flag{SIGHUP};
  auto runner = Runner::create(*h, {.checkpoint_dir = dir / "ck", .stop = &flag}).value();
  ScriptStream stream(RandomScript(30, 4, false));
  auto s = runner->run(stream);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s.value().learned_rows, 0u);
  EXPECT_EQ(s.value().stop_signal, SIGHUP);
  EXPECT_TRUE(std::filesystem::exists(dir / "ck/horde.ckpt"));
}

TEST(RunnerStop, AFifoNamedLikeTheCheckpointIsRefusedWithoutBlocking) {
  TempFolder dir;
  std::filesystem::create_directories(dir / "ck");
  const std::string fifo = dir / "ck/horde.ckpt";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  auto h = MakeHorde();
  auto pending = std::async(std::launch::async, [&] {
    auto r = Runner::create(*h, {.resume_dir = dir / "ck"});
    return r.ok() ? std::string("ok") : r.status().message();
  });
  if (pending.wait_for(std::chrono::seconds(5)) != std::future_status::ready) {
    // Blocked in open(): a writer lets it go, and the test fails.
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
    ADD_FAILURE() << "opening a FIFO as the checkpoint blocked";
  }
  const std::string message = pending.get();
  EXPECT_NE(message.find(fifo + ": not a regular file"), std::string::npos) << message;
  EXPECT_EQ(h->counters().observations, 0u);
}

// A process id that no running process has: a child that has exited and
// been waited for.
pid_t DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

TEST(RunnerStop, TemporariesOfDeadProcessesAreRemovedOnceAndSaid) {
  TempFolder dir;
  std::filesystem::create_directories(dir / "ck");
  const std::string dead = fmt::format("horde.ckpt.tmp-{}", DeadPid());
  const std::string alive = fmt::format("horde.ckpt.tmp-{}", ::getppid());
  for (const std::string& name : {dead, alive, std::string("horde.ckpt.tmp-12x"),
                                  std::string("other.tmp-1"), std::string("horde.ckpt.tmp-")})
    std::ofstream((dir / "ck/" + name)) << "half a checkpoint";
  auto h = MakeHorde();
  std::vector<std::string> warnings;
  auto runner = Runner::create(*h, {.checkpoint_dir = dir / "ck",
                                    .warn = [&](const std::string& m) { warnings.push_back(m); }});
  ASSERT_TRUE(runner.ok()) << runner.status().message();
  EXPECT_FALSE(std::filesystem::exists((dir / "ck/" + dead)));
  for (const char* kept : {"horde.ckpt.tmp-12x", "other.tmp-1", "horde.ckpt.tmp-"})
    EXPECT_TRUE(std::filesystem::exists((dir / "ck/" + std::string(kept)))) << kept;
  EXPECT_TRUE(std::filesystem::exists((dir / "ck/" + alive)));  // its process may be writing it
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], fmt::format("removed 1 temporary left by processes that died writing "
                                     "{}: {}",
                                     dir / "ck/horde.ckpt", dead));
}

TEST(PredictionCsvEvery, WritesOnlyEveryNthStepWithTheSameRows) {
  TempFolder dir;
  const auto rows = RandomScript(25, 6, false);
  for (const std::uint64_t every : {1u, 10u}) {
    auto h = MakeHorde();
    ScriptStream stream(rows);
    auto runner = Runner::create(*h, {}).value();
    PredictionCsv csv(dir / fmt::format("p{}.csv", every), {0, 1}, every);
    runner->add_observer(&csv);
    ASSERT_TRUE(runner->run(stream).ok());
  }
  std::istringstream all(Slurp(dir / "p1.csv")), thin(Slurp(dir / "p10.csv"));
  std::vector<std::string> kept, written;
  std::string line;
  for (std::size_t i = 0; std::getline(all, line); ++i)
    if (i == 0 || (i - 1) % 10 == 0) kept.push_back(line);  // the header, steps 0, 10, 20
  while (std::getline(thin, line)) written.push_back(line);
  EXPECT_EQ(written, kept);
  EXPECT_EQ(written.size(), 4u);
}

TEST(PredictionCsvRotation, PartsStartEachWithTheHeaderAndHoldTheWholeFilesRows) {
  TempFolder dir;
  const auto rows = RandomScript(8000, 8, false);  // about 440 KB of rows
  for (const std::uint64_t rotate : {0u, 100000u}) {
    auto h = MakeHorde();
    ScriptStream stream(rows);
    auto runner = Runner::create(*h, {}).value();
    PredictionCsv csv(dir / fmt::format("r{}.csv", rotate), {0, 1, 2});
    csv.rotate_every(rotate);
    runner->add_observer(&csv);
    ASSERT_TRUE(runner->run(stream).ok());
  }
  const std::string whole = Slurp(dir / "r0.csv");
  const std::string header = whole.substr(0, whole.find('\n') + 1);
  ASSERT_GT(whole.size(), 300000u);
  std::string joined;
  std::size_t parts = 0;
  for (;; ++parts) {
    const std::string name =
        parts == 0 ? dir / "r100000.csv" : dir / fmt::format("r100000.{}.csv", parts);
    if (!std::filesystem::exists(name)) break;
    const std::string part = Slurp(name);
    ASSERT_EQ(part.substr(0, header.size()), header) << name;
    joined += parts == 0 ? part : part.substr(header.size());
    // A part ends once it passes 100 kB, at a flush of at most 64 KiB.
    const bool last = !std::filesystem::exists(dir / fmt::format("r100000.{}.csv", parts + 1));
    if (!last) {
      EXPECT_GE(part.size(), 100000u) << name;
    }
    EXPECT_LT(part.size(), 100000u + 70000u) << name;
  }
  EXPECT_GE(parts, 3u);
  EXPECT_TRUE(joined == whole) << "the parts' rows are not the whole file's";
}

}  // namespace
}  // namespace horde
