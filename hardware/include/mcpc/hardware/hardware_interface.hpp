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

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "mcpc/model/model.hpp"

namespace mcpc::hardware {

enum class LifecycleState : std::uint8_t { unconfigured, inactive, active, error, finalized };

enum class [[nodiscard]] Result : std::uint8_t{
    ok,
    wrong_state,      // operation not allowed in the current lifecycle state
    invalid_command,  // wrong size, NaN, outside position or velocity limits
    alarm,            // an alarm is latched: commands refused until clear_alarms()
    stale_state,      // state frames missing or late
    drive_fault,      // a drive reported a fault (EMCY, statusword fault bit, heartbeat loss)
    bus_error,        // CAN error frame, bus-off, ENOBUFS
    deadline_missed,  // wait_for_period woke after the next deadline had passed
};

constexpr std::string_view to_string(Result result) {
  switch (result) {
    case Result::ok:
      return "ok";
    case Result::wrong_state:
      return "wrong_state";
    case Result::invalid_command:
      return "invalid_command";
    case Result::alarm:
      return "alarm";
    case Result::stale_state:
      return "stale_state";
    case Result::drive_fault:
      return "drive_fault";
    case Result::bus_error:
      return "bus_error";
    case Result::deadline_missed:
      return "deadline_missed";
  }
  return "unknown";
}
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
  std::int64_t stamp_ns = 0;  // CLOCK_MONOTONIC time of the measurement
};

// Joint references, in joint order. Sized once at configure().
struct JointCommand {
  std::vector<double> position_rad;
  std::vector<double> velocity_rad_s;
  std::vector<double> torque_ff_nm;
  double gain_scale = 1.0;  // multiplies the configured PD gains, in [0, 1]
};

// Joint limits and PD gains: the model layer's types (rad, rad/s, N·m; N·m/rad, N·m·s/rad).
using JointLimits = model::JointLimits;
using PdGains = model::PdGains;

// The floating base's pose and twist and, per contact surface, its force and position, all in
// the world frame: what the mock robot knows as MuJoCo's ground truth (HardwareBackend::
// base_truth), or what the base estimator (estimation/base_estimator.hpp) makes of the sensors.
// Sized once (configuration time).
struct ContactSample {
  std::string name;  // contact surface (right_foot, ...)
  std::array<double, 3> force_world_n{};
  std::array<double, 3> torque_world_nm{};  // about position_world_m
  std::array<double, 3> position_world_m{};
  bool in_contact = false;
};

struct BaseSample {
  std::int64_t stamp_ns = 0;  // CLOCK_MONOTONIC
  std::array<double, 3> position_m{};
  std::array<double, 4> orientation_wxyz{1.0, 0.0, 0.0, 0.0};
  std::array<double, 3> linear_velocity_m_s{};
  std::array<double, 3> angular_velocity_rad_s{};
  std::vector<ContactSample> contacts;
};

// What HRP-2 measures beside its joint encoders, and nothing more: the chest IMU (rate gyro and
// accelerometer, no attitude: attitude is estimated) and one 6-axis force/torque sensor per
// ankle and wrist. Names and frames are the backend's SensorLayout.
struct ImuSample {
  // In the IMU's frame (the IMU link's frame): rad/s, and the specific force a - g in m/s²
  // (at rest on flat ground it reads +9.81 along the world's up axis).
  std::array<double, 3> angular_velocity_rad_s{};
  std::array<double, 3> linear_acceleration_m_s2{};
};

struct WrenchSample {
  // The wrench the environment exerts on the robot through the sensor, expressed in the contact
  // surface's frame (SensorLayout::force_sensors[i].frame) and taken about its origin (N, N·m).
  std::array<double, 3> force_n{};
  std::array<double, 3> torque_nm{};
};

struct SensorState {
  std::int64_t stamp_ns = 0;  // CLOCK_MONOTONIC time of the measurement
  ImuSample imu;
  std::vector<WrenchSample> wrenches;  // in SensorLayout::force_sensors order
};

struct ForceSensorInfo {
  std::string contact;  // the robot file's contact surface it measures (right_foot, ...)
  std::string link;     // the link it is mounted in (RLEG_LINK5, ...)
  std::string frame;    // the model frame its wrench is expressed in (RLEG_SOLE, ...)
};

struct SensorLayout {
  std::string imu_link;  // the link the IMU is fixed to (CHEST_LINK1); its frame is the link's
  std::vector<ForceSensorInfo> force_sensors;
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
  // The absolute CLOCK_MONOTONIC deadline (ns) the last wait_for_period() slept to, or 0 when the
  // backend does not keep one; the wrapper measures wake-up lateness against it.
  virtual std::int64_t last_deadline_ns() const { return 0; }
  // When the last wait_for_period() woke up (before any I/O it does), or 0 when not kept.
  virtual std::int64_t last_wake_ns() const { return 0; }
  // Fills `sample` with the base's ground truth and returns true when the backend knows it (a
  // simulation: the mock's MuJoCo state); false, writing nothing, otherwise. For recording and
  // comparison only: no real robot has it. Real-time safe once `sample` has been filled once.
  virtual bool base_truth(BaseSample& sample) const {
    static_cast<void>(sample);
    return false;
  }
  // The backend's IMU and force sensors, or nullptr when it has none (configuration time; the
  // layout stays valid for the backend's life).
  virtual const SensorLayout* sensors() const { return nullptr; }
  // Reads the sensors of the last period into `state` (sized from sensors()). wrong_state when
  // the backend has none; stale_state when no new measurement arrived. Real-time safe.
  virtual Result read_sensors(SensorState& state) {
    static_cast<void>(state);
    return Result::wrong_state;
  }
  // False while the robot cannot start a motion although its servos are on: the mock hanging
  // from its crane. A real robot's crane is the operator's: true.
  virtual bool ready_for_motion() const { return true; }
  // A horizontal (world x, y) force on the base for `duration_s`, from the next period on: a push
  // (simulated robots only; wrong_state elsewhere). Real-time safe.
  virtual Result push_base(const std::array<double, 3>& force_world_n, double duration_s) {
    static_cast<void>(force_world_n);
    static_cast<void>(duration_s);
    return Result::wrong_state;
  }
  // True once the simulated robot has fallen (fall rule of the mock, mujoco_robot.hpp). Latched
  // until the backend is configured again; always false for a real robot.
  virtual bool fallen() const { return false; }
  // Why it fell, once fallen() (the rule and the link; stable from then on); "" otherwise.
  virtual const char* fall_reason() const { return ""; }
  // The contact bodies active now (bit i: the world's contact body i, see mock::World), for the
  // fall rule; 0: not known. Real-time safe.
  virtual void set_active_contacts(std::uint32_t mask) { static_cast<void>(mask); }
};

// ---------------------------------------------------------------------------------------------
// The non-virtual wrapper.

// Safety settings shared by every backend (hrpsys `robot.cpp` practice, docs/architecture.md).
struct SafetyConfig {
  double servo_on_ramp_s = 5.0;         // gains ramp linearly from 0 to 1 over this time
  double tracking_error_max_rad = 0.2;  // |q - q_cmd| above this on any joint -> stop + alarm
  // The tracking check starts once the servo-on ramp passes this fraction: at the first gains of
  // the ramp a joint cannot hold against gravity by design (it is pulled back as gains rise).
  double tracking_check_from_ramp = 0.5;
  double velocity_margin = 1.0;  // commands may move at margin * velocity_max
  int stale_state_periods = 3;   // state stamps not advancing this many periods -> alarm
};

// Durations of one kind of call, in nanoseconds (CLOCK_MONOTONIC). No allocation.
struct TimingStats {
  std::uint64_t count = 0;
  std::int64_t last_ns = 0;
  std::int64_t max_ns = 0;
  double mean_ns = 0.0;  // running mean
  void add(std::int64_t duration_ns);
};

// What the wrapper measured: durations of read/write, wake-up lateness of wait_for_period (the
// cycle jitter: wake time minus the absolute deadline) and missed deadlines.
struct CycleStats {
  TimingStats read;
  TimingStats write;
  TimingStats sensors;
  TimingStats wake_latency;
  std::uint64_t missed_deadlines = 0;
  std::uint64_t refused_commands = 0;
  std::uint64_t controlled_stops = 0;
};

// Lifecycle (ros2_control manner):
//   unconfigured --configure()--> inactive --activate()--> active --deactivate()--> inactive
//   any --alarm--> error --clear_alarms()--> inactive;  any --shutdown()--> finalized
// inactive: powered, states readable, servos off. active: servos on, commands accepted.
// error: an alarm is latched; servos were brought to a controlled stop; read() still works.
//
// Safety rules, the same for every backend:
// - activate(): the command is set to the measured angle and the gain scale ramps from 0 to 1
//   over SafetyConfig::servo_on_ramp_s, counted in servo periods (the caller's gain_scale
//   multiplies it). The tracking check starts once the ramp passes tracking_check_from_ramp.
// - write(): every command is checked (size, finite, position limits, |v_cmd| and the step
//   |q_cmd - q_cmd_prev| / period against the velocity limit). A violation raises an alarm.
// - read(): tracking error, stale state (backend result or stamps not advancing) and the
//   backend's own alarms (drive fault, heartbeat, EMCY, bus errors) raise an alarm.
// - An alarm calls HardwareBackend::controlled_stop() once, moves to `error` and stays latched
//   until clear_alarms(). It is no substitute for the hard-wired emergency stop.
class HardwareInterface {
 public:
  explicit HardwareInterface(std::unique_ptr<HardwareBackend> backend, SafetyConfig safety = {});
  ~HardwareInterface();
  HardwareInterface(const HardwareInterface&) = delete;
  HardwareInterface& operator=(const HardwareInterface&) = delete;
  HardwareInterface(HardwareInterface&&) = delete;
  HardwareInterface& operator=(HardwareInterface&&) = delete;

  // Configuration time (may throw std::runtime_error naming what is wrong).
  void configure();  // unconfigured -> inactive: backend configured and powered
  // Real-time safe transitions.
  Result activate();      // inactive -> active: servo on with the gain ramp
  Result deactivate();    // active -> inactive: controlled stop, servo off
  Result shutdown();      // any -> finalized: servo off, power off
  Result clear_alarms();  // error -> inactive (servos stay off; activate() again)
  // Requests a controlled stop from outside (watchdog, operator): latches alarm_controlled_stop.
  void request_stop();

  // Cycle: wait_for_period(); read(state); ...; write(command).
  Result read(JointState& state);
  Result write(const JointCommand& command);
  Result wait_for_period();

  LifecycleState state() const { return state_; }
  std::uint32_t alarms() const { return alarms_; }  // wrapper + backend bits, latched
  std::size_t joint_count() const { return joint_count_; }
  const std::vector<std::string>& joint_names() const { return backend_->joint_names(); }
  const std::vector<JointLimits>& limits() const { return backend_->limits(); }
  double period_s() const { return backend_->period_s(); }
  double gain_ramp() const { return ramp_; }  // current servo-on ramp factor in [0, 1]
  int first_bad_joint() const { return first_bad_joint_; }  // joint of the last alarm, or -1
  const CycleStats& stats() const { return stats_; }
  const SafetyConfig& safety() const { return safety_; }
  // The backend's ground truth where it has one (HardwareBackend::base_truth).
  bool base_truth(BaseSample& sample) const { return backend_->base_truth(sample); }
  // The IMU and force sensors (HardwareBackend::sensors, read_sensors): nullptr without sensors.
  const SensorLayout* sensors() const { return backend_->sensors(); }
  // Reads the sensors (timed in stats().sensors); refused before configure() and after shutdown.
  Result read_sensors(SensorState& state);
  SensorState make_sensor_state() const;  // sized for sensors() (configuration time)
  HardwareBackend& backend() { return *backend_; }
  const HardwareBackend& backend() const { return *backend_; }
  // Configured PD gains (full scale); set once before activate() (not during the cycle).
  void set_gains(const std::vector<PdGains>& gains);
  const std::vector<PdGains>& gains() const { return gains_; }

  // Helpers sized for this interface (configuration time).
  JointState make_state() const;
  JointCommand make_command() const;

 private:
  void raise(std::uint32_t bits, int joint);
  bool check_command(const JointCommand& command);

  std::unique_ptr<HardwareBackend> backend_;
  SafetyConfig safety_;
  LifecycleState state_ = LifecycleState::unconfigured;
  std::uint32_t alarms_ = alarm_none;
  int first_bad_joint_ = -1;
  std::size_t joint_count_ = 0;
  std::vector<PdGains> gains_;         // configured, full scale
  std::vector<PdGains> scaled_gains_;  // sent this cycle
  JointCommand command_;               // last accepted command (sent again if none is written)
  std::vector<double> measured_rad_;   // last measured positions
  std::int64_t last_stamp_ns_ = 0;
  int stale_periods_ = 0;
  bool have_measurement_ = false;
  double ramp_ = 0.0;
  std::uint64_t ramp_periods_ = 0;
  CycleStats stats_;
};

}  // namespace mcpc::hardware
