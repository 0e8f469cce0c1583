#include "mcpc/hardware/can/can_backend.hpp"
#include "mcpc/rt/clock.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <ctime>
#include <stdexcept>

namespace mcpc::hardware::can {
namespace {

constexpr std::size_t max_buses = 16;

std::uint16_t gain_to_u16(double value, double unit) {
  return static_cast<std::uint16_t>(std::clamp(std::lround(value / unit), 0l, 65535l));
}

}  // namespace

std::string_view to_string(DriveState state) {
  switch (state) {
    case DriveState::not_ready_to_switch_on:
      return "not ready to switch on";
    case DriveState::switch_on_disabled:
      return "switch on disabled";
    case DriveState::ready_to_switch_on:
      return "ready to switch on";
    case DriveState::switched_on:
      return "switched on";
    case DriveState::operation_enabled:
      return "operation enabled";
    case DriveState::quick_stop_active:
      return "quick stop active";
    case DriveState::fault_reaction_active:
      return "fault reaction active";
    case DriveState::fault:
      return "fault";
  }
  return "unknown";
}

std::string_view describe_emergency(std::uint16_t code) {
  if (code == 0x0000) return "error reset / no error";
  if (code == 0x8611) return "following error (position)";
  if (code == 0x8130) return "life guard / heartbeat error";
  if ((code & 0xFF00) == 0x8100) return "communication error";
  if ((code & 0xFF00) == 0x8200) return "protocol error (PDO length)";
  switch (code & 0xF000) {
    case 0x1000:
      return "generic error";
    case 0x2000:
      return "current (over-current, short circuit)";
    case 0x3000:
      return "voltage (over/under voltage)";
    case 0x4000:
      return "temperature";
    case 0x5000:
      return "device hardware";
    case 0x6000:
      return "device software";
    case 0x7000:
      return "additional modules (encoder, motor)";
    case 0x8000:
      return "monitoring";
    case 0x9000:
      return "external error";
    case 0xF000:
      return "additional functions / device specific";
    default:
      return "unknown error class";
  }
}

CanBackend::CanBackend(CanConfig config, std::vector<int> bus_fds)
    : config_(std::move(config)), fds_(std::move(bus_fds)) {
  if (fds_.size() != config_.buses.size()) {
    for (int fd : fds_) ::close(fd);
    throw std::invalid_argument("CanBackend: " + std::to_string(fds_.size()) +
                                " file descriptors for " + std::to_string(config_.buses.size()) +
                                " buses");
  }
  if (fds_.size() > max_buses) throw std::invalid_argument("CanBackend: at most 16 buses");
  names_ = config_.joint_names();
  limits_ = config_.joint_limits();
  layout_ = config_.sensor_layout();
  sensor_raw_.assign(config_.sensors.size(), {});
  sensor_received_.assign(config_.sensors.size(), 0);
  node_to_sensor_.assign(fds_.size() * 128, -1);
  for (std::size_t i = 0; i < config_.sensors.size(); ++i) {
    const SensorNodeConfig& sensor = config_.sensors[i];
    if (sensor.bus < fds_.size()) {
      node_to_sensor_[sensor.bus * 128 + sensor.node] = static_cast<std::int16_t>(i);
    }
  }
}

Result CanBackend::read_sensors(SensorState& state) {
  if (!powered_) return Result::wrong_state;
  if (config_.sensors.empty()) return Result::wrong_state;
  if (state.wrenches.size() + 1 != config_.sensors.size()) return Result::invalid_command;
  bool complete = true;
  for (std::size_t i = 0; i < config_.sensors.size(); ++i) {
    const SensorNodeConfig& sensor = config_.sensors[i];
    const auto& raw = sensor_raw_[i];
    complete = complete && sensor_received_[i] == 3u;
    std::array<double, 3> first{}, second{};
    for (std::size_t k = 0; k < 3; ++k) {
      first[k] = raw[k] * sensor.scale_1;
      second[k] = raw[3 + k] * sensor.scale_2;
    }
    if (i == 0) {
      state.imu.angular_velocity_rad_s = first;
      state.imu.linear_acceleration_m_s2 = second;
    } else {
      state.wrenches[i - 1].force_n = first;
      state.wrenches[i - 1].torque_nm = second;
    }
  }
  state.stamp_ns = sync_ns_;
  return complete ? Result::ok : Result::stale_state;
}

CanBackend::~CanBackend() {
  if (powered_) (void)power(false);
  for (int fd : fds_) ::close(fd);
}

void CanBackend::configure() {
  if (check_bus_load_) {
    check_configuration(config_);
  }
  for (std::size_t b = 0; b < fds_.size(); ++b) {
    const int flags = ::fcntl(fds_[b], F_GETFL);
    if (flags < 0 || ::fcntl(fds_[b], F_SETFL, flags | O_NONBLOCK) < 0) {
      throw std::runtime_error("CanBackend: bus '" + config_.buses[b].name +
                               "': file descriptor is not usable");
    }
  }
  const std::size_t n = config_.joints.size();
  bus_counters_.assign(fds_.size(), BusCounters{});
  drives_.assign(n, DriveStatus{});
  commands_.assign(n, CommandPdo{});
  states_.assign(n, StatePdo{});
  received_.assign(n, 0);
  measured_rad_.assign(n, 0.0);
  node_to_joint_.assign(fds_.size() * 128, -1);
  for (std::size_t j = 0; j < n; ++j) {
    node_to_joint_[config_.joints[j].bus * 128 + config_.joints[j].node] =
        static_cast<std::int16_t>(j);
  }
  timer_.set_period(static_cast<std::uint64_t>(std::llround(1e9 / config_.rate_hz)));
  if (config_.wake_spin_us > 0.0) {
    timer_.set_spin(static_cast<std::uint64_t>(std::llround(config_.wake_spin_us * 1e3)));
  }
  configured_ = true;
}

int CanBackend::joint_of(std::size_t bus, std::uint8_t node) const {
  if (node >= 128) return -1;
  return node_to_joint_[bus * 128 + node];
}

bool CanBackend::all_enabled() const {
  return std::all_of(drives_.begin(), drives_.end(),
                     [](const DriveStatus& d) { return d.state == DriveState::operation_enabled; });
}

void CanBackend::raise(std::uint32_t bits, int joint) {
  if (alarms_ == alarm_none) alarm_joint_ = joint;
  alarms_ |= bits;
}

void CanBackend::send(std::size_t bus, const can_frame& frame) {
  BusCounters& counters = bus_counters_[bus];
  if (counters.bus_off) return;  // a controller in bus-off transmits nothing
  const ssize_t sent = ::send(fds_[bus], &frame, sizeof(frame), MSG_DONTWAIT | MSG_NOSIGNAL);
  if (sent == static_cast<ssize_t>(sizeof(frame))) {
    ++counters.tx_frames;
    return;
  }
  if (sent < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK)) {
    ++counters.tx_overflows;
    raise(alarm_tx_overflow, -1);
  } else {
    raise(alarm_bus_error, -1);
  }
}

Result CanBackend::power(bool on) {
  if (!configured_) return Result::wrong_state;
  const std::int64_t now = rt::monotonic_ns();
  if (on) {
    // NMT start of every node (broadcast), then the drives' heartbeats are monitored.
    for (std::size_t b = 0; b < fds_.size(); ++b) send(b, encode_nmt(NmtCommand::start, 0));
    for (auto& drive : drives_) {
      drive.last_heartbeat_ns = now;
      drive.heartbeat_lost = false;
    }
    next_heartbeat_ns_ = now;
    powered_ = true;
  } else {
    enable_ = false;
    for (std::size_t b = 0; b < fds_.size(); ++b) send(b, encode_nmt(NmtCommand::stop, 0));
    powered_ = false;
  }
  return (alarms_ & (alarm_bus_error | alarm_tx_overflow)) != 0 ? Result::bus_error : Result::ok;
}

Result CanBackend::servo(bool on) {
  if (!powered_) return Result::wrong_state;
  if (on && alarms_ != alarm_none) return Result::alarm;
  enable_ = on;
  stopping_ = false;
  if (on) {
    // Start holding the measured position.
    for (std::size_t j = 0; j < commands_.size(); ++j) {
      commands_[j].target_position = states_[j].position;
      commands_[j].velocity_offset = 0;
      commands_[j].torque_offset = 0;
    }
  }
  return Result::ok;
}

Result CanBackend::write(const JointCommand& command, const std::vector<PdGains>& gains) {
  if (!powered_) return Result::wrong_state;
  const std::size_t n = commands_.size();
  if (command.position_rad.size() != n || command.velocity_rad_s.size() != n ||
      command.torque_ff_nm.size() != n || gains.size() != n) {
    return Result::invalid_command;
  }
  if (stopping_) return Result::alarm;  // the controlled stop owns the command
  for (std::size_t j = 0; j < n; ++j) {
    const JointConfig& joint = config_.joints[j];
    CommandPdo& pdo = commands_[j];
    pdo.target_position = joint.position_to_counts(command.position_rad[j]);
    pdo.velocity_offset = joint.velocity_to_counts(command.velocity_rad_s[j]);
    pdo.torque_offset = joint.torque_to_permille(command.torque_ff_nm[j]);
    pdo.kp = gain_to_u16(gains[j].kp, 1.0);
    pdo.kd = gain_to_u16(gains[j].kd, 0.01);
  }
  return alarms_ != alarm_none ? Result::alarm : Result::ok;
}

Result CanBackend::controlled_stop() {
  if (!powered_) return Result::wrong_state;
  // Hold the measured position with the gains in use, no feed-forward, then disable.
  for (std::size_t j = 0; j < commands_.size(); ++j) {
    commands_[j].target_position = states_[j].position;
    commands_[j].velocity_offset = 0;
    commands_[j].torque_offset = 0;
  }
  stopping_ = enable_;
  stop_cycles_left_ =
      std::max(1, static_cast<int>(std::lround(config_.stop_hold_s * config_.rate_hz)));
  return Result::ok;
}

void CanBackend::clear_alarms() {
  alarms_ = alarm_none;
  alarm_joint_ = -1;
  const std::int64_t now = rt::monotonic_ns();
  for (auto& counters : bus_counters_)
    counters.bus_off = false;  // restart-ms restarts the controller
  for (auto& drive : drives_) {
    drive.heartbeat_lost = false;
    drive.last_heartbeat_ns = now;
    drive.missed_cycles = 0;
    drive.last_emergency_code = 0;
  }
  fault_reset_cycles_ = 3;  // a rising edge of controlword bit 7, then back to shutdown
  next_heartbeat_ns_ = 0;   // tell every drive at once that the master is alive
}

void CanBackend::handle_frame(std::size_t bus, const can_frame& frame, bool late) {
  BusCounters& counters = bus_counters_[bus];
  ++counters.rx_frames;
  if ((frame.can_id & CAN_ERR_FLAG) != 0) {
    ++counters.error_frames;
    const ErrorFrameInfo info = decode_error_frame(frame);
    if (info.restarted) counters.bus_off = false;
    if (info.bus_off) {
      counters.bus_off = true;
      raise(alarm_bus_off, -1);
    }
    if (info.controller_problem || info.protocol_or_ack || info.tx_timeout)
      raise(alarm_bus_error, -1);
    return;
  }
  const canid_t id = frame.can_id & CAN_SFF_MASK;
  const canid_t function = id & 0x780;
  const auto node = static_cast<std::uint8_t>(id & 0x7F);
  if (const int sensor = node_to_sensor_[bus * 128 + node];
      sensor >= 0 && (function == cob_tpdo1 || function == cob_tpdo2)) {
    if (frame.can_dlc != 6) return;
    if (late) {
      ++counters.late_frames;
      return;
    }
    const auto s = static_cast<std::size_t>(sensor);
    const std::size_t offset = function == cob_tpdo1 ? 0 : 3;
    for (std::size_t k = 0; k < 3; ++k) sensor_raw_[s][offset + k] = get_i16(frame.data + 2 * k);
    sensor_received_[s] |= function == cob_tpdo1 ? 1u : 2u;
    return;
  }
  const int joint = joint_of(bus, node);
  if (joint < 0) return;  // not one of ours (another master's traffic, our own echo)
  const auto j = static_cast<std::size_t>(joint);
  DriveStatus& drive = drives_[j];
  switch (function) {
    case cob_tpdo1:
      if (frame.can_dlc != 8) break;
      if (late) {
        ++counters.late_frames;
        break;
      }
      states_[j].statusword = get_u16(frame.data);
      states_[j].position = get_i32(frame.data + 2);
      states_[j].torque = get_i16(frame.data + 6);
      received_[j] |= 1u;
      break;
    case cob_tpdo2:
      if (frame.can_dlc != 8) break;
      if (late) {
        ++counters.late_frames;
        break;
      }
      states_[j].velocity = get_i32(frame.data);
      states_[j].following_error = get_i32(frame.data + 4);
      received_[j] |= 2u;
      break;
    case cob_emcy: {
      if (id == cob_sync) break;
      const Emergency emcy = decode_emcy(frame);
      if (emcy.error_code == 0) break;  // error reset
      drive.last_emergency_code = emcy.error_code;
      raise(alarm_emergency_message | alarm_drive_fault, joint);
      break;
    }
    case cob_heartbeat:
      if (frame.can_dlc >= 1) {
        drive.nmt = static_cast<NmtState>(frame.data[0] & 0x7F);
        drive.last_heartbeat_ns = rt::monotonic_ns();
      }
      break;
    default:
      break;
  }
}

void CanBackend::drain(bool late) {
  can_frame frame{};
  for (std::size_t b = 0; b < fds_.size(); ++b) {
    for (;;) {
      const ssize_t got = ::recv(fds_[b], &frame, sizeof(frame), MSG_DONTWAIT);
      if (got != static_cast<ssize_t>(sizeof(frame))) break;
      handle_frame(b, frame, late);
    }
  }
}

Result CanBackend::wait_for_period() {
  if (!configured_) return Result::wrong_state;
  const bool on_time = timer_.wait();
  if (!powered_) return on_time ? Result::ok : Result::deadline_missed;
  // Whatever arrived since the last read() is late for its cycle.
  drain(true);

  const bool fault_reset = fault_reset_cycles_ > 0;
  if (fault_reset) --fault_reset_cycles_;
  if (stopping_ && --stop_cycles_left_ <= 0) {
    stopping_ = false;
    enable_ = false;
  }
  for (std::size_t j = 0; j < commands_.size(); ++j) {
    const std::size_t bus = config_.joints[j].bus;
    const std::uint8_t node = config_.joints[j].node;
    CommandPdo& pdo = commands_[j];
    if (fault_reset && drives_[j].state == DriveState::fault) {
      pdo.controlword = fault_reset_cycles_ == 1 ? cw_fault_reset : cw_shutdown;
    } else {
      pdo.controlword = next_controlword(drives_[j].state, enable_);
    }
    if (!enable_ && !stopping_) {
      pdo.target_position = states_[j].position;  // a disabled drive tracks where it is
      pdo.velocity_offset = 0;
      pdo.torque_offset = 0;
    }
    send(bus, encode_rpdo1(node, pdo));
    send(bus, encode_rpdo2(node, pdo));
    received_[j] = 0;
  }
  std::fill(sensor_received_.begin(), sensor_received_.end(), std::uint8_t{0});
  sync_ns_ = rt::monotonic_ns();
  for (std::size_t b = 0; b < fds_.size(); ++b) send(b, encode_sync());
  if (sync_ns_ >= next_heartbeat_ns_) {
    for (std::size_t b = 0; b < fds_.size(); ++b) {
      send(b, encode_heartbeat(config_.master_node, NmtState::operational));
    }
    next_heartbeat_ns_ = sync_ns_ + static_cast<std::int64_t>(config_.heartbeat_period_s * 1e9);
  }
  if (!on_time) return Result::deadline_missed;
  return (alarms_ & (alarm_bus_off | alarm_bus_error | alarm_tx_overflow)) != 0 ? Result::bus_error
                                                                                : Result::ok;
}

Result CanBackend::read(JointState& state) {
  if (!powered_) return Result::wrong_state;
  const std::size_t n = states_.size();
  if (state.position_rad.size() != n || state.velocity_rad_s.size() != n ||
      state.torque_nm.size() != n) {
    return Result::invalid_command;
  }
  // Collect this cycle's state PDOs, waiting at most a share of the period after the SYNC.
  const auto wait_ns =
      static_cast<std::uint64_t>(config_.state_wait_fraction * 1e9 / config_.rate_hz);
  const std::int64_t give_up_ns = sync_ns_ + wait_ns;
  std::array<pollfd, max_buses> polls{};
  for (;;) {
    drain(false);
    bool complete = true;
    for (std::size_t j = 0; j < n && complete; ++j) {
      complete = received_[j] == 3u || bus_counters_[config_.joints[j].bus].bus_off;
    }
    for (std::size_t i = 0; i < sensor_received_.size() && complete; ++i) {
      complete = sensor_received_[i] == 3u || bus_counters_[config_.sensors[i].bus].bus_off;
    }
    const std::int64_t now = rt::monotonic_ns();
    if (complete || sync_ns_ == 0 || now >= give_up_ns) break;
    for (std::size_t b = 0; b < fds_.size(); ++b) polls[b] = pollfd{fds_[b], POLLIN, 0};
    // ppoll, not poll: a timeout in whole milliseconds rounded up could hold the cycle up to
    // 1 ms past the state-wait budget.
    const std::int64_t timeout_ns = give_up_ns - now;
    const timespec timeout{static_cast<time_t>(timeout_ns / 1'000'000'000ull),
                           static_cast<long>(timeout_ns % 1'000'000'000ull)};
    if (::ppoll(polls.data(), fds_.size(), &timeout, nullptr) <= 0) {
      drain(false);
      break;
    }
  }

  const std::int64_t now = rt::monotonic_ns();
  const auto heartbeat_timeout_ns = static_cast<std::int64_t>(config_.heartbeat_timeout_s * 1e9);
  bool stale = false;
  bool complete = true;
  for (std::size_t j = 0; j < n; ++j) {
    const JointConfig& joint = config_.joints[j];
    DriveStatus& drive = drives_[j];
    const StatePdo& pdo = states_[j];
    if (received_[j] == 3u) {
      drive.reported = true;
      drive.missed_cycles = 0;
      drive.statusword = pdo.statusword;
      drive.state = decode_statusword(pdo.statusword);
      drive.following_error_counts = pdo.following_error;
      if ((drive.state == DriveState::fault || drive.state == DriveState::fault_reaction_active) &&
          fault_reset_cycles_ == 0) {
        raise(alarm_drive_fault, static_cast<int>(j));
      }
      if ((pdo.statusword & sw_following_error) != 0) {
        raise(alarm_tracking_error | alarm_drive_fault, static_cast<int>(j));
      }
    } else if (sync_ns_ != 0) {
      complete = false;
      if (++drive.missed_cycles >= config_.stale_state_cycles) {
        stale = true;
        raise(alarm_stale_state, static_cast<int>(j));
      }
    }
    if (now > drive.last_heartbeat_ns + heartbeat_timeout_ns && !drive.heartbeat_lost) {
      drive.heartbeat_lost = true;
      raise(alarm_heartbeat_lost | alarm_drive_fault, static_cast<int>(j));
    }
    state.position_rad[j] = joint.counts_to_position(pdo.position);
    state.velocity_rad_s[j] = joint.counts_to_velocity(pdo.velocity);
    state.torque_nm[j] = joint.permille_to_torque(pdo.torque);
  }
  if (complete && sync_ns_ != 0) state_stamp_ns_ = sync_ns_;
  state.stamp_ns = state_stamp_ns_;
  // Until every drive has answered once there is no measurement to hold at servo-on.
  const bool all_reported =
      std::all_of(drives_.begin(), drives_.end(), [](const DriveStatus& d) { return d.reported; });
  if (stale || !all_reported) return Result::stale_state;
  if ((alarms_ & (alarm_bus_off | alarm_bus_error | alarm_tx_overflow)) != 0)
    return Result::bus_error;
  if ((alarms_ & (alarm_drive_fault | alarm_heartbeat_lost | alarm_emergency_message)) != 0) {
    return Result::drive_fault;
  }
  return Result::ok;
}

}  // namespace mcpc::hardware::can
