// The live robot stream against a fake robot on the loopback address (and
// over a pipe pair): the hello, observations in both forms, actions in
// lockstep, the robot's own actions, malformed lines, the goodbye, abrupt
// disconnects, bad addresses and the real-time counters.
#include "horde/streams/live_stream.h"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/fake_robot.h"

namespace horde {
namespace {

using horde::testing::FakeHello;
using horde::testing::FakeRobot;
using horde::testing::FakeRobotScript;
using horde::testing::FakeRobotStep;
using horde::testing::FakeTrackOptions;
using ::testing::HasSubstr;
using ::testing::Not;
using json = nlohmann::json;

// Options whose warnings go to `warnings` instead of stderr.
LiveStreamOptions Quiet(std::ostringstream& warnings) {
  LiveStreamOptions o;
  o.connect_timeout_s = 5.0;
  o.warnings = &warnings;
  return o;
}

std::unique_ptr<LiveStream> Connect(const FakeRobot& robot, const LiveStreamOptions& options) {
  Result<std::unique_ptr<LiveStream>> s = LiveStream::connect(robot.address(), options);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? std::move(s).value() : nullptr;
}

FakeRobotScript Script(std::vector<FakeRobotStep> steps, double time_step = 0.1) {
  FakeRobotScript script;
  script.hello = FakeHello({"ir0", "ir1", "light"}, {"forward", "reverse", "rest"}, time_step);
  script.steps = std::move(steps);
  return script;
}

// A port on 127.0.0.1 that nothing listens on (bound, then released).
int ClosedPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  EXPECT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  ::close(fd);
  return ntohs(a.sin_port);
}

std::size_t CountLines(const std::string& s) {
  return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n'));
}

TEST(LiveStream, HelloGivesTheRobotsSensorsActionsAndTimeStep) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script({}, 0.03));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->info().robot, "fake");
  EXPECT_EQ(s->info().sensors, (std::vector<std::string>{"ir0", "ir1", "light"}));
  EXPECT_EQ(s->info().actions, (std::vector<std::string>{"forward", "reverse", "rest"}));
  EXPECT_DOUBLE_EQ(s->info().time_step, 0.03);
  EXPECT_THAT(s->info().source, HasSubstr(robot->address()));
  s.reset();
  robot->join();
  EXPECT_EQ(robot->error(), "");
}

TEST(LiveStream, BadHellosAreRejectedWithWhatIsWrong) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"not json", "not JSON"},
      {R"({"type":"observation","sensors":[1,2,3]})", R"(must have "type":"hello")"},
      {R"({"type":"hello","actions":["a"],"time_step":0.1})", R"("sensors" is missing)"},
      {R"({"type":"hello","sensors":[],"actions":["a"],"time_step":0.1})",
       R"("sensors" must be a non-empty array)"},
      {R"({"type":"hello","sensors":["x","x"],"actions":["a"],"time_step":0.1})",
       R"("sensors" names "x" twice)"},
      {R"({"type":"hello","sensors":["x"],"actions":[1],"time_step":0.1})",
       R"("actions"[0] must be a non-empty string)"},
      {R"({"type":"hello","sensors":["x"],"actions":["a"]})", R"("time_step" is missing)"},
      {R"({"type":"hello","sensors":["x"],"actions":["a"],"time_step":0})",
       R"("time_step" must be a number of seconds > 0)"},
  };
  for (const auto& [hello, problem] : cases) {
    std::ostringstream warnings;
    FakeRobotScript script;
    script.hello = hello;
    auto robot = FakeRobot::Serve(script);
    auto s = LiveStream::connect(robot->address(), Quiet(warnings));
    ASSERT_FALSE(s.ok()) << hello;
    EXPECT_THAT(s.status().message(), HasSubstr("line 1: bad hello"));
    EXPECT_THAT(s.status().message(), HasSubstr(problem));
    EXPECT_THAT(s.status().message(), HasSubstr(robot->address()));
    robot->join();
  }
}

TEST(LiveStream, ARobotThatHangsUpBeforeItsHelloIsAnError) {
  std::ostringstream warnings;
  FakeRobotScript script;
  script.hello = "";  // a blank line, which is skipped
  script.steps = {FakeRobotStep::Close()};
  auto robot = FakeRobot::Serve(script);
  auto s = LiveStream::connect(robot->address(), Quiet(warnings));
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("closed the connection before its hello"));
}

TEST(LiveStream, ReadsAnObservationArrayWithNullAsNaN) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script({
      FakeRobotStep::Observation({{"t", 0.5}, {"sensors", {1.25, nullptr, -3}}}),
      FakeRobotStep::Bye(),
  }));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3, 99.0);
  StreamStep step{.sensors = sensors};
  ASSERT_TRUE(s->next(step).value());
  EXPECT_DOUBLE_EQ(step.time, 0.5);
  EXPECT_DOUBLE_EQ(sensors[0], 1.25);
  EXPECT_TRUE(std::isnan(sensors[1]));
  EXPECT_DOUBLE_EQ(sensors[2], -3.0);
  EXPECT_FALSE(step.has_action);
  ASSERT_TRUE(s->act(2, 1.0).ok());
  EXPECT_FALSE(s->next(step).value());
  EXPECT_EQ(s->counters().observations, 1u);
  EXPECT_EQ(s->counters().malformed, 0u);
  EXPECT_EQ(warnings.str(), "");
}

TEST(LiveStream, ReadsAnObservationObjectWithMissingNamesAsNaN) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script({
      FakeRobotStep::Observation({{"sensors", {{"light", 7}, {"ir0", -1.5}}}}),
      FakeRobotStep::Bye(),
  }));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  ASSERT_TRUE(s->next(step).value());
  EXPECT_DOUBLE_EQ(sensors[0], -1.5);
  EXPECT_TRUE(std::isnan(sensors[1]));
  EXPECT_DOUBLE_EQ(sensors[2], 7.0);
  // Without "t" the time is the receive time since the hello.
  EXPECT_TRUE(std::isfinite(step.time));
  EXPECT_GE(step.time, 0.0);
  ASSERT_TRUE(s->act(0, 1.0).ok());
  EXPECT_FALSE(s->next(step).value());
}

TEST(LiveStream, AnswersEachObservationWithItsActionInLockstep) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script({
      FakeRobotStep::Observation({{"t", 0.1}, {"sensors", {1, 2, 3}}}),
      FakeRobotStep::Observation({{"t", 0.2}, {"sensors", {4, 5, 6}}}),
      FakeRobotStep::Observation({{"t", 0.3}, {"sensors", {7, 8, 9}}}),
      FakeRobotStep::Bye(),
  }));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  const std::size_t chosen[] = {0, 2, 1};
  std::vector<double> first;
  for (std::size_t a : chosen) {
    ASSERT_TRUE(s->next(step).value());
    first.push_back(sensors[0]);
    ASSERT_TRUE(s->act(a, 0.5).ok());
  }
  EXPECT_FALSE(s->next(step).value());
  EXPECT_EQ(first, (std::vector<double>{1, 4, 7}));
  s.reset();
  robot->join();
  EXPECT_EQ(robot->error(), "");
  const std::vector<json> actions = robot->actions();
  ASSERT_EQ(actions.size(), 3u);
  EXPECT_EQ(actions[0], json::parse(R"({"type":"action","action":0,"name":"forward","t":0.1})"));
  EXPECT_EQ(actions[1], json::parse(R"({"type":"action","action":2,"name":"rest","t":0.2})"));
  EXPECT_EQ(actions[2], json::parse(R"({"type":"action","action":1,"name":"reverse","t":0.3})"));
  EXPECT_FALSE(robot->got_bye());  // the robot said goodbye first
}

TEST(LiveStream, PassesOnTheActionTheRobotChoseItself) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script({
      FakeRobotStep::Observation({{"sensors", {0, 0, 0}}, {"action", 1}, {"b", 0.25}}),
      FakeRobotStep::Observation({{"sensors", {0, 0, 0}}, {"action", "rest"}}),
      FakeRobotStep::Observation({{"sensors", {0, 0, 0}}}),
      FakeRobotStep::Observation({{"sensors", {0, 0, 0}}, {"action", "forward"}}),
      FakeRobotStep::Bye(),
  }));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  ASSERT_TRUE(s->next(step).value());
  EXPECT_TRUE(step.has_action);
  EXPECT_EQ(step.action, 1u);
  EXPECT_DOUBLE_EQ(step.b, 0.25);
  ASSERT_TRUE(s->act(step.action, step.b).ok());
  ASSERT_TRUE(s->next(step).value());
  EXPECT_TRUE(step.has_action);
  EXPECT_EQ(step.action, 2u);
  EXPECT_DOUBLE_EQ(step.b, 1.0);  // no "b": the robot's choice was certain
  ASSERT_TRUE(s->act(step.action, step.b).ok());
  ASSERT_TRUE(s->next(step).value());
  EXPECT_FALSE(step.has_action);
  ASSERT_TRUE(s->act(0, 1.0).ok());
  ASSERT_TRUE(s->next(step).value());
  ASSERT_TRUE(step.has_action);
  // Taking another action than the robot's own is the caller's error.
  const Status wrong = s->act(2, 1.0);
  EXPECT_FALSE(wrong.ok());
  EXPECT_THAT(wrong.message(), HasSubstr(R"(the robot chose action 0 ("forward"))"));
}

TEST(LiveStream, SkipsAndCountsMalformedLinesAndKeepsGoing) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script({
      FakeRobotStep::Observation({{"t", 1.0}, {"sensors", {1, 2, 3}}}),                    // line 2
      FakeRobotStep::Raw("not json"),                                                      // 3
      FakeRobotStep::Raw("[1,2,3]"),                                                       // 4
      FakeRobotStep::Raw(R"({"sensors":[1,2,3]})"),                                        // 5
      FakeRobotStep::Raw(R"({"type":"observation","sensors":[1,2]})"),                     // 6
      FakeRobotStep::Raw(R"({"type":"observation","sensors":[1,"x",3]})"),                 // 7
      FakeRobotStep::Raw(R"({"type":"observation","sensors":{"ir9":1}})"),                 // 8
      FakeRobotStep::Raw(R"({"type":"observation","sensors":[1,2,3],"action":7})"),        // 9
      FakeRobotStep::Raw(R"({"type":"observation","sensors":[1,2,3],"action":0,"b":0})"),  // 10
      FakeRobotStep::Raw(R"({"type":"dance"})"),                                           // 11
      FakeRobotStep::Raw(R"({"type":"observation","sensors":[1,2,3],"t":"soon"})"),        // 12
      FakeRobotStep::Observation({{"t", 2.0}, {"sensors", {4, 5, 6}}}),                    // 13
      FakeRobotStep::Bye(),
  }));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  ASSERT_TRUE(s->next(step).value());
  ASSERT_TRUE(s->act(0, 1.0).ok());
  ASSERT_TRUE(s->next(step).value());
  EXPECT_DOUBLE_EQ(step.time, 2.0);
  EXPECT_DOUBLE_EQ(sensors[1], 5.0);
  ASSERT_TRUE(s->act(1, 1.0).ok());
  EXPECT_FALSE(s->next(step).value());
  EXPECT_EQ(s->counters().malformed, 10u);
  EXPECT_EQ(s->counters().observations, 2u);
  const std::string w = warnings.str();
  EXPECT_EQ(CountLines(w), 10u) << w;
  EXPECT_THAT(w, HasSubstr("line 3: not JSON: \"not json\"; skipped"));
  EXPECT_THAT(w, HasSubstr("line 4: not a JSON object"));
  EXPECT_THAT(w, HasSubstr("line 5: no \"type\""));
  EXPECT_THAT(w, HasSubstr("line 6: \"sensors\" has 2 readings; the hello named 3"));
  EXPECT_THAT(w, HasSubstr("line 7: sensor 1 (\"ir1\") must be a finite number or null"));
  EXPECT_THAT(w, HasSubstr("line 8: unknown sensor \"ir9\""));
  EXPECT_THAT(w, HasSubstr("line 9: \"action\" 7 is not an index"));
  EXPECT_THAT(w, HasSubstr("line 10: \"b\" must be a probability in (0, 1]"));
  EXPECT_THAT(w, HasSubstr("line 11: unknown \"type\" \"dance\""));
  EXPECT_THAT(w, HasSubstr("line 12: \"t\" must be a number"));
  s.reset();
  robot->join();
  EXPECT_EQ(robot->actions().size(), 2u);  // malformed lines get no answer
}

TEST(LiveStream, PrintsAtMostMaxWarnings) {
  std::ostringstream warnings;
  std::vector<FakeRobotStep> steps(5, FakeRobotStep::Raw("garbage"));
  steps.push_back(FakeRobotStep::Bye());
  auto robot = FakeRobot::Serve(Script(steps));
  LiveStreamOptions options = Quiet(warnings);
  options.max_warnings = 2;
  auto s = Connect(*robot, options);
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  EXPECT_FALSE(s->next(step).value());
  EXPECT_EQ(s->counters().malformed, 5u);
  EXPECT_EQ(CountLines(warnings.str()), 3u) << warnings.str();  // two, and a notice
  EXPECT_THAT(warnings.str(), HasSubstr("more than 2 malformed lines"));
  EXPECT_THAT(warnings.str(), Not(HasSubstr("line 4:")));
}

TEST(LiveStream, SkipsALineTooLongToHold) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script({
      FakeRobotStep::Raw(std::string((std::size_t{1} << 20) + 100, 'x')),
      FakeRobotStep::Observation({{"t", 3.0}, {"sensors", {1, 2, 3}}}),
      FakeRobotStep::Bye(),
  }));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  ASSERT_TRUE(s->next(step).value());
  EXPECT_DOUBLE_EQ(step.time, 3.0);
  EXPECT_EQ(s->counters().malformed, 1u);
  EXPECT_THAT(warnings.str(), HasSubstr("line 2: longer than"));
  ASSERT_TRUE(s->act(0, 1.0).ok());
  EXPECT_FALSE(s->next(step).value());
}

TEST(LiveStream, TheRobotsGoodbyeEndsTheStream) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script({
      FakeRobotStep::Observation({{"sensors", {1, 2, 3}}}),
      FakeRobotStep::Bye(),
  }));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  ASSERT_TRUE(s->next(step).value());
  ASSERT_TRUE(s->act(0, 1.0).ok());
  Result<bool> more = s->next(step);
  ASSERT_TRUE(more.ok());
  EXPECT_FALSE(more.value());
  EXPECT_FALSE(s->next(step).value());  // and stays ended
  s.reset();
  robot->join();
  EXPECT_FALSE(robot->got_bye());
  EXPECT_EQ(robot->error(), "");
}

TEST(LiveStream, HordeSaysGoodbyeWhenItStopsFirst) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script({
      FakeRobotStep::Observation({{"sensors", {1, 2, 3}}}),
      FakeRobotStep::Observation({{"sensors", {1, 2, 3}}}),
  }));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  ASSERT_TRUE(s->next(step).value());
  ASSERT_TRUE(s->act(0, 1.0).ok());
  s.reset();  // stop after one step, with an observation still unread
  robot->join();
  EXPECT_TRUE(robot->got_bye());
  ASSERT_FALSE(robot->received().empty());
  EXPECT_EQ(robot->received().back(), R"({"type":"bye"})");
  EXPECT_EQ(robot->error(), "");
}

TEST(LiveStream, AnAbruptCloseEndsTheStreamCleanly) {
  for (const FakeRobotStep& end : {FakeRobotStep::Close(), FakeRobotStep::Reset()}) {
    std::ostringstream warnings;
    auto robot = FakeRobot::Serve(Script({
        FakeRobotStep::Observation({{"sensors", {1, 2, 3}}}),
        end,
    }));
    auto s = Connect(*robot, Quiet(warnings));
    ASSERT_NE(s, nullptr);
    std::vector<double> sensors(3);
    StreamStep step{.sensors = sensors};
    ASSERT_TRUE(s->next(step).value());
    ASSERT_TRUE(s->act(0, 1.0).ok());
    Result<bool> more = s->next(step);
    ASSERT_TRUE(more.ok()) << more.status().message();
    EXPECT_FALSE(more.value());
    EXPECT_EQ(s->counters().observations, 1u);
    // Acting after the robot is gone is not an error either.
    s.reset();
    robot->join();
  }
}

TEST(LiveStream, ConnectingToAClosedPortNamesTheAddress) {
  const int port = ClosedPort();
  std::ostringstream warnings;
  auto s = LiveStream::connect("tcp://127.0.0.1:" + std::to_string(port), Quiet(warnings));
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("tcp://127.0.0.1:" + std::to_string(port)));
  EXPECT_THAT(s.status().message(), HasSubstr("refused"));
  // The host defaults to 127.0.0.1.
  auto d = LiveStream::connect("tcp://:" + std::to_string(port), Quiet(warnings));
  ASSERT_FALSE(d.ok());
  EXPECT_THAT(d.status().message(), HasSubstr("tcp://127.0.0.1:" + std::to_string(port)));
}

TEST(LiveStream, TheDefaultHostReachesTheRobot) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script({}));
  auto s = LiveStream::connect("tcp://:" + std::to_string(robot->port()), Quiet(warnings));
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s.value()->info().sensors.size(), 3u);
}

TEST(LiveStream, BadAddressesAreRejected) {
  std::ostringstream warnings;
  for (const char* address : {"127.0.0.1:5555", "tcp://127.0.0.1", "tcp://127.0.0.1:99999",
                              "tcp://127.0.0.1:abc", "tcp://127.0.0.1:0", "udp://x:1"}) {
    auto s = LiveStream::connect(address, Quiet(warnings));
    ASSERT_FALSE(s.ok()) << address;
    EXPECT_EQ(s.status().code(), Status::Code::kInvalidArgument) << address;
    EXPECT_THAT(s.status().message(), HasSubstr(address));
    EXPECT_THAT(s.status().message(), HasSubstr("expected tcp://HOST:PORT"));
  }
}

TEST(LiveStream, WorksOverAPipePair) {
  int to_horde[2], to_robot[2];
  ASSERT_EQ(::pipe(to_horde), 0);
  ASSERT_EQ(::pipe(to_robot), 0);
  auto robot =
      FakeRobot::OverFds(to_robot[0], to_horde[1],
                         Script({
                             FakeRobotStep::Observation({{"t", 0.1}, {"sensors", {1, nullptr, 3}}}),
                             FakeRobotStep::Observation({{"t", 0.2}, {"sensors", {4, 5, 6}}}),
                         }));
  std::ostringstream warnings;
  auto opened = LiveStream::open_fds(to_horde[0], to_robot[1], "pipe", Quiet(warnings));
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  std::unique_ptr<LiveStream> s = std::move(opened).value();
  EXPECT_EQ(s->info().source, "pipe");
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  ASSERT_TRUE(s->next(step).value());
  EXPECT_TRUE(std::isnan(sensors[1]));
  ASSERT_TRUE(s->act(1, 1.0).ok());
  ASSERT_TRUE(s->next(step).value());
  EXPECT_DOUBLE_EQ(sensors[2], 6.0);
  ASSERT_TRUE(s->act(2, 1.0).ok());
  s.reset();  // says goodbye; the descriptors stay ours
  ::close(to_horde[0]);
  ::close(to_robot[1]);
  robot->join();
  EXPECT_EQ(robot->error(), "");
  const std::vector<json> actions = robot->actions();
  ASSERT_EQ(actions.size(), 2u);
  EXPECT_EQ(actions[0]["name"], "reverse");
  EXPECT_EQ(actions[1]["name"], "rest");
  EXPECT_TRUE(robot->got_bye());
}

TEST(LiveStream, CountsADeadlineMissedWhenActIsLate) {
  std::vector<FakeRobotStep> steps(3, FakeRobotStep::Observation({{"sensors", {1, 2, 3}}}));
  steps.push_back(FakeRobotStep::Bye());
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script(steps, /*time_step=*/0.01));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  while (s->next(step).value()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));  // 3 time steps
    ASSERT_TRUE(s->act(0, 1.0).ok());
  }
  EXPECT_GE(s->counters().missed_deadlines, 1u);
  EXPECT_LE(s->counters().missed_deadlines, 3u);
}

TEST(LiveStream, PromptAnswersMissNoDeadline) {
  std::vector<FakeRobotStep> steps(3, FakeRobotStep::Observation({{"sensors", {1, 2, 3}}}));
  steps.push_back(FakeRobotStep::Bye());
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script(steps, /*time_step=*/1.0));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  while (s->next(step).value()) ASSERT_TRUE(s->act(0, 1.0).ok());
  EXPECT_EQ(s->counters().observations, 3u);
  EXPECT_EQ(s->counters().missed_deadlines, 0u);
  EXPECT_EQ(s->counters().late_observations, 0u);
}

TEST(LiveStream, CountsAnObservationThatComesLate) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script(
      {
          FakeRobotStep::Observation({{"sensors", {1, 2, 3}}}),
          FakeRobotStep::Sleep(0.06),  // 6 time steps
          FakeRobotStep::Observation({{"sensors", {1, 2, 3}}}),
          FakeRobotStep::Bye(),
      },
      /*time_step=*/0.01));
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  while (s->next(step).value()) ASSERT_TRUE(s->act(0, 1.0).ok());
  EXPECT_EQ(s->counters().observations, 2u);
  EXPECT_EQ(s->counters().late_observations, 1u);
}

TEST(LiveStream, ASilentRobotEndsTheStreamAfterTheIdleTimeout) {
  std::ostringstream warnings;
  auto robot = FakeRobot::Serve(Script({
      FakeRobotStep::Observation({{"sensors", {1, 2, 3}}}),
      FakeRobotStep::Sleep(3.0),  // cut short when horde hangs up
      FakeRobotStep::Observation({{"sensors", {1, 2, 3}}}),
  }));
  LiveStreamOptions options = Quiet(warnings);
  options.idle_timeout_s = 0.1;
  auto s = Connect(*robot, options);
  ASSERT_NE(s, nullptr);
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  ASSERT_TRUE(s->next(step).value());
  ASSERT_TRUE(s->act(0, 1.0).ok());
  Result<bool> more = s->next(step);
  ASSERT_TRUE(more.ok());
  EXPECT_FALSE(more.value());
  EXPECT_THAT(warnings.str(), HasSubstr("no line from the robot for 0.1 s"));
  s.reset();
  robot->join();
  EXPECT_TRUE(robot->got_bye());
}

TEST(LiveStream, TheTrackWorldMovesWithTheActions) {
  FakeTrackOptions o;
  o.steps = 16;
  o.cells = 10;
  o.start = 0;
  auto robot = FakeRobot::ServeTrack(o);
  std::ostringstream warnings;
  auto s = Connect(*robot, Quiet(warnings));
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->info().sensors, (std::vector<std::string>{"position", "distance", "bump"}));
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  std::vector<double> position, bump;
  for (int k = 0; s->next(step).value(); ++k) {
    position.push_back(sensors[0]);
    bump.push_back(sensors[2]);
    EXPECT_DOUBLE_EQ(sensors[0] + sensors[1], 1.0);
    EXPECT_DOUBLE_EQ(step.time, k * o.time_step);
    // Forward to the wall, then reverse from step 13 on.
    ASSERT_TRUE(s->act(k < 13 ? 0 : 1, 1.0).ok());
  }
  ASSERT_EQ(position.size(), 16u);
  for (int k = 0; k <= 10; ++k) EXPECT_DOUBLE_EQ(position[k], k / 10.0) << k;
  EXPECT_DOUBLE_EQ(position[13], 1.0);
  EXPECT_DOUBLE_EQ(position[14], 0.9);
  EXPECT_DOUBLE_EQ(position[15], 0.8);
  // Pushing at the wall (the actions of steps 10 to 12) bumps.
  for (int k = 0; k < 16; ++k) EXPECT_EQ(bump[k], k >= 11 && k <= 13 ? 1.0 : 0.0) << k;
  s.reset();
  robot->join();
  EXPECT_EQ(robot->error(), "");
}

// Writes to `fd` until a write would block: the peer never reads.
void FillUp(int fd) {
  const int flags = ::fcntl(fd, F_GETFL);
  ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  const std::string chunk(4096, 'x');
  while (::write(fd, chunk.data(), chunk.size()) > 0) {
  }
  ::fcntl(fd, F_SETFL, flags);  // blocking again, as a connected socket is
}

void Drain(int fd) {
  const int flags = ::fcntl(fd, F_GETFL);
  ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  char sink[4096];
  while (::read(fd, sink, sizeof sink) > 0) {
  }
}

// A robot that says hello and sends an observation but never reads: horde's
// action cannot be written. act() must give up after the write deadline and
// end the stream, naming the robot and the deadline, over a socket (`socket`)
// or a pipe.
void ExpectAStalledReaderEndsTheStream(bool socket) {
  int to_horde[2], from_horde[2];
  if (socket) {
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, to_horde), 0);
    from_horde[0] = to_horde[0];  // the robot's end
    from_horde[1] = to_horde[1];  // horde's end
  } else {
    ASSERT_EQ(::pipe(to_horde), 0);
    ASSERT_EQ(::pipe(from_horde), 0);
    std::swap(to_horde[0], to_horde[1]);  // [0]: the robot writes, [1]: horde reads
  }
  const std::string lines =
      FakeHello({"ir0", "ir1", "light"}, {"forward", "reverse", "rest"}, 0.1) +
      "\n{\"type\":\"observation\",\"sensors\":[1,2,3]}\n";
  ASSERT_EQ(::write(to_horde[0], lines.data(), lines.size()), static_cast<ssize_t>(lines.size()));
  FillUp(from_horde[1]);
  std::ostringstream warnings;
  LiveStreamOptions options = Quiet(warnings);
  options.write_timeout_s = 0.2;
  auto s = LiveStream::open_fds(to_horde[1], from_horde[1], "live robot R", options);
  ASSERT_TRUE(s.ok()) << s.status().message();
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  ASSERT_TRUE(s.value()->next(step).value());
  auto acted = std::async(std::launch::async, [&] { return s.value()->act(0, 1.0); });
  const bool in_time = acted.wait_for(std::chrono::seconds(5)) == std::future_status::ready;
  if (!in_time) Drain(from_horde[0]);  // lets the write go, and the test fail
  EXPECT_TRUE(in_time) << "act() blocked on a robot that does not read";
  EXPECT_TRUE(acted.get().ok());
  EXPECT_THAT(warnings.str(),
              HasSubstr("live robot R: the robot read no action for 0.2 s; ending the stream"));
  EXPECT_FALSE(s.value()->next(step).value());
  s.value().reset();
  ::close(to_horde[0]);
  ::close(to_horde[1]);
  if (!socket) {  // a socketpair has only the two ends
    ::close(from_horde[0]);
    ::close(from_horde[1]);
  }
}

TEST(LiveStream, ARobotThatNeverReadsEndsTheStreamAfterTheWriteDeadlineOnASocket) {
  ExpectAStalledReaderEndsTheStream(/*socket=*/true);
}

TEST(LiveStream, ARobotThatNeverReadsEndsTheStreamAfterTheWriteDeadlineOnAPipe) {
  ExpectAStalledReaderEndsTheStream(/*socket=*/false);
}

TEST(LiveStream, AStopRequestWakesAWaitForTheRobotWhichIsToldGoodbye) {
  int to_horde[2], from_horde[2];
  ASSERT_EQ(::pipe(to_horde), 0);
  ASSERT_EQ(::pipe(from_horde), 0);
  const std::string hello =
      FakeHello({"ir0", "ir1", "light"}, {"forward", "reverse", "rest"}, 0.1) + "\n";
  ASSERT_EQ(::write(to_horde[1], hello.data(), hello.size()), static_cast<ssize_t>(hello.size()));
  std::ostringstream warnings;
  LiveStreamOptions options = Quiet(warnings);
  options.idle_timeout_s = 0;  // the robot is silent, and horde would wait forever
  std::atomic<int> stop{0};
  options.stop = &stop;
  auto s = LiveStream::open_fds(to_horde[0], from_horde[1], "live robot R", options);
  ASSERT_TRUE(s.ok()) << s.status().message();
  std::vector<double> sensors(3);
  StreamStep step{.sensors = sensors};
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    stop.store(15);
  });
  auto waited = std::async(std::launch::async, [&] { return s.value()->next(step); });
  const bool in_time = waited.wait_for(std::chrono::seconds(5)) == std::future_status::ready;
  if (!in_time) {
    const std::string bye = "{\"type\":\"bye\"}\n";  // lets next() go, and the test fail
    EXPECT_EQ(::write(to_horde[1], bye.data(), bye.size()), static_cast<ssize_t>(bye.size()));
  }
  stopper.join();
  EXPECT_TRUE(in_time) << "next() did not wake on the stop request";
  Result<bool> more = waited.get();
  ASSERT_TRUE(more.ok()) << more.status().message();
  EXPECT_FALSE(more.value());
  s.value().reset();  // says goodbye: the robot is still there
  char got[64] = {};
  const ssize_t n = ::read(from_horde[0], got, sizeof got - 1);
  EXPECT_EQ(std::string(got, n > 0 ? static_cast<std::size_t>(n) : 0), "{\"type\":\"bye\"}\n");
  for (int fd : {to_horde[0], to_horde[1], from_horde[0], from_horde[1]}) ::close(fd);
}

}  // namespace
}  // namespace horde
