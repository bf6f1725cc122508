#include "cli/robots.h"

#include <fmt/format.h>

#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "horde/robots/robot.h"

namespace horde::cli {
namespace {

struct RobotsFlags {
  std::string name;
  bool json = false;
  std::string picture;
  int width = 640;
  int height = 480;
};

nlohmann::json to_json(const RobotInfo& info) {
  nlohmann::json j;
  j["name"] = info.name;
  j["description"] = info.description;
  for (const SensorInfo& s : info.sensors)
    j["sensors"].push_back({{"name", s.name},
                            {"unit", s.unit},
                            {"min", s.min},
                            {"max", s.max},
                            {"noise", s.noise},
                            {"description", s.description}});
  for (const ActionSet& a : info.action_sets)
    j["action_sets"].push_back(
        {{"name", a.name}, {"actions", a.actions}, {"description", a.description}});
  j["time_steps"] = info.time_steps;
  j["settings"] = nlohmann::json::array();
  for (const RobotSetting& s : info.settings)
    j["settings"].push_back({{"name", s.name},
                             {"values", s.values},
                             {"initial", s.initial},
                             {"description", s.description}});
  return j;
}

void print_robot(const RobotInfo& info) {
  std::cout << fmt::format("{}: {}\n\nsensors ({}):\n", info.name, info.description,
                           info.sensors.size());
  std::size_t camera = 0;
  for (const SensorInfo& s : info.sensors) {
    // A camera's pixels are thousands of channels: summarised in one line.
    if (s.name.rfind("cam_", 0) == 0) {
      ++camera;
      continue;
    }
    std::cout << fmt::format("  {:<22} {:<18} [{:g}, {:g}]  noise {:g}  {}\n", s.name, s.unit,
                             s.min, s.max, s.noise, s.description);
  }
  if (camera > 0)
    std::cout << fmt::format("  cam_<row>_<col>_<r|g|b>  {} camera channels (0-255)\n", camera);
  std::cout << "\naction sets (the first is the default):\n";
  for (const ActionSet& a : info.action_sets) {
    std::string names;
    for (const std::string& n : a.actions) names += (names.empty() ? "" : ", ") + n;
    std::cout << fmt::format("  {:<10} {}{}\n", a.name, names,
                             a.description.empty() ? "" : "  (" + a.description + ")");
  }
  std::string steps;
  for (double t : info.time_steps) steps += fmt::format("{}{:g} s", steps.empty() ? "" : ", ", t);
  std::cout << fmt::format("\ntime steps (the first is the default): {}\n", steps);
  if (!info.settings.empty()) {
    std::cout << "\nsettings (--set NAME=VALUE):\n";
    for (const RobotSetting& s : info.settings) {
      std::string values;
      for (const std::string& v : s.values) values += (values.empty() ? "" : " | ") + v;
      std::cout << fmt::format("  {:<14} {} (initially {})  {}\n", s.name,
                               values.empty() ? "a number" : values, s.initial, s.description);
    }
  }
}

int run(const RobotsFlags& f) {
  const std::string cmd = "robots";
  if (f.name.empty()) {
    if (!f.picture.empty()) {
      print_error(cmd, "--picture needs a robot's name");
      return kExitUsage;
    }
    nlohmann::json all = nlohmann::json::array();
    for (const std::string& n : robot_names()) {
      auto r = make_robot(n);
      if (!r.ok()) {
        print_error(cmd, r.status().message());
        return exit_code_for(r.status());
      }
      const RobotInfo& info = r.value()->info();
      if (f.json) {
        all.push_back(to_json(info));
        continue;
      }
      std::string sets;
      for (const ActionSet& a : info.action_sets) sets += (sets.empty() ? "" : ", ") + a.name;
      std::cout << fmt::format("{:<11} {} sensors, action sets: {}. {}\n", n, info.sensors.size(),
                               sets, info.description);
    }
    if (f.json) std::cout << all.dump(2) << "\n";
    return kExitOk;
  }
  auto r = make_robot(f.name);
  if (!r.ok()) {
    print_error(cmd, r.status().message());
    return exit_code_for(r.status());
  }
  const Robot& robot = *r.value();
  if (!f.picture.empty()) {
    std::vector<std::uint8_t> rgb(3 * static_cast<std::size_t>(f.width) * f.height);
    robot.picture(f.width, f.height, rgb);
    std::ofstream out(f.picture, std::ios::binary | std::ios::trunc);
    // Binary PPM: the simplest lossless image; `scripts/robot-pictures.sh` turns it into PNG.
    out << "P6\n" << f.width << " " << f.height << "\n255\n";
    out.write(reinterpret_cast<const char*>(rgb.data()), static_cast<std::streamsize>(rgb.size()));
    if (!out) {
      print_error(cmd, f.picture + ": cannot write");
      return kExitUsage;
    }
    return kExitOk;
  }
  if (f.json)
    std::cout << to_json(robot.info()).dump(2) << "\n";
  else
    print_robot(robot.info());
  return kExitOk;
}

}  // namespace

Subcommand add_robots_command(CLI::App& app) {
  auto f = std::make_shared<RobotsFlags>();
  CLI::App* cmd =
      app.add_subcommand("robots", "list the simulated robots, their sensors and actions");
  cmd->add_option("name", f->name, "a robot: its sensors, action sets, time steps and settings");
  cmd->add_flag("--json", f->json, "print JSON");
  cmd->add_option("--picture", f->picture, "render the robot in its arena to this PPM file");
  cmd->add_option("--width", f->width, "picture width")->check(CLI::Range(16, 4096));
  cmd->add_option("--height", f->height, "picture height")->check(CLI::Range(16, 4096));
  return {cmd, [f] { return run(*f); }};
}

}  // namespace horde::cli
