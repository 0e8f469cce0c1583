// A backend that forwards every call to its own LoopbackBackend (which is final), for the bridge
// tests' robots that differ from the loopback in one or two calls: derive and override those.
#pragma once

#include <string_view>
#include <vector>

#include "mcpc/bridge/loopback_backend.hpp"
#include "mcpc/hardware/hardware_interface.hpp"

namespace mcpc::bridge::testing {

class ForwardingLoopback : public hardware::HardwareBackend {
 public:
  explicit ForwardingLoopback(const LoopbackOptions& options) : robot_(options) {}

  std::string_view name() const override { return robot_.name(); }
  const std::vector<std::string>& joint_names() const override { return robot_.joint_names(); }
  const std::vector<hardware::JointLimits>& limits() const override { return robot_.limits(); }
  double period_s() const override { return robot_.period_s(); }
  void configure() override { robot_.configure(); }
  hardware::Result power(bool on) override { return robot_.power(on); }
  hardware::Result servo(bool on) override { return robot_.servo(on); }
  hardware::Result read(hardware::JointState& state) override { return robot_.read(state); }
  hardware::Result write(const hardware::JointCommand& command,
                         const std::vector<hardware::PdGains>& gains) override {
    return robot_.write(command, gains);
  }
  hardware::Result controlled_stop() override { return robot_.controlled_stop(); }
  std::uint32_t alarms() const override { return robot_.alarms(); }
  void clear_alarms() override { robot_.clear_alarms(); }
  hardware::Result wait_for_period() override { return robot_.wait_for_period(); }

 protected:
  LoopbackBackend robot_;
};

}  // namespace mcpc::bridge::testing
