// What `mcpc replay` writes, shared by its in-process and its over-DDS modes: the time series
// (replay.csv), the summary (replay.json) and the plots (replay.png). The measurements themselves
// are hardware::session's (mcpc/hardware/session/replay.hpp).
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "mcpc/hardware/session/replay.hpp"

namespace mcpc::app {

using hardware::session::ReplayRecorder;
using hardware::session::ReplaySample;
using hardware::session::ReplayTrajectory;

// Writes DIR/replay.csv and DIR/replay.json (and prints the summary), then DIR/replay.png with
// scripts/plot_replay.py unless `plots` is false.
void write_replay_outputs(const std::filesystem::path& out_dir,
                          const std::vector<ReplaySample>& samples,
                          const std::vector<std::string>& joint_names, const nlohmann::json& report,
                          bool plots);

struct DdsReplayOptions {
  std::string motion_path;
  std::filesystem::path out_dir;
  std::string mock_config;  // the bridge's mock robot configuration (fall criteria)
  int domain = -1;          // −1: the domain of CYCLONEDDS_URI
  std::string topic_suffix;
  double settle_s = 8.0;      // hold while the bridge's robot comes up (servo-on, crane)
  double wait_bridge_s = 20;  // for the bridge's first joint state
  bool plots = true;
};

// Streams the motion over DDS to a running `mcpc bridge` (defined when the bridge is built).
int replay_over_dds(const DdsReplayOptions& options);

}  // namespace mcpc::app
