// CANopen / CiA 402 framing used by the HRP-2 servo layer (cyclic synchronous position, mode 8).
//
// COB-IDs (CiA 301 predefined connection set): NMT 0x000, SYNC 0x080, EMCY 0x080 + node,
// TPDO1 0x180 + node, TPDO2 0x280 + node, RPDO1 0x200 + node, RPDO2 0x300 + node,
// heartbeat 0x700 + node. All multi-byte fields little-endian.
//
// PDO mapping (fixed, configured in the drives' 0x1600/0x1A00 objects at commissioning):
//   RPDO1 (command):  controlword 0x6040 (u16) | target position 0x607A (i32, counts)
//                     | torque offset 0x60B2 (i16, per mille of motor rated torque 0x6076)
//   RPDO2 (command):  velocity offset 0x60B1 (i32, counts/s) | position loop kp (u16, 1 N·m/rad
//                     joint side, manufacturer object 0x2010) | kd (u16, 0.01 N·m·s/rad, 0x2011)
//   TPDO1 (state):    statusword 0x6041 (u16) | position actual 0x6064 (i32, counts)
//                     | torque actual 0x6077 (i16, per mille of rated torque)
//   TPDO2 (state):    velocity actual 0x606C (i32, counts/s) | following error 0x60F4 (i32)
#pragma once

#include <linux/can.h>
#include <linux/can/error.h>

#include <cstdint>
#include <cstring>
#include <string_view>

namespace mcpc::hardware::can {

inline constexpr canid_t cob_nmt = 0x000;
inline constexpr canid_t cob_sync = 0x080;
inline constexpr canid_t cob_emcy = 0x080;
inline constexpr canid_t cob_tpdo1 = 0x180;
inline constexpr canid_t cob_rpdo1 = 0x200;
inline constexpr canid_t cob_tpdo2 = 0x280;
inline constexpr canid_t cob_rpdo2 = 0x300;
inline constexpr canid_t cob_heartbeat = 0x700;

// NMT command specifiers.
enum class NmtCommand : std::uint8_t {
  start = 0x01,
  stop = 0x02,
  enter_preoperational = 0x80,
  reset_node = 0x81,
  reset_communication = 0x82,
};

// Heartbeat states (CiA 301).
enum class NmtState : std::uint8_t {
  boot_up = 0x00,
  stopped = 0x04,
  operational = 0x05,
  preoperational = 0x7F,
};

// CiA 402 controlword commands (bits 0-3 and 7).
inline constexpr std::uint16_t cw_disable_voltage = 0x0000;
inline constexpr std::uint16_t cw_quick_stop = 0x0002;
inline constexpr std::uint16_t cw_shutdown = 0x0006;
inline constexpr std::uint16_t cw_switch_on = 0x0007;
inline constexpr std::uint16_t cw_enable_operation = 0x000F;
inline constexpr std::uint16_t cw_fault_reset = 0x0080;

// Statusword bits.
inline constexpr std::uint16_t sw_ready_to_switch_on = 1u << 0;
inline constexpr std::uint16_t sw_switched_on = 1u << 1;
inline constexpr std::uint16_t sw_operation_enabled = 1u << 2;
inline constexpr std::uint16_t sw_fault = 1u << 3;
inline constexpr std::uint16_t sw_voltage_enabled = 1u << 4;
inline constexpr std::uint16_t sw_quick_stop = 1u << 5;
inline constexpr std::uint16_t sw_switch_on_disabled = 1u << 6;
inline constexpr std::uint16_t sw_warning = 1u << 7;
inline constexpr std::uint16_t sw_remote = 1u << 9;
inline constexpr std::uint16_t sw_following_error = 1u << 13;

// CiA 402 power state machine states, decoded from the statusword.
enum class DriveState : std::uint8_t {
  not_ready_to_switch_on,
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault_reaction_active,
  fault,
};

// Decodes the statusword with the masks of CiA 402 (0x4F / 0x6F patterns).
constexpr DriveState decode_statusword(std::uint16_t sw) {
  if ((sw & 0x4F) == 0x08) return DriveState::fault;
  if ((sw & 0x4F) == 0x0F) return DriveState::fault_reaction_active;
  if ((sw & 0x4F) == 0x40) return DriveState::switch_on_disabled;
  if ((sw & 0x6F) == 0x21) return DriveState::ready_to_switch_on;
  if ((sw & 0x6F) == 0x23) return DriveState::switched_on;
  if ((sw & 0x6F) == 0x27) return DriveState::operation_enabled;
  if ((sw & 0x6F) == 0x07) return DriveState::quick_stop_active;
  return DriveState::not_ready_to_switch_on;
}

// Statusword bits 0-6 that encode a state (inverse of decode_statusword).
constexpr std::uint16_t encode_drive_state(DriveState state) {
  switch (state) {
    case DriveState::not_ready_to_switch_on:
      return 0x0000;
    case DriveState::switch_on_disabled:
      return 0x0040;
    case DriveState::ready_to_switch_on:
      return 0x0021;
    case DriveState::switched_on:
      return 0x0023;
    case DriveState::operation_enabled:
      return 0x0027;
    case DriveState::quick_stop_active:
      return 0x0007;
    case DriveState::fault_reaction_active:
      return 0x000F;
    case DriveState::fault:
      return 0x0008;
  }
  return 0;
}

std::string_view to_string(DriveState state);

// The controlword that moves a drive one step towards `enabled` (operation enabled) or towards
// switch-on-disabled, from its current state. A fault needs an explicit fault reset.
constexpr std::uint16_t next_controlword(DriveState state, bool enabled) {
  if (!enabled) return cw_shutdown;
  switch (state) {
    case DriveState::switch_on_disabled:
      return cw_shutdown;
    case DriveState::ready_to_switch_on:
      return cw_switch_on;
    case DriveState::switched_on:
    case DriveState::operation_enabled:
      return cw_enable_operation;
    case DriveState::quick_stop_active:
      return cw_enable_operation;
    default:
      return cw_shutdown;
  }
}

// Little-endian field access on a frame's payload.
inline void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_i16(std::uint8_t* p, std::int16_t v) {
  put_u16(p, static_cast<std::uint16_t>(v));
}
inline void put_i32(std::uint8_t* p, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((u >> (8 * i)) & 0xFF);
}
inline std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::int16_t get_i16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(get_u16(p));
}
inline std::int32_t get_i32(const std::uint8_t* p) {
  std::uint32_t u = 0;
  for (int i = 0; i < 4; ++i) u |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return static_cast<std::int32_t>(u);
}

inline can_frame make_frame(canid_t id, std::uint8_t dlc) {
  can_frame frame{};
  frame.can_id = id;
  frame.can_dlc = dlc;
  return frame;
}

struct CommandPdo {
  std::uint16_t controlword = 0;
  std::int32_t target_position = 0;  // counts
  std::int16_t torque_offset = 0;    // per mille of rated torque
  std::int32_t velocity_offset = 0;  // counts/s
  std::uint16_t kp = 0;              // N·m/rad
  std::uint16_t kd = 0;              // 0.01 N·m·s/rad
};

struct StatePdo {
  std::uint16_t statusword = 0;
  std::int32_t position = 0;         // counts
  std::int16_t torque = 0;           // per mille of rated torque
  std::int32_t velocity = 0;         // counts/s
  std::int32_t following_error = 0;  // counts
};

inline can_frame encode_rpdo1(std::uint8_t node, const CommandPdo& pdo) {
  can_frame f = make_frame(cob_rpdo1 + node, 8);
  put_u16(f.data, pdo.controlword);
  put_i32(f.data + 2, pdo.target_position);
  put_i16(f.data + 6, pdo.torque_offset);
  return f;
}
inline can_frame encode_rpdo2(std::uint8_t node, const CommandPdo& pdo) {
  can_frame f = make_frame(cob_rpdo2 + node, 8);
  put_i32(f.data, pdo.velocity_offset);
  put_u16(f.data + 4, pdo.kp);
  put_u16(f.data + 6, pdo.kd);
  return f;
}
inline can_frame encode_tpdo1(std::uint8_t node, const StatePdo& pdo) {
  can_frame f = make_frame(cob_tpdo1 + node, 8);
  put_u16(f.data, pdo.statusword);
  put_i32(f.data + 2, pdo.position);
  put_i16(f.data + 6, pdo.torque);
  return f;
}
inline can_frame encode_tpdo2(std::uint8_t node, const StatePdo& pdo) {
  can_frame f = make_frame(cob_tpdo2 + node, 8);
  put_i32(f.data, pdo.velocity);
  put_i32(f.data + 4, pdo.following_error);
  return f;
}
inline can_frame encode_nmt(NmtCommand command, std::uint8_t node) {
  can_frame f = make_frame(cob_nmt, 2);
  f.data[0] = static_cast<std::uint8_t>(command);
  f.data[1] = node;  // 0 = all nodes
  return f;
}
inline can_frame encode_sync() {
  return make_frame(cob_sync, 0);
}
inline can_frame encode_heartbeat(std::uint8_t node, NmtState state) {
  can_frame f = make_frame(cob_heartbeat + node, 1);
  f.data[0] = static_cast<std::uint8_t>(state);
  return f;
}

// Emergency message (CiA 301 EMCY): error code, error register, 5 manufacturer bytes.
struct Emergency {
  std::uint16_t error_code = 0;
  std::uint8_t error_register = 0;
};
inline can_frame encode_emcy(std::uint8_t node, const Emergency& emcy) {
  can_frame f = make_frame(cob_emcy + node, 8);
  put_u16(f.data, emcy.error_code);
  f.data[2] = emcy.error_register;
  return f;
}
inline Emergency decode_emcy(const can_frame& f) {
  Emergency e;
  if (f.can_dlc >= 2) e.error_code = get_u16(f.data);
  if (f.can_dlc >= 3) e.error_register = f.data[2];
  return e;
}
// The CiA 301 / CiA 402 class of an emergency error code, for alarm messages.
std::string_view describe_emergency(std::uint16_t error_code);

// What an error frame (CAN_ERR_FLAG) says, reduced to what the servo layer acts on.
struct ErrorFrameInfo {
  bool bus_off = false;
  bool restarted = false;           // controller restarted after bus-off (restart-ms)
  bool controller_problem = false;  // error passive / warning / overflow
  bool protocol_or_ack = false;     // protocol violation, no ACK, bus error
  bool tx_timeout = false;
};
constexpr ErrorFrameInfo decode_error_frame(const can_frame& f) {
  ErrorFrameInfo info;
  const canid_t id = f.can_id & CAN_ERR_MASK;
  info.bus_off = (id & CAN_ERR_BUSOFF) != 0;
  info.restarted = (id & CAN_ERR_RESTARTED) != 0;
  info.controller_problem = (id & CAN_ERR_CRTL) != 0;
  info.protocol_or_ack = (id & (CAN_ERR_PROT | CAN_ERR_ACK | CAN_ERR_BUSERROR)) != 0;
  info.tx_timeout = (id & CAN_ERR_TX_TIMEOUT) != 0;
  return info;
}

// Bus load. Worst-case bit count of a classical CAN frame with an 11-bit identifier and n data
// bytes: 47 + 8n bits of frame, control and interframe space, plus at most
// floor((34 + 8n - 1) / 4) stuff bits (the 34 + 8n bits from SOF to CRC are stuffed).
constexpr int frame_bits_worst_case(int data_bytes) {
  return 47 + 8 * data_bytes + (34 + 8 * data_bytes - 1) / 4;
}

}  // namespace mcpc::hardware::can
