// The mock robot: MuJoCo rigid-body physics with contacts, built from the project's own model
// (the URDF through mcpc::model::urdf_to_mjcf), a floating base, the floor and any obstacles,
// and joint PD servos at the physics rate (1 kHz) with the configured gains, clamped at the
// effort limits and applied as generalised joint forces (qfrc_applied).
//
// Like the real robot at servo-on, it starts hanging from a crane: a soft spring-damper on the
// base (a force, not a weld), lowered over `crane_lower_s` once released. Nothing holds the base
// after that.
//
// MockBackend exposes it as a HardwareBackend (what the bridge drives); MujocoPlant exposes it to
// the CAN drive simulator so the path CAN -> drives -> robot runs on the same physics.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "mcpc/hardware/can/can_config.hpp"
#include "mcpc/hardware/can/drive_simulator.hpp"
#include "mcpc/hardware/hardware_interface.hpp"
#include "mcpc/hardware/world.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/periodic_timer.hpp"
#include "mcpc/rt/thread.hpp"

struct mjModel_;
struct mjData_;

namespace mcpc::hardware::mock {

// The mock's sensors: what HRP-2 has (hardware_interface.hpp, SensorState), from MuJoCo's state
// plus white Gaussian noise (standard deviations below, per axis, drawn from one std::mt19937_64
// seeded with noise_seed at configure(), so a run is repeatable) and a constant gyro bias.
struct SensorNoise {
  bool enabled = true;
  std::uint64_t seed = 1;
  double gyro_rad_s = 0.002;                                    // white noise
  std::array<double, 3> gyro_bias_rad_s{0.004, -0.003, 0.002};  // constant, IMU frame
  double accel_m_s2 = 0.03;
  double force_n = 2.0;
  double torque_nm = 0.2;
  double encoder_rad = 0.0;  // HRP-2's encoders resolve ~1e-5 rad after the gear: 0 by default
};

struct MockOptions {
  std::string source;               // file loaded from, for messages
  std::string robot_yaml;           // config/robots/hrp2/hrp2.yaml: the robot description
  std::string servo_map;            // config/hardware/hrp2.yaml: joints, gains, limits, armature
  double rate_hz = 200.0;           // interface period (the bridge's servo rate)
  double physics_rate_hz = 1000.0;  // physics step and PD servo rate
  bool realtime = false;            // wait_for_period sleeps to absolute deadlines
  double floor_friction = 1.0;
  std::string extra_worldbody;         // obstacles (MJCF), beside world.obstacles
  World world;                         // the scenario's obstacles and contact bodies
  bool crane = true;                   // start hanging from the crane
  double crane_release_after_s = 5.5;  // after servo-on (ramp + margin), start lowering
  double crane_lower_s = 1.0;          // the crane's force fades out over this time
  double fall_height_m = 0.35;         // base below this: fallen
  double fall_tilt_rad = 0.6;          // base tilted beyond this: fallen
  // A contact body of the world not active in the current phase pressing with more than this on
  // the world for longer than unplanned_contact_grace_s: fallen (a hand still touching its table
  // while it lifts is not; nor a foot landing a few periods before its phase begins).
  double unplanned_contact_force_n = 100.0;
  double unplanned_contact_grace_s = 0.1;
  std::string imu_link = "CHEST_LINK1";  // where the IMU sits (its link frame)
  SensorNoise noise;
};

// Adds the noise model to exact sensor values (white noise from `rng`, the constant gyro bias).
void add_sensor_noise(const SensorNoise& noise, std::mt19937_64& rng,
                      std::normal_distribution<double>& unit_normal, SensorState& state);

// Loads config/hardware/mock.yaml (relative paths resolved against the file's directory); throws
// model::ConfigError naming the file, line and key.
MockOptions load_mock_options(const std::string& path);

struct FootTruth {
  std::string name;                      // its contact in the robot file (right_foot, ...)
  int body = -1;                         // MuJoCo body id
  std::array<double, 3> force_world{};   // total contact force on the foot, world frame, N
  std::array<double, 3> torque_world{};  // about `position`, world frame, N·m
  std::array<double, 3> position{};      // the contact frame's origin (the foot body origin when
                                         // the frame has no site), world frame
  bool in_contact = false;
};

struct GroundTruth {
  double time_s = 0.0;
  std::array<double, 3> base_position{};
  std::array<double, 4> base_quaternion{1, 0, 0, 0};  // w x y z
  std::array<double, 3> base_linear_velocity{};       // world frame
  std::array<double, 3> base_angular_velocity{};      // world frame
  // The contact bodies: the world's (the scenario's contacts), else the robot's feet.
  std::vector<FootTruth> feet;
  bool other_contact = false;  // a link that is not a contact body touches the floor or an obstacle
  std::string fall_reason;     // why `fallen` (set once, when it latches)
  bool fallen = false;         // latched from the first fall after the crane let go
  double crane_force_n = 0.0;  // |force| the crane applies now
  double push_force_n = 0.0;   // |force| of a push now
};

// One PD servo per joint: torque = kp (q_ref - q) + kd (v_ref - v) + tau_ff, clamped at the
// effort limit; zero torque when disabled. The same target a simulated CiA 402 drive receives.
using ServoTarget = can::DriveTarget;

class MujocoRobot {
 public:
  // The robot description loaded from options.robot_yaml.
  explicit MujocoRobot(const MockOptions& options);
  // From a robot description the caller has loaded already (options.robot_yaml is not read): its
  // URDF, half-sitting posture and base pose, capsules, armature, root link and feet.
  MujocoRobot(const MockOptions& options, const model::Robot& robot);
  ~MujocoRobot();
  MujocoRobot(const MujocoRobot&) = delete;
  MujocoRobot& operator=(const MujocoRobot&) = delete;

  const std::vector<std::string>& joint_names() const { return names_; }
  const std::vector<JointLimits>& limits() const { return limits_; }
  const std::vector<PdGains>& gains() const { return gains_; }
  // The posture it starts in: half-sitting, or the world's initial posture where it gives one.
  const std::vector<double>& half_sitting() const { return half_sitting_; }
  const can::CanConfig& servo_map() const { return servo_map_; }
  std::size_t joint_count() const { return names_.size(); }
  double physics_dt_s() const;

  // Puts the robot in half-sitting at rest, on the crane if options.crane.
  void reset();
  // Advances by `duration_s` (whole physics steps) with the servo targets held.
  void advance(std::span<const ServoTarget> targets, double duration_s);
  void joint_state(std::span<double> q, std::span<double> v, std::span<double> tau) const;
  const GroundTruth& ground_truth() const { return truth_; }
  bool finite() const;

  // The crane: engaged holds the base at its reset pose; release() starts lowering it.
  void engage_crane();
  void release_crane();
  bool crane_engaged() const { return crane_weight_ > 0.0; }
  // Shifts a joint's angle instantly (tests: a knock on the robot).
  void disturb(std::size_t joint, double offset_rad);
  // A force on the base body's origin (world frame) for `duration_s` from the next step on.
  void push(const std::array<double, 3>& force_world_n, double duration_s);
  // The contact bodies active now (bit i: options.world.contacts[i]; 0: not known).
  void set_active_contacts(std::uint32_t mask) { active_contacts_ = mask; }
  bool crane_gone() const { return crane_weight_ == 0.0; }

  // Sensors (SensorState order: layout().force_sensors). Exact values of the last period; the
  // backend adds the noise.
  const SensorLayout& sensor_layout() const { return layout_; }
  void read_sensors(SensorState& state) const;

 private:
  void step_once(std::span<const ServoTarget> targets);
  void update_truth();
  void update_sensors();

  MockOptions options_;
  can::CanConfig servo_map_;
  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;
  std::vector<std::string> names_;
  std::vector<JointLimits> limits_;
  std::vector<PdGains> gains_;
  std::vector<double> half_sitting_;
  std::array<double, 7> base_reset_{};
  std::vector<int> qpos_address_;
  std::vector<int> dof_address_;
  std::vector<double> applied_torque_;
  std::vector<int> foot_of_body_;  // body id -> contact body index (truth_.feet), -1 otherwise
  std::vector<int> foot_site_;     // per contact body: the MuJoCo site of its frame, or -1
  int base_body_ = -1;
  int floor_geom_ = -1;
  double crane_weight_ = 0.0;  // 1 engaged, fading to 0 while lowering
  bool crane_lowering_ = false;
  std::array<double, 3> push_force_{};
  long push_steps_left_ = 0;
  std::uint32_t active_contacts_ = 0;
  // Per contact body (truth_.feet): since when it presses where its phase has none (−1: it does
  // not).
  std::vector<double> unplanned_since_s_;
  GroundTruth truth_;
  // Sensors.
  SensorLayout layout_;
  std::vector<int> sensor_body_;  // per force sensor: MuJoCo body
  std::vector<int> sensor_site_;  // per force sensor: the site of its frame
  int imu_body_ = -1;
  std::array<double, 3> imu_velocity_prev_{};  // world frame, at the IMU link origin
  double imu_time_prev_ = -1.0;
  SensorState sensors_;
};

// The mock robot as a HardwareBackend. Physics advances in wait_for_period() by one period with
// the last written command (PD at the physics rate inside). Alarms: none of its own but
// alarm_drive_fault if the simulation diverges.
class MockBackend final : public HardwareBackend {
 public:
  explicit MockBackend(const MockOptions& options);
  ~MockBackend() override;

  std::string_view name() const override { return "mock"; }
  const std::vector<std::string>& joint_names() const override { return robot_->joint_names(); }
  const std::vector<JointLimits>& limits() const override { return robot_->limits(); }
  double period_s() const override { return 1.0 / options_.rate_hz; }

  void configure() override;
  Result power(bool on) override;
  Result servo(bool on) override;
  Result read(JointState& state) override;
  Result write(const JointCommand& command, const std::vector<PdGains>& gains) override;
  Result controlled_stop() override;
  std::uint32_t alarms() const override { return alarms_; }
  void clear_alarms() override { alarms_ = alarm_none; }
  Result wait_for_period() override;
  std::int64_t last_deadline_ns() const override {
    return options_.realtime ? timer_.deadline_ns() : 0;
  }
  std::int64_t last_wake_ns() const override { return options_.realtime ? timer_.wake_ns() : 0; }
  bool base_truth(BaseSample& sample) const override;  // the ground truth
  const SensorLayout* sensors() const override { return &robot_->sensor_layout(); }
  Result read_sensors(SensorState& state) override;  // MuJoCo's values plus SensorNoise
  bool ready_for_motion() const override { return robot_->crane_gone(); }
  Result push_base(const std::array<double, 3>& force_world_n, double duration_s) override;
  bool fallen() const override { return robot_->ground_truth().fallen; }
  const char* fall_reason() const override { return robot_->ground_truth().fall_reason.c_str(); }
  void set_active_contacts(std::uint32_t mask) override { robot_->set_active_contacts(mask); }

  MujocoRobot& robot() { return *robot_; }
  const GroundTruth& ground_truth() const { return robot_->ground_truth(); }
  double sim_time_s() const { return robot_->ground_truth().time_s; }
  const std::vector<ServoTarget>& servo_targets() const { return targets_; }
  // Tests: the next `periods` reads return the same stamp (a frozen state stream).
  void freeze_state(int periods) { frozen_periods_ = periods; }

 private:
  MockOptions options_;
  std::unique_ptr<MujocoRobot> robot_;
  rt::PeriodicTimer timer_;
  std::vector<ServoTarget> targets_;
  std::vector<double> q_, v_, tau_;  // scratch for the controlled stop
  bool powered_ = false;
  bool servo_on_ = false;
  int stop_periods_left_ = 0;
  double servo_on_time_s_ = -1.0;
  std::uint32_t alarms_ = alarm_none;
  std::int64_t stamp_ns_ = 0;
  int frozen_periods_ = 0;
  std::mt19937_64 noise_rng_;
  std::normal_distribution<double> unit_normal_{0.0, 1.0};
};

// The mock robot behind the CAN drive simulator: each SYNC advances the physics by the period,
// on the simulator's thread. What the servo thread asks of the robot (a push, the active
// contacts) and what it may know (fallen, off the crane) crosses threads through atomics.
class MujocoPlant final : public can::DrivePlant {
 public:
  // `crane_release_after_s` >= 0: the plant releases the crane that long (simulated time) after
  // every drive is enabled, as MockBackend does after servo-on; < 0: never (the caller does).
  explicit MujocoPlant(MujocoRobot& robot, SensorNoise noise = {},
                       double crane_release_after_s = -1.0)
      : robot_(robot),
        targets_(robot.joint_count()),
        noise_(noise),
        rng_(noise.seed),
        crane_release_after_s_(crane_release_after_s) {}
  void step(std::span<const can::DriveTarget> targets, double dt_s,
            std::span<can::DriveMeasurement> measured) override;
  // The robot's sensors with the noise model (on the simulator's thread, for the sensor nodes).
  void read_sensors(SensorState& state) override;

  // Any thread.
  void request_push(const std::array<double, 3>& force_world_n, double duration_s);
  void set_active_contacts(std::uint32_t mask) { active_.store(mask); }
  bool fallen() const { return fallen_.load(); }
  bool crane_gone() const { return crane_gone_.load(); }

 private:
  MujocoRobot& robot_;
  std::vector<ServoTarget> targets_;
  std::vector<double> q_, v_, tau_;
  SensorNoise noise_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_normal_{0.0, 1.0};
  std::atomic<double> push_x_{0.0}, push_y_{0.0}, push_duration_{0.0};
  std::atomic<bool> push_pending_{false};
  std::atomic<std::uint32_t> active_{0};
  std::atomic<bool> fallen_{false};
  std::atomic<bool> crane_gone_{false};
  double crane_release_after_s_ = -1.0;
  double enabled_since_s_ = -1.0;
};

}  // namespace mcpc::hardware::mock
