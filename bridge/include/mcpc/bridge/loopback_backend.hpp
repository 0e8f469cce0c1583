// LoopbackBackend: a minimal in-process stand-in for the robot, for tests, the benchmark and the
// demo until the hardware issue's mock (MuJoCo) and hrp2 (SocketCAN) backends exist. It echoes
// every accepted command into the measured state (position, velocity, torque = feed-forward),
// keeps the lifecycle rules a real backend keeps (no writes unless powered and servo on, a
// controlled stop latches alarm_controlled_stop and turns the servo off), and records what reached
// it so tests can prove that rejected references never did.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "mcpc/hardware/hardware_interface.hpp"

namespace mcpc::bridge {

struct LoopbackOptions {
  std::size_t joint_count = 30;
  double period_s = 0.005;
  hardware::JointLimits limits{-3.0, 3.0, 10.0, 300.0};  // every joint
};

// Reads the `loopback:` section of a bridge configuration file into `options` (absent keys keep
// their values). Throws std::runtime_error naming the file and key.
void load_loopback_options(const std::string& path, LoopbackOptions& options);

class LoopbackBackend final : public hardware::HardwareBackend {
 public:
  explicit LoopbackBackend(LoopbackOptions options);

  std::string_view name() const override { return "loopback"; }
  const std::vector<std::string>& joint_names() const override { return names_; }
  const std::vector<hardware::JointLimits>& limits() const override { return limits_; }
  double period_s() const override { return options_.period_s; }

  void configure() override;
  hardware::Result power(bool on) override;
  hardware::Result servo(bool on) override;
  hardware::Result read(hardware::JointState& state) override;
  hardware::Result write(const hardware::JointCommand& command,
                         const std::vector<hardware::PdGains>& gains) override;
  hardware::Result controlled_stop() override;
  std::uint32_t alarms() const override { return alarms_.load(std::memory_order_relaxed); }
  void clear_alarms() override { alarms_.store(hardware::alarm_none, std::memory_order_relaxed); }
  hardware::Result wait_for_period() override;

  // What reached the "hardware", readable from any thread.
  std::uint64_t writes() const { return writes_.load(std::memory_order_relaxed); }
  // Commands with a non-finite value or a position outside the limits (must stay 0 behind the
  // bridge's validation).
  std::uint64_t invalid_writes() const { return invalid_writes_.load(std::memory_order_relaxed); }
  std::uint64_t controlled_stops() const { return stops_.load(std::memory_order_relaxed); }
  bool servo_on() const { return servo_on_.load(std::memory_order_relaxed); }

 private:
  LoopbackOptions options_;
  std::vector<std::string> names_;
  std::vector<hardware::JointLimits> limits_;
  hardware::JointState state_;
  bool configured_ = false;
  std::atomic<bool> powered_{false};
  std::atomic<bool> servo_on_{false};
  std::atomic<std::uint32_t> alarms_{hardware::alarm_none};
  std::atomic<std::uint64_t> writes_{0};
  std::atomic<std::uint64_t> invalid_writes_{0};
  std::atomic<std::uint64_t> stops_{0};
  std::int64_t next_deadline_ns_ = 0;
};

}  // namespace mcpc::bridge
