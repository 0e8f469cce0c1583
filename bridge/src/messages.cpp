#include "mcpc/bridge/messages.hpp"

namespace mcpc::bridge {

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

}  // namespace mcpc::bridge
