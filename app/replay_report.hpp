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

// The fields of replay.json that every mode reports: the motion, the backend, the mode ("inproc"
// or "dds") and what the session measured. Each mode adds its own.
nlohmann::json replay_report(const hardware::session::ReplaySummary& summary,
                             const std::string& motion, const std::string& backend,
                             const std::string& mode);

// Writes DIR/replay.csv and DIR/replay.json (and prints the summary), then DIR/replay.png with
// scripts/plot_replay.py unless `plots` is false.
void write_replay_outputs(const std::filesystem::path& out_dir,
                          const hardware::session::ReplaySummary& summary,
                          const nlohmann::json& report, bool plots);

}  // namespace mcpc::app
