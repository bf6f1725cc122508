// Opening the stream a run learns from: a simulated robot by name, a
// recorded sensorimotor log, or a live robot (streams/), fitted to a horde
// file: the robot's action set is the one that holds every action of the
// file, its time step the file's [clock] step.
//
//   horde::SourceOptions src{.robot = "critterbot", .seed = 1, .steps = 30000};
//   auto stream = horde::open_source(src, spec, runner->resumed_at()).value();
#ifndef HORDE_RUN_SOURCES_H_
#define HORDE_RUN_SOURCES_H_

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "horde/questions/horde_spec.h"
#include "horde/streams/stream.h"
#include "horde/util/status.h"

namespace horde {

struct SourceOptions {
  // Exactly one of these.
  std::string robot = {};  // a simulated robot (`horde robots` lists them)
  std::string log = {};    // a sensorimotor log (docs/sensorimotor-log.md)
  std::string live = {};   // "tcp://HOST:PORT" or "stdio" (docs/live-robot.md)
  // The simulated robot.
  std::uint64_t seed = 1;
  double noise = 1.0;
  std::vector<std::pair<std::string, std::string>> settings = {};  // name, value
  std::uint64_t steps = 0;  // its stream ends after this many observations; 0: never
};

// Settings written "floor=wood", as SourceOptions::settings (InvalidArgument
// "floor: expected NAME=VALUE (e.g. floor=wood)" for one without its value).
Result<std::vector<std::pair<std::string, std::string>>> parse_settings(
    const std::vector<std::string>& texts);

// Opens the source for a horde file. A resumed simulation starts a fresh
// episode seeded by seed + resumed_at. Errors name the robot, the log or the
// address and what was wrong (an action set or time step that does not fit
// lists those the robot has).
Result<std::unique_ptr<Stream>> open_source(const SourceOptions& source, const HordeSpec& spec,
                                            std::uint64_t resumed_at = 0);

// The words for a sensor a stream lacks, short however many sensors it has:
// `no sensor "ir9" (did you mean "ir0" or "ir1"?); its sensors: "ir0", "ir1"
// and 3607 more` (ten names at most, then the count); `noun` "column" for a
// log's. open_source reports a simulated robot's missing sensor this way, at
// the line of the signal that reads it, and the Runner a stream's.
std::string missing_sensor_message(std::string_view sensor, const std::vector<std::string>& sensors,
                                   std::string_view noun = "sensor");

// InvalidArgument when an output path is the log being read or its sidecar
// (it would be overwritten while it is read). Empty paths are ignored; a
// recording's sidecar is checked with it.
Status check_outputs_spare_log(const std::string& log, const std::vector<std::string>& outputs,
                               const std::string& record);

}  // namespace horde

#endif  // HORDE_RUN_SOURCES_H_
