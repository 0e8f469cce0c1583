// The bridge's YAML configuration: the shipped file loads, and every bad value is an error that
// names the file and the key.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "mcpc/bridge/bridge.hpp"

namespace mcpc::bridge {
namespace {

TEST(BridgeConfig, ShippedFileLoads) {
  BridgeConfig config;
  load_bridge_config(MCPC_CONFIG_DIR "/dds/bridge.yaml", config);
  EXPECT_EQ(config.receive, dds::ReceiveMode::listener);
  EXPECT_TRUE(config.cpu_affinity.empty());
  EXPECT_EQ(config.realtime_priority, 0);
  EXPECT_TRUE(std::filesystem::exists(config.dds_profile)) << config.dds_profile;
}

TEST(BridgeConfig, CpuAffinityIsReadAsAList) {
  const std::string path = std::filesystem::temp_directory_path() /
                           ("mcpc_bridge_config_" + std::to_string(getpid()) + ".yaml");
  std::ofstream(path) << "cpu_affinity: [1, 3]\n";
  BridgeConfig config;
  load_bridge_config(path, config);
  EXPECT_EQ(config.cpu_affinity, (std::vector<int>{1, 3}));
  std::filesystem::remove(path);
}

// Loads `text` as a bridge file and returns the error message (empty when it loaded).
std::string error_of(const std::string& text) {
  const std::string path = std::filesystem::temp_directory_path() /
                           ("mcpc_bridge_bad_" + std::to_string(getpid()) + ".yaml");
  std::ofstream(path) << text;
  std::string message;
  try {
    BridgeConfig config;
    load_bridge_config(path, config);
  } catch (const std::runtime_error& error) {
    message = error.what();
  }
  std::filesystem::remove(path);
  EXPECT_NE(message.find(path), std::string::npos) << "the error must name the file: " << message;
  return message;
}

TEST(BridgeConfig, BadValuesNameTheFileAndTheKey) {
  EXPECT_NE(error_of("cpu_affinity: [-1]\n").find("cpu_affinity"), std::string::npos);
  EXPECT_NE(error_of("cpu_affinity: [one]\n").find("cpu_affinity"), std::string::npos);
  EXPECT_NE(error_of("cpu_affinity: 1\n").find("cpu_affinity"), std::string::npos);
  EXPECT_NE(error_of("realtime_priority: 120\n").find("realtime_priority"), std::string::npos);
  EXPECT_NE(error_of("receive: sometimes\n").find("receive"), std::string::npos);
  EXPECT_NE(error_of("watchdog:\n  stop_after_s: soon\n").find("watchdog.stop_after_s"),
            std::string::npos);
}

}  // namespace
}  // namespace mcpc::bridge
