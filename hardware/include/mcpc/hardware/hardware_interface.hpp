// The robot-side hardware interface: a lifecycle in the manner of ros2_control, with the
// operations of HRP-2's device layer (read angles/velocities/torques, write references and PD
// gains, servo on/off, power, alarms, wait for the next period).
//
// `HardwareBackend` is what a backend implements (hrp2 over SocketCAN, mock with physics).
// `HardwareInterface` is the non-virtual wrapper every caller uses: it times every read and write
// and enforces the same safety rules for every backend (servo-on gain ramp, limits, tracking
// error, stale state, drive faults -> controlled stop and a latched alarm).
//
// Real-time rule: after activate(), read/write/wait_for_period allocate nothing, never block
// beyond the period, never throw, and return a Result. configure() throws on bad configuration.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace mcpc::hardware {

enum class LifecycleState : std::uint8_t { unconfigured, inactive, active, error, finalized };

enum class [[nodiscard]] Result : std::uint8_t {
  ok,
  wrong_state,      // operation not allowed in the current lifecycle state
  invalid_command,  // wrong size, NaN, outside position or velocity limits
  alarm,            // an alarm is latched: commands refused until clear_alarms()
  stale_state,      // state frames missing or late
  drive_fault,      // a drive reported a fault (EMCY, statusword fault bit, heartbeat loss)
  bus_error,        // CAN error frame, bus-off, ENOBUFS
  deadline_missed,  // wait_for_period woke after the next deadline had passed
};

std::string_view to_string(Result result);
std::string_view to_string(LifecycleState state);

// Alarm bits, latched until clear_alarms().
enum AlarmBits : std::uint32_t {
  alarm_none = 0,
  alarm_position_limit = 1u << 0,
  alarm_velocity_limit = 1u << 1,
  alarm_tracking_error = 1u << 2,
  alarm_stale_state = 1u << 3,
  alarm_drive_fault = 1u << 4,
  alarm_heartbeat_lost = 1u << 5,
  alarm_emergency_message = 1u << 6,
  alarm_bus_off = 1u << 7,
  alarm_bus_error = 1u << 8,
  alarm_tx_overflow = 1u << 9,
  alarm_controlled_stop = 1u << 10,  // a stop was requested by the caller (e.g. the watchdog)
};

// Measured joint state, in joint order. Sized once at configure().
struct JointState {
  std::vector<double> position_rad;
  std::vector<double> velocity_rad_s;
  std::vector<double> torque_nm;
  std::uint64_t stamp_ns = 0;  // CLOCK_MONOTONIC time of the measurement
};

// Joint references, in joint order. Sized once at configure().
struct JointCommand {
  std::vector<double> position_rad;
  std::vector<double> velocity_rad_s;
  std::vector<double> torque_ff_nm;
  double gain_scale = 1.0;  // multiplies the configured PD gains, in [0, 1]
};

struct JointLimits {
  double position_min_rad = 0.0;
  double position_max_rad = 0.0;
  double velocity_max_rad_s = 0.0;
  double effort_max_nm = 0.0;
};

struct PdGains {
  double kp = 0.0;  // N·m/rad
  double kd = 0.0;  // N·m·s/rad
};

// What a backend implements. All methods but configure() are real-time safe.
class HardwareBackend {
 public:
  virtual ~HardwareBackend() = default;
  HardwareBackend() = default;
  HardwareBackend(const HardwareBackend&) = delete;
  HardwareBackend& operator=(const HardwareBackend&) = delete;

  virtual std::string_view name() const = 0;
  virtual const std::vector<std::string>& joint_names() const = 0;
  virtual const std::vector<JointLimits>& limits() const = 0;
  virtual double period_s() const = 0;

  virtual void configure() = 0;  // throws std::runtime_error naming what is wrong
  virtual Result power(bool on) = 0;
  virtual Result servo(bool on) = 0;
  virtual Result read(JointState& state) = 0;
  virtual Result write(const JointCommand& command, const std::vector<PdGains>& gains) = 0;
  // Brings every joint to a controlled stop (hold position, zero feed-forward, then servo off).
  virtual Result controlled_stop() = 0;
  virtual std::uint32_t alarms() const = 0;  // the backend's own alarm bits
  virtual void clear_alarms() = 0;
  // Sleeps to the next absolute period deadline.
  virtual Result wait_for_period() = 0;
};

}  // namespace mcpc::hardware
