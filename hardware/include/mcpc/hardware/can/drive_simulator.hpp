// Simulated CiA 402 drives on the far end of the bus file descriptors (tests, benchmarks, and
// the mock robot behind the CAN layer). Each drive runs the CiA 402 power state machine, answers
// NMT, applies RPDOs at SYNC (cyclic synchronous position), runs its joint's PD loop on a plant,
// and replies with TPDO1/TPDO2; it produces heartbeats and consumes the master's.
//
// Fault injection: dropped and late state frames, heartbeat loss, EMCY, bus-off error frames,
// following error, and a stalled bus (the master's send queue fills up).
//
// Run it synchronously (process(): handle everything pending, from the test's thread, so tests
// are deterministic) or on its own thread (start()/stop()).
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <span>
#include <thread>
#include <vector>

#include "mcpc/hardware/can/can_config.hpp"
#include "mcpc/hardware/can/canopen.hpp"

namespace mcpc::hardware::can {

// What a drive's position loop asks of the joint, and what the joint does. Joint units.
struct DriveTarget {
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double torque_ff_nm = 0.0;
  double kp = 0.0;
  double kd = 0.0;
  bool enabled = false;  // operation enabled; a disabled drive applies no torque
};
struct DriveMeasurement {
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double torque_nm = 0.0;
};

// The mechanics behind the drives. The default is one rigid inertia per joint (reflected rotor
// inertia plus a link inertia) with viscous friction; the mock robot supplies rigid-body physics.
class DrivePlant {
 public:
  virtual ~DrivePlant() = default;
  // Advances by dt_s with the given targets (one per joint, in configuration order) and writes
  // the measurement of every joint.
  virtual void step(std::span<const DriveTarget> targets, double dt_s,
                    std::span<DriveMeasurement> measured) = 0;
  // What the sensor nodes measure after the last step (state sized for the configuration's
  // sensor layout); the default measures nothing (zeros).
  virtual void read_sensors(SensorState& state) { static_cast<void>(state); }
};

class DriveSimulator {
 public:
  // `bus_fds`: the simulator's end of each bus, in configuration order; owned. `plant` may be
  // null (independent joints). The plant is stepped once per SYNC on bus 0.
  DriveSimulator(const CanConfig& config, std::vector<int> bus_fds, DrivePlant* plant = nullptr);
  ~DriveSimulator();
  DriveSimulator(const DriveSimulator&) = delete;
  DriveSimulator& operator=(const DriveSimulator&) = delete;

  // Handles every frame pending on every bus (and due late frames); returns frames handled.
  int process();
  // Runs process() on a thread woken by poll(); at SCHED_FIFO `rt_priority` when > 0 and
  // permitted (silently normal priority otherwise), pinned to CPU `cpu` when >= 0 (the drives
  // are hardware of their own: in benchmarks they must not share the servo thread's CPU).
  // Returns an empty string, or why the thread could not be pinned (it then runs unpinned).
  std::string start(int rt_priority = 0, int cpu = -1);
  void stop();

  // Initial joint positions (before NMT start).
  void set_positions(std::span<const double> q_rad);
  std::vector<DriveMeasurement> measurements() const;
  std::vector<DriveTarget> targets() const;
  DriveState drive_state(std::size_t joint) const;
  std::uint64_t syncs_seen() const { return syncs_.load(); }
  // Diagnostics of the thread started by start(): its kernel thread id (0 before start), and
  // for the last SYNC it answered, when it began (CLOCK_MONOTONIC ns) and on which CPU.
  int thread_id() const { return thread_id_.load(); }
  std::int64_t last_sync_ns() const { return last_sync_ns_.load(); }
  int last_sync_cpu() const { return last_sync_cpu_.load(); }

  // Fault injection (thread-safe).
  void drop_state_frames(std::size_t joint, int cycles);
  void delay_state_frames(std::size_t joint, int cycles, std::uint64_t delay_ns);
  void set_heartbeat(std::size_t joint, bool producing);
  void emergency(std::size_t joint, std::uint16_t error_code);
  void bus_off(std::size_t bus);      // error frame with CAN_ERR_BUSOFF; bus goes silent
  void bus_restart(std::size_t bus);  // error frame with CAN_ERR_RESTARTED; bus answers again
  void stall_bus(std::size_t bus, bool stalled);       // stop reading: the master's queue fills
  void disturb(std::size_t joint, double offset_rad);  // shifts the joint: following error
  double following_error_window_rad = 0.1;             // 0x6065: statusword bit 13 beyond it
  double heartbeat_period_s = 0.1;
  double master_heartbeat_timeout_s = 0.5;  // drive faults (EMCY 0x8130) beyond it

 private:
  struct Drive;
  struct Delayed {
    std::size_t bus;
    std::int64_t release_ns;
    can_frame frame;
  };
  void handle(std::size_t bus, const can_frame& frame, std::int64_t now);
  void on_sync(std::size_t bus, std::int64_t now);
  void apply_controlword(Drive& drive, std::uint16_t controlword);
  void fault(std::size_t joint, std::uint16_t code, std::int64_t now);
  void emit(std::size_t bus, const can_frame& frame);
  void periodic(std::int64_t now);

  const CanConfig config_;
  std::vector<int> fds_;
  DrivePlant* plant_;
  mutable std::mutex mutex_;
  std::vector<Drive> drives_;
  std::vector<DriveTarget> targets_;
  std::vector<DriveMeasurement> measured_;
  SensorState sensor_state_;  // of the plant's sensors, sized for config_.sensor_layout()
  std::vector<Delayed> delayed_;
  std::vector<bool> bus_silent_;
  std::vector<bool> bus_stalled_;
  std::vector<bool> sync_pending_;
  std::int64_t last_step_ns_ = 0;
  std::vector<std::int64_t> master_heartbeat_ns_;  // per bus
  std::atomic<std::uint64_t> syncs_{0};
  std::atomic<int> thread_id_{0};
  std::atomic<std::int64_t> last_sync_ns_{0};
  std::atomic<int> last_sync_cpu_{-1};
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace mcpc::hardware::can
