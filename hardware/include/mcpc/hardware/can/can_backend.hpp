// The HRP-2 backend: CiA 402 drives in cyclic synchronous position mode on several CAN buses.
//
// Every bus is a file descriptor that reads and writes whole `struct can_frame` records: a raw
// SocketCAN socket on the robot (open_can_socket()), or one end of a
// socketpair(AF_UNIX, SOCK_SEQPACKET) in tests and benchmarks, with DriveSimulator on the other.
// Nothing else in this file knows which it is.
//
// One cycle:  wait_for_period(): sleep to the absolute deadline; drain frames that arrived late;
//             send RPDO1/RPDO2 of every drive (the command for this SYNC), SYNC, and the master
//             heartbeat when due.
//             read(): collect TPDO1/TPDO2 of every drive (waiting at most state_wait_fraction of
//             the period), EMCY, heartbeats, error frames; convert to joint units.
//             write(): convert the command to drive units (no I/O; sent at the next SYNC).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mcpc/hardware/can/can_config.hpp"
#include "mcpc/hardware/can/canopen.hpp"
#include "mcpc/hardware/hardware_interface.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/periodic_timer.hpp"
#include "mcpc/rt/thread.hpp"

namespace mcpc::hardware::can {

// Opens a raw CAN socket on `interface` with CAN_RAW_ERR_FILTER for bus-off, controller, protocol,
// ACK and TX-timeout error frames, non-blocking. Throws std::runtime_error with the reason (on a
// kernel without CAN support: "Address family not supported by protocol").
int open_can_socket(const std::string& interface);

// Counters per bus, for diagnostics.
struct BusCounters {
  std::uint64_t tx_frames = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t late_frames = 0;
  std::uint64_t error_frames = 0;
  std::uint64_t tx_overflows = 0;  // ENOBUFS / EAGAIN on send: the device queue is full
  bool bus_off = false;
};

// What the master knows of one drive.
struct DriveStatus {
  DriveState state = DriveState::not_ready_to_switch_on;
  NmtState nmt = NmtState::boot_up;
  std::uint16_t statusword = 0;
  std::uint16_t last_emergency_code = 0;  // 0 when none was received
  std::int32_t following_error_counts = 0;
  int missed_cycles = 0;  // consecutive cycles without both state PDOs
  std::int64_t last_heartbeat_ns = 0;
  bool heartbeat_lost = false;
  bool reported = false;  // has sent its state PDOs at least once
};

class CanBackend final : public HardwareBackend {
 public:
  // Takes ownership of one file descriptor per configured bus, in the order of config.buses.
  CanBackend(CanConfig config, std::vector<int> bus_fds);
  // Opens a SocketCAN socket on each configured bus interface.
  static std::unique_ptr<CanBackend> open(CanConfig config);
  ~CanBackend() override;

  std::string_view name() const override { return "hrp2-can"; }
  const std::vector<std::string>& joint_names() const override { return names_; }
  const std::vector<JointLimits>& limits() const override { return limits_; }
  double period_s() const override { return 1.0 / config_.rate_hz; }

  void configure() override;
  Result power(bool on) override;
  Result servo(bool on) override;
  Result read(JointState& state) override;
  Result write(const JointCommand& command, const std::vector<PdGains>& gains) override;
  Result controlled_stop() override;
  std::uint32_t alarms() const override { return alarms_; }
  void clear_alarms() override;
  Result wait_for_period() override;
  std::int64_t last_deadline_ns() const override { return timer_.deadline_ns(); }
  std::int64_t last_wake_ns() const override { return timer_.wake_ns(); }
  // The configuration's sensor nodes (nullptr without any), read after each SYNC with the drives.
  const SensorLayout* sensors() const override {
    return config_.sensors.empty() ? nullptr : &layout_;
  }
  // stale_state when a sensor node's two PDOs did not both arrive for the last SYNC.
  Result read_sensors(SensorState& state) override;

  // Skips the bus-load check (benchmarks over socket pairs at rates no real bus carries).
  void set_bus_load_check(bool enabled) { check_bus_load_ = enabled; }
  // See PeriodicTimer::set_spin (default: the configuration's wake_spin_us).
  void set_wake_spin(std::int64_t spin_ns) { timer_.set_spin(spin_ns); }
  const rt::PeriodicTimer& timer() const { return timer_; }  // its diagnostics of the last wait
  // Diagnostics (not for the servo thread of another process: read from the owner thread).
  const CanConfig& config() const { return config_; }
  const std::vector<BusCounters>& bus_counters() const { return bus_counters_; }
  const std::vector<DriveStatus>& drives() const { return drives_; }
  int alarm_joint() const { return alarm_joint_; }  // joint of the first drive alarm, or -1
  bool all_enabled() const;

 private:
  void send(std::size_t bus, const can_frame& frame);
  void handle_frame(std::size_t bus, const can_frame& frame, bool late);
  int joint_of(std::size_t bus, std::uint8_t node) const;
  void raise(std::uint32_t bits, int joint);
  void drain(bool late);

  CanConfig config_;
  std::vector<int> fds_;
  std::vector<std::string> names_;
  std::vector<JointLimits> limits_;
  bool check_bus_load_ = true;
  bool configured_ = false;
  bool powered_ = false;
  bool enable_ = false;
  bool stopping_ = false;
  int stop_cycles_left_ = 0;
  int fault_reset_cycles_ = 0;
  std::uint32_t alarms_ = alarm_none;
  int alarm_joint_ = -1;
  rt::PeriodicTimer timer_;
  std::int64_t sync_ns_ = 0;
  std::int64_t next_heartbeat_ns_ = 0;
  std::vector<BusCounters> bus_counters_;
  std::vector<DriveStatus> drives_;
  std::vector<CommandPdo> commands_;
  std::vector<StatePdo> states_;
  std::vector<std::uint8_t> received_;       // bit 0: TPDO1, bit 1: TPDO2 this cycle
  std::vector<std::int16_t> node_to_joint_;  // bus * 128 + node -> joint, -1 if none
  std::vector<double> measured_rad_;
  std::int64_t state_stamp_ns_ = 0;
  // Sensor nodes: their layout, raw PDO values (three int16 per PDO) and arrivals this cycle.
  SensorLayout layout_;
  std::vector<std::array<std::int16_t, 6>> sensor_raw_;
  std::vector<std::uint8_t> sensor_received_;  // bit 0: TPDO1, bit 1: TPDO2 this cycle
  std::vector<std::int16_t> node_to_sensor_;   // bus * 128 + node -> sensor, -1 if none
};

}  // namespace mcpc::hardware::can
