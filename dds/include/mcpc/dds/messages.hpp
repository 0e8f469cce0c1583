// The C++ side of the DDS messages of idl/: plain values the real-time threads fill and read.
// Publisher<M> and Subscriber<M> (endpoint.hpp) convert them to and from the generated C types.
// Vectors are sized once (resize_joints) so that copying values of the same shape never allocates.
// Stamps are system time (CLOCK_REALTIME, ns since the epoch), as ROS 2 headers carry.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mcpc::dds {

// mcpc_msgs::msg::dds_::JointReference_ on rt/mcpc/joint_reference.
struct JointReference {
  std::int64_t stamp_ns = 0;
  std::uint64_t seq = 0;
  std::uint64_t plan_id = 0;
  std::vector<double> position_rad;
  std::vector<double> velocity_rad_s;
  std::vector<double> torque_ff_nm;
  double gain_scale = 1.0;
  // Bit i: the scenario's contact body i (its `contacts:` order) is active now; 0: not given.
  std::uint32_t active_contacts = 0;

  void resize_joints(std::size_t joint_count);
};

// sensor_msgs::msg::dds_::JointState_ on rt/joint_states.
struct JointStateMessage {
  std::int64_t stamp_ns = 0;
  std::string frame_id;
  std::vector<std::string> name;
  std::vector<double> position_rad;
  std::vector<double> velocity_rad_s;
  std::vector<double> effort_nm;

  void resize_joints(std::size_t joint_count);
};

struct ContactWrench {
  std::string frame_id;
  std::array<double, 3> position_m{};  // where the wrench acts (world frame)
  std::array<double, 3> force_n{};     // on the robot, world frame
  std::array<double, 3> torque_nm{};   // about position_m, world frame
  bool in_contact = false;             // detected from the force sensor
};

// mcpc_msgs::msg::dds_::BaseState_ on rt/mcpc/base_state (the robot side's estimate) and
// rt/mcpc/base_truth (a simulator's ground truth): base pose and twist in the world frame.
// Unlike the other messages, stamp_ns is CLOCK_MONOTONIC: the measurement's time on the robot.
struct BaseStateMessage {
  std::int64_t stamp_ns = 0;
  std::string frame_id = "world";
  std::array<double, 3> position_m{};
  std::array<double, 4> orientation_xyzw{0.0, 0.0, 0.0, 1.0};
  std::array<double, 3> linear_velocity_m_s{};
  std::array<double, 3> angular_velocity_rad_s{};
  std::vector<ContactWrench> contacts;
};

enum class ControllerMode : std::uint8_t { idle = 0, streaming = 1, holding = 2, fault = 3 };

// mcpc_msgs::msg::dds_::ControllerStatus_ on rt/mcpc/controller_status.
struct ControllerStatusMessage {
  std::int64_t stamp_ns = 0;
  ControllerMode mode = ControllerMode::idle;
  std::uint64_t plan_id = 0;
  std::int64_t last_replan_ns = 0;
  std::uint32_t last_replan_iterations = 0;
  double last_replan_duration_s = 0.0;
  double worst_constraint_margin = 0.0;
  std::uint32_t faults = 0;
  std::string fault_text;
};

// The values match the BRIDGE_* constants of mcpc_msgs.idl.
enum class BridgeMode : std::uint8_t {
  waiting = 0,
  streaming = 1,
  holding = 2,
  stopped = 3,
  fault = 4
};
const char* to_string(BridgeMode mode);

// mcpc_msgs::msg::dds_::BridgeStatus_ on rt/mcpc/bridge_status (field meanings in the .idl).
struct BridgeStatusMessage {
  std::int64_t stamp_ns = 0;
  BridgeMode mode = BridgeMode::waiting;
  std::uint64_t plan_id = 0;
  std::uint64_t last_reference_seq = 0;
  std::uint64_t references_received = 0;
  std::uint64_t references_applied = 0;
  std::uint64_t references_superseded = 0;
  std::uint64_t sequence_gaps = 0;
  std::uint64_t rejected_stale = 0;
  std::uint64_t rejected_joint_count = 0;
  std::uint64_t rejected_non_finite = 0;
  std::uint64_t rejected_position_limit = 0;
  std::uint64_t rejected_velocity_limit = 0;
  std::uint64_t rejected_torque_limit = 0;
  std::uint64_t rejected_gain_scale = 0;
  std::uint32_t controllers_matched = 0;
  std::uint32_t incompatible_qos = 0;
  std::int32_t last_incompatible_policy = -1;
  std::uint32_t watchdog_holds = 0;
  std::uint32_t watchdog_stops = 0;
  std::uint32_t resumes = 0;
  std::uint32_t hardware_errors = 0;
  std::uint32_t hardware_alarms = 0;
  std::uint64_t servo_ticks = 0;
  std::uint64_t deadline_misses = 0;
  double motion_time_s = -1.0;  // the motion's own time T; -1 before the motion starts
  bool robot_ready = false;     // servo-on ramp done, off the crane
  bool fallen = false;          // the simulated robot fell (latched)
  std::uint32_t pushes_applied = 0;
  std::string last_event;
};

// Topic names; `suffix` (empty in production) keeps concurrent tests apart.
namespace topics {
inline std::string joint_reference(const std::string& suffix = {}) {
  return "rt/mcpc/joint_reference" + suffix;
}
inline std::string joint_states(const std::string& suffix = {}) {
  return "rt/joint_states" + suffix;
}
inline std::string base_state(const std::string& suffix = {}) {
  return "rt/mcpc/base_state" + suffix;
}
// A simulator's ground truth of the base (mock backends only): recording, comparison.
inline std::string base_truth(const std::string& suffix = {}) {
  return "rt/mcpc/base_truth" + suffix;
}
inline std::string controller_status(const std::string& suffix = {}) {
  return "rt/mcpc/controller_status" + suffix;
}
inline std::string bridge_status(const std::string& suffix = {}) {
  return "rt/mcpc/bridge_status" + suffix;
}
}  // namespace topics

}  // namespace mcpc::dds
