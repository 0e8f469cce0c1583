// Conversions between the messages of messages.hpp and the C types idlc generates from idl/.
// to_sample() points the sample's sequences and strings at the message's own memory (nothing is
// copied or allocated; the sample is valid while the message lives and is unchanged);
// from_sample() copies out of a sample on loan and refuses sequences longer than kMaxSequence.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mcpc/dds/messages.hpp"
#include "mcpc_msgs.h"
#include "sensor_msgs.h"

namespace mcpc::dds::detail {

// No robot or message of ours has more; longer sequences are malformed.
inline constexpr std::uint32_t kMaxSequence = 1024;

inline builtin_interfaces_msg_dds__Time_ to_time(std::int64_t stamp_ns) {
  constexpr std::int64_t kNsPerS = 1'000'000'000;
  std::int64_t sec = stamp_ns / kNsPerS;
  std::int64_t nanosec = stamp_ns % kNsPerS;
  if (nanosec < 0) {
    nanosec += kNsPerS;
    sec -= 1;
  }
  return {static_cast<std::int32_t>(sec), static_cast<std::uint32_t>(nanosec)};
}

inline std::int64_t from_time(const builtin_interfaces_msg_dds__Time_& time) {
  return static_cast<std::int64_t>(time.sec) * 1'000'000'000 + time.nanosec;
}

inline char* c_string(const std::string& text) {
  return const_cast<char*>(text.c_str());
}

inline void copy_string(const char* text, std::string& out) {
  out.assign(text != nullptr ? text : "");
}

inline dds_sequence_double view(const std::vector<double>& values) {
  const auto length = static_cast<std::uint32_t>(values.size());
  return {length, length, const_cast<double*>(values.data()), false};
}

inline bool copy_sequence(const dds_sequence_double& sequence, std::vector<double>& out) {
  if (sequence._length > kMaxSequence) return false;
  out.assign(sequence._buffer, sequence._buffer + sequence._length);
  return true;
}

inline void copy_vector3(const geometry_msgs_msg_dds__Vector3_& v, std::array<double, 3>& out) {
  out = {v.x, v.y, v.z};
}

template <class Message>
struct Traits;

template <>
struct Traits<JointReference> {
  using Sample = mcpc_msgs_msg_dds__JointReference_;
  static const dds_topic_descriptor_t& descriptor() {
    return mcpc_msgs_msg_dds__JointReference__desc;
  }
  struct Scratch {
    explicit Scratch(const JointReference& /*prototype*/) {}
  };

  static void to_sample(const JointReference& m, Sample& s, Scratch& /*scratch*/) {
    s.header.stamp = to_time(m.stamp_ns);
    s.header.frame_id = c_string(kNoFrame);
    s.seq = m.seq;
    s.plan_id = m.plan_id;
    s.position = view(m.position_rad);
    s.velocity = view(m.velocity_rad_s);
    s.torque_ff = view(m.torque_ff_nm);
    s.gain_scale = m.gain_scale;
    s.active_contacts = m.active_contacts;
  }

  static bool from_sample(const Sample& s, JointReference& m) {
    m.stamp_ns = from_time(s.header.stamp);
    m.seq = s.seq;
    m.plan_id = s.plan_id;
    m.gain_scale = s.gain_scale;
    m.active_contacts = s.active_contacts;
    return copy_sequence(s.position, m.position_rad) &&
           copy_sequence(s.velocity, m.velocity_rad_s) &&
           copy_sequence(s.torque_ff, m.torque_ff_nm);
  }

  static inline const std::string kNoFrame;
};

template <>
struct Traits<JointStateMessage> {
  using Sample = sensor_msgs_msg_dds__JointState_;
  static const dds_topic_descriptor_t& descriptor() {
    return sensor_msgs_msg_dds__JointState__desc;
  }
  // The name sequence needs an array of char* into the message's strings.
  struct Scratch {
    explicit Scratch(const JointStateMessage& prototype) : names(prototype.name.size()) {}
    std::vector<char*> names;
  };

  static void to_sample(const JointStateMessage& m, Sample& s, Scratch& scratch) {
    s.header.stamp = to_time(m.stamp_ns);
    s.header.frame_id = c_string(m.frame_id);
    scratch.names.resize(m.name.size());
    for (std::size_t i = 0; i < m.name.size(); ++i) scratch.names[i] = c_string(m.name[i]);
    const auto count = static_cast<std::uint32_t>(m.name.size());
    s.name = {count, count, scratch.names.data(), false};
    s.position = view(m.position_rad);
    s.velocity = view(m.velocity_rad_s);
    s.effort = view(m.effort_nm);
  }

  static bool from_sample(const Sample& s, JointStateMessage& m) {
    if (s.name._length > kMaxSequence) return false;
    m.stamp_ns = from_time(s.header.stamp);
    copy_string(s.header.frame_id, m.frame_id);
    m.name.resize(s.name._length);
    for (std::uint32_t i = 0; i < s.name._length; ++i) copy_string(s.name._buffer[i], m.name[i]);
    return copy_sequence(s.position, m.position_rad) &&
           copy_sequence(s.velocity, m.velocity_rad_s) && copy_sequence(s.effort, m.effort_nm);
  }
};

template <>
struct Traits<BaseStateMessage> {
  using Sample = mcpc_msgs_msg_dds__BaseState_;
  static const dds_topic_descriptor_t& descriptor() { return mcpc_msgs_msg_dds__BaseState__desc; }
  struct Scratch {
    explicit Scratch(const BaseStateMessage& prototype) : contacts(prototype.contacts.size()) {}
    std::vector<mcpc_msgs_msg_dds__ContactWrench_> contacts;
  };

  static void to_sample(const BaseStateMessage& m, Sample& s, Scratch& scratch) {
    s.header.stamp = to_time(m.stamp_ns);
    s.header.frame_id = c_string(m.frame_id);
    s.pose.position = {m.position_m[0], m.position_m[1], m.position_m[2]};
    s.pose.orientation = {m.orientation_xyzw[0], m.orientation_xyzw[1], m.orientation_xyzw[2],
                          m.orientation_xyzw[3]};
    s.twist.linear = {m.linear_velocity_m_s[0], m.linear_velocity_m_s[1], m.linear_velocity_m_s[2]};
    s.twist.angular = {m.angular_velocity_rad_s[0], m.angular_velocity_rad_s[1],
                       m.angular_velocity_rad_s[2]};
    scratch.contacts.resize(m.contacts.size());
    for (std::size_t i = 0; i < m.contacts.size(); ++i) {
      const ContactWrench& c = m.contacts[i];
      scratch.contacts[i].frame_id = c_string(c.frame_id);
      scratch.contacts[i].position = {c.position_m[0], c.position_m[1], c.position_m[2]};
      scratch.contacts[i].wrench.force = {c.force_n[0], c.force_n[1], c.force_n[2]};
      scratch.contacts[i].wrench.torque = {c.torque_nm[0], c.torque_nm[1], c.torque_nm[2]};
      scratch.contacts[i].in_contact = c.in_contact;
    }
    const auto count = static_cast<std::uint32_t>(m.contacts.size());
    s.contacts = {count, count, scratch.contacts.data(), false};
  }

  static bool from_sample(const Sample& s, BaseStateMessage& m) {
    if (s.contacts._length > kMaxSequence) return false;
    m.stamp_ns = from_time(s.header.stamp);
    copy_string(s.header.frame_id, m.frame_id);
    m.position_m = {s.pose.position.x, s.pose.position.y, s.pose.position.z};
    m.orientation_xyzw = {s.pose.orientation.x, s.pose.orientation.y, s.pose.orientation.z,
                          s.pose.orientation.w};
    copy_vector3(s.twist.linear, m.linear_velocity_m_s);
    copy_vector3(s.twist.angular, m.angular_velocity_rad_s);
    m.contacts.resize(s.contacts._length);
    for (std::uint32_t i = 0; i < s.contacts._length; ++i) {
      const auto& c = s.contacts._buffer[i];
      copy_string(c.frame_id, m.contacts[i].frame_id);
      m.contacts[i].position_m = {c.position.x, c.position.y, c.position.z};
      copy_vector3(c.wrench.force, m.contacts[i].force_n);
      copy_vector3(c.wrench.torque, m.contacts[i].torque_nm);
      m.contacts[i].in_contact = c.in_contact;
    }
    return true;
  }
};

template <>
struct Traits<ControllerStatusMessage> {
  using Sample = mcpc_msgs_msg_dds__ControllerStatus_;
  static const dds_topic_descriptor_t& descriptor() {
    return mcpc_msgs_msg_dds__ControllerStatus__desc;
  }
  struct Scratch {
    explicit Scratch(const ControllerStatusMessage& /*prototype*/) {}
  };

  static void to_sample(const ControllerStatusMessage& m, Sample& s, Scratch& /*scratch*/) {
    s.header.stamp = to_time(m.stamp_ns);
    s.header.frame_id = c_string(Traits<JointReference>::kNoFrame);
    s.mode = static_cast<std::uint8_t>(m.mode);
    s.plan_id = m.plan_id;
    s.last_replan = to_time(m.last_replan_ns);
    s.last_replan_iterations = m.last_replan_iterations;
    s.last_replan_duration_s = m.last_replan_duration_s;
    s.worst_constraint_margin = m.worst_constraint_margin;
    s.faults = m.faults;
    s.fault_text = c_string(m.fault_text);
  }

  static bool from_sample(const Sample& s, ControllerStatusMessage& m) {
    m.stamp_ns = from_time(s.header.stamp);
    m.mode = static_cast<ControllerMode>(s.mode);
    m.plan_id = s.plan_id;
    m.last_replan_ns = from_time(s.last_replan);
    m.last_replan_iterations = s.last_replan_iterations;
    m.last_replan_duration_s = s.last_replan_duration_s;
    m.worst_constraint_margin = s.worst_constraint_margin;
    m.faults = s.faults;
    copy_string(s.fault_text, m.fault_text);
    return true;
  }
};

// The fields of BridgeStatus_ and BridgeStatusMessage, listed once for both directions.
// clang-format off
#define MCPC_BRIDGE_STATUS_FIELDS(X)                                                     \
  X(plan_id) X(last_reference_seq) X(references_received) X(references_applied)         \
  X(references_superseded) X(sequence_gaps) X(rejected_stale) X(rejected_joint_count)   \
  X(rejected_non_finite) X(rejected_position_limit) X(rejected_velocity_limit)          \
  X(rejected_torque_limit) X(rejected_gain_scale) X(controllers_matched)                \
  X(incompatible_qos) X(last_incompatible_policy) X(watchdog_holds) X(watchdog_stops)   \
  X(resumes) X(hardware_errors) X(hardware_alarms) X(servo_ticks) X(deadline_misses)     \
  X(motion_time_s) X(robot_ready) X(fallen) X(pushes_applied)
// clang-format on

template <>
struct Traits<BridgeStatusMessage> {
  using Sample = mcpc_msgs_msg_dds__BridgeStatus_;
  static const dds_topic_descriptor_t& descriptor() {
    return mcpc_msgs_msg_dds__BridgeStatus__desc;
  }
  struct Scratch {
    explicit Scratch(const BridgeStatusMessage& /*prototype*/) {}
  };

  static void to_sample(const BridgeStatusMessage& m, Sample& s, Scratch& /*scratch*/) {
    s.header.stamp = to_time(m.stamp_ns);
    s.header.frame_id = c_string(Traits<JointReference>::kNoFrame);
    s.mode = static_cast<std::uint8_t>(m.mode);
#define MCPC_TO_SAMPLE(field) s.field = m.field;
    MCPC_BRIDGE_STATUS_FIELDS(MCPC_TO_SAMPLE)
#undef MCPC_TO_SAMPLE
    s.last_event = c_string(m.last_event);
  }

  static bool from_sample(const Sample& s, BridgeStatusMessage& m) {
    m.stamp_ns = from_time(s.header.stamp);
    m.mode = static_cast<BridgeMode>(s.mode);
#define MCPC_FROM_SAMPLE(field) m.field = s.field;
    MCPC_BRIDGE_STATUS_FIELDS(MCPC_FROM_SAMPLE)
#undef MCPC_FROM_SAMPLE
    copy_string(s.last_event, m.last_event);
    return true;
  }
};

}  // namespace mcpc::dds::detail
