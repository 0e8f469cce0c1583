#include "mcpc/dds/messages.hpp"

namespace mcpc::dds {

void JointReference::resize_joints(std::size_t joint_count) {
  position_rad.assign(joint_count, 0.0);
  velocity_rad_s.assign(joint_count, 0.0);
  torque_ff_nm.assign(joint_count, 0.0);
}

void JointStateMessage::resize_joints(std::size_t joint_count) {
  name.resize(joint_count);
  position_rad.assign(joint_count, 0.0);
  velocity_rad_s.assign(joint_count, 0.0);
  effort_nm.assign(joint_count, 0.0);
}

const char* to_string(BridgeMode mode) {
  switch (mode) {
    case BridgeMode::waiting:
      return "waiting";
    case BridgeMode::streaming:
      return "streaming";
    case BridgeMode::holding:
      return "holding";
    case BridgeMode::stopped:
      return "stopped";
    case BridgeMode::fault:
      return "fault";
  }
  return "unknown";
}

}  // namespace mcpc::dds
