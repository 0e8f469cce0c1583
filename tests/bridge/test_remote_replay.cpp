// The controller's end of the bridge (mcpc_bridge_client) against a real Bridge in this process:
// the loopback stand-in robot, with a base standing still on two feet so that the replay session
// has a base state to measure. BridgeClient connects and names the silent topic when no bridge
// runs; replay_through_bridge streams a motion and measures it.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include "bridge_test_support.hpp"
#include "forwarding_loopback.hpp"
#include "mcpc/bridge/bridge.hpp"
#include "mcpc/bridge/bridge_client.hpp"
#include "mcpc/bridge/remote_replay.hpp"

namespace mcpc::bridge {
namespace {

constexpr std::size_t kJoints = 6;
constexpr double kBaseHeight_m = 0.6;

// The loopback robot, whose base stands still at kBaseHeight_m on two loaded feet.
class StandingLoopback final : public testing::ForwardingLoopback {
 public:
  StandingLoopback()
      : ForwardingLoopback(LoopbackOptions{kJoints, 0.005, {-2.0, 2.0, 5.0, 100.0}}) {}

  std::string_view name() const override { return "standing-loopback"; }
  bool base_truth(hardware::BaseSample& sample) const override {
    sample.position_m = {0.0, 0.0, kBaseHeight_m};
    sample.contacts.resize(2);
    for (std::size_t f = 0; f < 2; ++f) {
      sample.contacts[f].position_world_m = {0.0, f == 0 ? -0.1 : 0.1, 0.0};
      sample.contacts[f].force_world_n = {0.0, 0.0, 300.0};
      sample.contacts[f].in_contact = true;
    }
    return true;
  }
};

// A Bridge on its own thread, driving the standing loopback robot.
class RunningBridge {
 public:
  explicit RunningBridge(const BridgeConfig& config)
      : hardware_(std::make_unique<StandingLoopback>(), safety()), bridge_(configured(), config) {
    thread_ = std::thread([this] { bridge_.run(stop_); });
  }
  ~RunningBridge() {
    stop_ = true;
    thread_.join();
  }
  RunningBridge(const RunningBridge&) = delete;
  RunningBridge& operator=(const RunningBridge&) = delete;

 private:
  static hardware::SafetyConfig safety() {
    hardware::SafetyConfig safety;
    safety.servo_on_ramp_s = 0.05;
    return safety;
  }
  hardware::HardwareInterface& configured() {
    hardware_.configure();
    hardware_.set_gains(std::vector<hardware::PdGains>(kJoints, {100.0, 1.0}));
    return hardware_;
  }
  hardware::HardwareInterface hardware_;
  Bridge bridge_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

BridgeConfig bridge_config(int offset, const std::string& test) {
  testing::use_loopback_profile();
  BridgeConfig config;
  config.domain_id = testing::unique_domain(offset);
  config.topic_suffix = testing::unique_suffix(test);
  config.stop_after_s = 5.0;
  return config;
}

BridgeClientOptions client_options(const BridgeConfig& config) {
  return {static_cast<int>(config.domain_id), config.topic_suffix, config.reliability};
}

TEST(BridgeClient, NamesTheSilentTopicWhenNoBridgeRuns) {
  const BridgeConfig config = bridge_config(60, "no_bridge");
  BridgeClient client(client_options(config));
  try {
    client.connect(0.2);
    FAIL() << "connected without a bridge";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(client.joint_states_topic()), std::string::npos)
        << error.what();
  }
  EXPECT_FALSE(client.connected());
}

TEST(RemoteReplay, StreamsAMotionThroughTheBridgeAndMeasuresIt) {
  const BridgeConfig config = bridge_config(61, "remote_replay");
  RunningBridge running(config);
  BridgeClient client(client_options(config));
  client.connect(10.0);
  ASSERT_EQ(client.joint_names().size(), kJoints);
  EXPECT_EQ(client.base().contacts.size(), 2u);

  // 0.2 s raising the first joint by 0.05 rad from where the loopback robot starts (0).
  const std::filesystem::path motion =
      std::filesystem::temp_directory_path() /
      ("mcpc_remote_replay_" + std::to_string(::getpid()) + ".csv");
  std::ofstream(motion) << "t_s,q_" << client.joint_names()[0] << "\n0,0\n0.2,0.05\n";
  RemoteReplayOptions options;
  options.motion_path = motion.string();
  options.servo_rate_hz = 200.0;
  options.settle_s = 0.2;
  const RemoteReplayResult r = replay_through_bridge(client, options);
  std::filesystem::remove(motion);

  // No blend (the robot is at the first sample), the motion, 1 s hold: 1.2 s at 200 Hz.
  EXPECT_EQ(r.blend_s, 0.0);
  EXPECT_NEAR(r.motion_duration_s, 0.2, 1e-12);
  EXPECT_NEAR(static_cast<double>(r.samples.size()), 240.0, 1.0);
  EXPECT_EQ(r.references_sent, r.samples.size());
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.joint_names, client.joint_names());
  EXPECT_DOUBLE_EQ(r.final_base_height_m, kBaseHeight_m);
  EXPECT_EQ(r.max_drift_m, 0.0);
  EXPECT_EQ(r.max_slip_m, 0.0);
  // The loopback robot echoes each reference; the error is that of a few periods of the motion
  // (0.05 rad / 40 periods) while the two loops run unsynchronised.
  EXPECT_LT(r.max_tracking_rad, 0.02);
  EXPECT_LT(r.cycles_without_fresh_state, r.samples.size() / 2);
  // The last reference reached the robot: the first joint ends at the motion's last sample.
  ASSERT_TRUE(testing::wait_for([&] { return client.take_state(); }, 1.0));
  EXPECT_NEAR(client.state().position_rad[0], 0.05, 1e-9);
}

}  // namespace
}  // namespace mcpc::bridge
