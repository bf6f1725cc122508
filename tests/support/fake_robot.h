// A fake live robot for tests: it speaks the live protocol
// (docs/live-robot.md) from a thread, as a TCP server on 127.0.0.1 at an
// ephemeral port or over two file descriptors, and records what horde sends.
//
//   FakeRobotScript script;                       // a default hello
//   script.steps = {FakeRobotStep::Observation({{"t", 0.1}, {"sensors", {1, 2, 3}}}),
//                   FakeRobotStep::Raw("not json"), FakeRobotStep::Bye()};
//   auto robot = FakeRobot::Serve(script);
//   auto s = LiveStream::connect(robot->address()).value();
//   ... s->next(step), s->act(a, 1.0) ...
//   s.reset();                                    // horde hangs up
//   robot->join();
//   robot->actions()[0]["name"] ...
//
// In lockstep (the normal mode) the robot waits after each observation for
// horde's action before its next step. Every wait has a timeout
// (FakeRobotScript::timeout_s), so a failing test ends instead of hanging;
// error() says what went wrong on the robot's side.
#ifndef HORDE_TESTS_SUPPORT_FAKE_ROBOT_H_
#define HORDE_TESTS_SUPPORT_FAKE_ROBOT_H_

#include <cstddef>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace horde::testing {

// A hello line naming these sensors, actions and time step.
std::string FakeHello(const std::vector<std::string>& sensors,
                      const std::vector<std::string>& actions, double time_step,
                      const std::string& robot = "fake");

// One thing the fake robot does.
struct FakeRobotStep {
  enum class Kind { kSend, kBye, kClose, kReset, kSleep };
  Kind kind = Kind::kSend;
  std::string line;           // kSend: the line, without its '\n'
  bool await_action = false;  // kSend: wait for horde's answer (in lockstep)
  double seconds = 0.0;       // kSleep

  // An observation: `fields` with "type":"observation" added; horde answers it.
  static FakeRobotStep Observation(nlohmann::json fields);
  // A line sent verbatim (a malformed one, say); horde does not answer it
  // unless `await_action`.
  static FakeRobotStep Raw(std::string line, bool await_action = false);
  static FakeRobotStep Bye();    // {"type":"bye"}, then wait for horde to close
  static FakeRobotStep Close();  // an abrupt close, without a goodbye
  static FakeRobotStep Reset();  // an abrupt close that resets the connection (TCP RST)
  static FakeRobotStep Sleep(double seconds);  // a pause, still reading horde's lines
};

struct FakeRobotScript {
  std::string hello = FakeHello({"ir0", "ir1", "light"}, {"forward", "reverse", "rest"}, 0.1);
  std::vector<FakeRobotStep> steps;
  bool lockstep = true;    // wait for the action after each observation
  double timeout_s = 5.0;  // for each wait: the connection, an action, horde's close
};

// A deterministic 1-D world: the robot sits in one of cells+1 positions
// 0, 1/cells, ..., 1 on a track with a wall at 1. "forward" moves it one cell
// toward the wall, "reverse" one cell back, "rest" not at all. Its sensors
// are "position" (0..1), "distance" (1 - position) and "bump" (1 when the
// last action pushed it against the wall, else 0); observation k has
// t = k * time_step. After `steps` observations (each answered) it says bye.
struct FakeTrackOptions {
  std::size_t steps = 200;
  int cells = 10;
  int start = 0;           // the first cell
  double time_step = 0.1;  // only announced: the world runs as fast as horde answers
  double timeout_s = 5.0;
};

class FakeRobot {
 public:
  // Starts serving `script` on 127.0.0.1 at an ephemeral port, for one
  // connection.
  static std::unique_ptr<FakeRobot> Serve(FakeRobotScript script);
  // Starts serving the track world on 127.0.0.1 at an ephemeral port.
  static std::unique_ptr<FakeRobot> ServeTrack(FakeTrackOptions options);
  // Runs `script` at once over two descriptors: it reads horde's lines from
  // `in_fd` and writes its own to `out_fd`; it closes both when done.
  static std::unique_ptr<FakeRobot> OverFds(int in_fd, int out_fd, FakeRobotScript script);

  ~FakeRobot();  // joins
  FakeRobot(const FakeRobot&) = delete;
  FakeRobot& operator=(const FakeRobot&) = delete;

  int port() const;             // 0 over descriptors
  std::string address() const;  // "tcp://127.0.0.1:PORT"

  // Waits for the robot's thread to end: after its script, once horde has
  // closed the connection (or a timeout passed).
  void join();

  // What the robot saw; safe to call at any time, complete after join().
  std::vector<std::string> received() const;    // every line horde sent, in order
  std::vector<nlohmann::json> actions() const;  // horde's action messages, parsed
  bool got_bye() const;                         // horde said goodbye
  std::string error() const;                    // empty when nothing went wrong

  class Impl;

 private:
  explicit FakeRobot(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace horde::testing

#endif  // HORDE_TESTS_SUPPORT_FAKE_ROBOT_H_
