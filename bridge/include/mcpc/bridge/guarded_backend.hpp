// GuardedBackend: drives the hardware layer's HardwareInterface (the non-virtual wrapper with the
// servo-on gain ramp, command checks, tracking-error and stale-state alarms) through the
// HardwareBackend operations the bridge loop uses, so that every real backend is reached only
// through the wrapper's safety rules. Built when the hardware layer (mcpc_hardware) is.
//
// Mapping: power(on) -> configured already (configure() powers); power(off) -> shutdown();
// servo(on) -> activate() (gain ramp from the measured position); servo(off) -> deactivate();
// write(command, gains) -> write(command) with the gains set once by set_gains();
// controlled_stop() -> request_stop() (the wrapper stops the drives and latches
// alarm_controlled_stop); clear_alarms() -> clear_alarms() (error -> inactive).
#pragma once

#if defined(MCPC_HAVE_HARDWARE)

#include <string>
#include <vector>

#include "mcpc/hardware/hardware_interface.hpp"

namespace mcpc::bridge {

class GuardedBackend final : public hardware::HardwareBackend {
 public:
  // `hardware` must be configured (inactive) and outlive this object.
  explicit GuardedBackend(hardware::HardwareInterface& hardware);

  std::string_view name() const override { return name_; }
  const std::vector<std::string>& joint_names() const override { return hardware_.joint_names(); }
  const std::vector<hardware::JointLimits>& limits() const override { return hardware_.limits(); }
  double period_s() const override { return hardware_.period_s(); }

  void configure() override {}  // the wrapper was configured by its owner
  hardware::Result power(bool on) override;
  hardware::Result servo(bool on) override;
  hardware::Result read(hardware::JointState& state) override { return hardware_.read(state); }
  hardware::Result write(const hardware::JointCommand& command,
                         const std::vector<hardware::PdGains>& gains) override;
  hardware::Result controlled_stop() override;
  std::uint32_t alarms() const override { return hardware_.alarms(); }
  void clear_alarms() override { static_cast<void>(hardware_.clear_alarms()); }
  bool base_state(hardware::BaseSample& sample) const override {
    return hardware_.base_state(sample);
  }
  hardware::Result wait_for_period() override { return hardware_.wait_for_period(); }

 private:
  hardware::HardwareInterface& hardware_;
  std::string name_;
};

}  // namespace mcpc::bridge

#endif
