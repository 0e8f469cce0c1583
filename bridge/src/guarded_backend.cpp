#include "mcpc/bridge/guarded_backend.hpp"

namespace mcpc::bridge {

using hardware::LifecycleState;
using hardware::Result;

GuardedBackend::GuardedBackend(hardware::HardwareInterface& hardware)
    : hardware_(hardware), name_(std::string(hardware.backend().name()) + " (guarded)") {}

Result GuardedBackend::power(bool on) {
  if (!on) return hardware_.shutdown();
  const LifecycleState state = hardware_.state();
  return state == LifecycleState::unconfigured || state == LifecycleState::finalized
             ? Result::wrong_state
             : Result::ok;
}

Result GuardedBackend::servo(bool on) {
  if (on) {
    if (hardware_.state() == LifecycleState::active) return Result::ok;
    return hardware_.activate();
  }
  if (hardware_.state() != LifecycleState::active) return Result::ok;
  return hardware_.deactivate();
}

Result GuardedBackend::write(const hardware::JointCommand& command,
                             const std::vector<hardware::PdGains>& /*gains*/) {
  // The wrapper applies its own configured gains (set_gains) times its ramp and the command's
  // gain_scale; the bridge's gains only matter for bare backends.
  return hardware_.write(command);
}

Result GuardedBackend::controlled_stop() {
  hardware_.request_stop();
  return Result::ok;
}

}  // namespace mcpc::bridge
