// What the viewer page shows, read from mcpc's outputs: a motion CSV (config/motions/README.md),
// a sampled plan CSV (`mcpc sample`, the planner's columns), a plan.json (read with
// planner::read_plan and sampled in-process with planner::PlanSampler at 100 Hz), a replay
// directory (replay.json + replay.csv of `mcpc replay`) or a run directory (run.csv). The result is
// one JSON document whose schema is in viewer/README.md: the robot (URDF text, joint order and
// limits), the time line, joint angles and torques per sample, the base pose, the centre of mass
// and the contact points with their forces (both computed with the model layer where the file does
// not give them), the scenario's obstacles and extra series (collision distances, tracking error).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>

namespace mcpc::viewer {

// Bad input: a missing or unreadable file, a malformed CSV, a joint column the robot does not
// have, a robot that does not load. The message names the file (and line or column).
class ViewerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ViewOptions {
  // Robot YAML (or bare URDF). Empty: a plan's own (its scenario's, with the scenario's contact
  // frames), else the shipped HRP-2-class robot, config/robots/hrp2/hrp2.yaml.
  std::string robot;
};

// Reads `input` (a file or a directory, see above) and returns the page's data. Throws
// ViewerError on bad input.
nlohmann::json load_view_data(const std::filesystem::path& input, const ViewOptions& options = {});

// The page's data when loading failed: the page shows `message` instead of the robot.
nlohmann::json error_view_data(const std::filesystem::path& input, const std::string& message);

}  // namespace mcpc::viewer
