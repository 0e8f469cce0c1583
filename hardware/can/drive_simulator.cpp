#include "mcpc/hardware/can/drive_simulator.hpp"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <future>

#include "mcpc/hardware/hardware_interface.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/periodic_timer.hpp"
#include "mcpc/rt/thread.hpp"

namespace mcpc::hardware::can {

struct DriveSimulator::Drive {
  NmtState nmt = NmtState::preoperational;
  DriveState state = DriveState::switch_on_disabled;
  CommandPdo command;  // latest RPDO contents, applied at SYNC
  bool following_error = false;
  bool heartbeat = true;
  std::int64_t next_heartbeat_ns = 0;
  int drop_cycles = 0;
  int delay_cycles = 0;
  std::int64_t delay_ns = 0;
  double disturbance_rad = 0.0;
  bool consumer_event = false;  // master heartbeat lost; re-armed by the next heartbeat
};

namespace {

// One rigid inertia per joint with viscous friction, integrated with sub-steps.
void step_independent(const CanConfig& config, std::span<const DriveTarget> targets, double dt_s,
                      std::span<DriveMeasurement> measured) {
  constexpr int substeps = 10;
  const double h = dt_s / substeps;
  for (std::size_t j = 0; j < targets.size(); ++j) {
    const JointConfig& joint = config.joints[j];
    const double inertia = joint.rotor_inertia_kgm2 * joint.gear_ratio * joint.gear_ratio + 0.05;
    const double friction = 0.5;
    DriveMeasurement& m = measured[j];
    const DriveTarget& t = targets[j];
    for (int s = 0; s < substeps; ++s) {
      double tau = 0.0;
      if (t.enabled) {
        tau = t.kp * (t.position_rad - m.position_rad) +
              t.kd * (t.velocity_rad_s - m.velocity_rad_s) + t.torque_ff_nm;
        tau = std::clamp(tau, -joint.limits.effort_max, joint.limits.effort_max);
      }
      m.torque_nm = tau;
      m.velocity_rad_s += h * (tau - friction * m.velocity_rad_s) / inertia;
      m.position_rad += h * m.velocity_rad_s;
    }
  }
}

}  // namespace

DriveSimulator::DriveSimulator(const CanConfig& config, std::vector<int> bus_fds, DrivePlant* plant)
    : config_(config), fds_(std::move(bus_fds)), plant_(plant) {
  drives_.resize(config_.joints.size());
  targets_.resize(config_.joints.size());
  measured_.resize(config_.joints.size());
  bus_silent_.assign(fds_.size(), false);
  bus_stalled_.assign(fds_.size(), false);
  sync_pending_.assign(fds_.size(), false);
  sensor_state_.wrenches.assign(config_.sensor_layout().force_sensors.size(), WrenchSample{});
  master_heartbeat_ns_.assign(fds_.size(), 0);
  heartbeat_period_s = config_.heartbeat_period_s;
}

DriveSimulator::~DriveSimulator() {
  stop();
  for (int fd : fds_) ::close(fd);
}

void DriveSimulator::set_positions(std::span<const double> q_rad) {
  std::lock_guard lock(mutex_);
  for (std::size_t j = 0; j < measured_.size() && j < q_rad.size(); ++j) {
    measured_[j].position_rad = q_rad[j];
    measured_[j].velocity_rad_s = 0.0;
  }
}

std::vector<DriveMeasurement> DriveSimulator::measurements() const {
  std::lock_guard lock(mutex_);
  return measured_;
}
std::vector<DriveTarget> DriveSimulator::targets() const {
  std::lock_guard lock(mutex_);
  return targets_;
}
DriveState DriveSimulator::drive_state(std::size_t joint) const {
  std::lock_guard lock(mutex_);
  return drives_.at(joint).state;
}

void DriveSimulator::drop_state_frames(std::size_t joint, int cycles) {
  std::lock_guard lock(mutex_);
  drives_.at(joint).drop_cycles = cycles;
}
void DriveSimulator::delay_state_frames(std::size_t joint, int cycles, std::uint64_t delay_ns) {
  std::lock_guard lock(mutex_);
  drives_.at(joint).delay_cycles = cycles;
  drives_.at(joint).delay_ns = delay_ns;
}
void DriveSimulator::set_heartbeat(std::size_t joint, bool producing) {
  std::lock_guard lock(mutex_);
  drives_.at(joint).heartbeat = producing;
}
void DriveSimulator::emergency(std::size_t joint, std::uint16_t error_code) {
  std::lock_guard lock(mutex_);
  fault(joint, error_code, rt::monotonic_ns());
}
void DriveSimulator::bus_off(std::size_t bus) {
  std::lock_guard lock(mutex_);
  can_frame frame = make_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, CAN_ERR_DLC);
  emit(bus, frame);
  bus_silent_.at(bus) = true;
}
void DriveSimulator::bus_restart(std::size_t bus) {
  std::lock_guard lock(mutex_);
  bus_silent_.at(bus) = false;
  emit(bus, make_frame(CAN_ERR_FLAG | CAN_ERR_RESTARTED, CAN_ERR_DLC));
}
void DriveSimulator::stall_bus(std::size_t bus, bool stalled) {
  std::lock_guard lock(mutex_);
  bus_stalled_.at(bus) = stalled;
}
void DriveSimulator::disturb(std::size_t joint, double offset_rad) {
  std::lock_guard lock(mutex_);
  drives_.at(joint).disturbance_rad += offset_rad;
}

void DriveSimulator::emit(std::size_t bus, const can_frame& frame) {
  // The simulated bus never blocks the simulator: a full queue drops the frame, like a bus
  // with a silent receiver would lose it.
  (void)::send(fds_[bus], &frame, sizeof(frame), MSG_DONTWAIT | MSG_NOSIGNAL);
}

void DriveSimulator::fault(std::size_t joint, std::uint16_t code, std::int64_t) {
  Drive& drive = drives_[joint];
  drive.state = DriveState::fault;
  const JointConfig& cfg = config_.joints[joint];
  if (!bus_silent_[cfg.bus]) emit(cfg.bus, encode_emcy(cfg.node, Emergency{code, 0x01}));
}

void DriveSimulator::apply_controlword(Drive& drive, std::uint16_t cw) {
  const bool fault_reset = (cw & cw_fault_reset) != 0;
  const std::uint16_t command = cw & 0x000F;
  switch (drive.state) {
    case DriveState::fault:
      if (fault_reset) drive.state = DriveState::switch_on_disabled;
      return;
    case DriveState::fault_reaction_active:
      drive.state = DriveState::fault;
      return;
    default:
      break;
  }
  if ((command & 0x2) == 0) {  // disable voltage
    drive.state = DriveState::switch_on_disabled;
    return;
  }
  if ((command & 0x4) == 0) {  // quick stop (bits 1 set, 2 clear)
    drive.state = drive.state == DriveState::operation_enabled ? DriveState::quick_stop_active
                                                               : DriveState::switch_on_disabled;
    return;
  }
  switch (command) {
    case cw_shutdown:
      drive.state = DriveState::ready_to_switch_on;
      break;
    case cw_switch_on:
      if (drive.state == DriveState::ready_to_switch_on ||
          drive.state == DriveState::operation_enabled) {
        drive.state = DriveState::switched_on;
      }
      break;
    case cw_enable_operation:
      if (drive.state == DriveState::switched_on || drive.state == DriveState::quick_stop_active ||
          drive.state == DriveState::operation_enabled) {
        drive.state = DriveState::operation_enabled;
      } else if (drive.state == DriveState::ready_to_switch_on) {
        drive.state = DriveState::switched_on;
      }
      break;
    default:
      break;
  }
}

void DriveSimulator::handle(std::size_t bus, const can_frame& frame, std::int64_t now) {
  if ((frame.can_id & CAN_ERR_FLAG) != 0) return;
  const canid_t id = frame.can_id & CAN_SFF_MASK;
  if (id == cob_nmt && frame.can_dlc >= 2) {
    const auto command = static_cast<NmtCommand>(frame.data[0]);
    for (std::size_t j = 0; j < drives_.size(); ++j) {
      const JointConfig& cfg = config_.joints[j];
      if (cfg.bus != bus || (frame.data[1] != 0 && frame.data[1] != cfg.node)) continue;
      if (command == NmtCommand::start) drives_[j].nmt = NmtState::operational;
      if (command == NmtCommand::stop) drives_[j].nmt = NmtState::stopped;
      if (command == NmtCommand::enter_preoperational) drives_[j].nmt = NmtState::preoperational;
    }
    master_heartbeat_ns_[bus] = now;
    return;
  }
  if (id == cob_sync) {
    sync_pending_[bus] = true;
    return;
  }
  if (id == cob_heartbeat + config_.master_node) {
    master_heartbeat_ns_[bus] = now;
    for (std::size_t j = 0; j < drives_.size(); ++j) {
      if (config_.joints[j].bus == bus) drives_[j].consumer_event = false;  // monitoring again
    }
    return;
  }
  const canid_t function = id & 0x780;
  const auto node = static_cast<std::uint8_t>(id & 0x7F);
  if (function != cob_rpdo1 && function != cob_rpdo2) return;
  for (std::size_t j = 0; j < drives_.size(); ++j) {
    const JointConfig& cfg = config_.joints[j];
    if (cfg.bus != bus || cfg.node != node) continue;
    Drive& drive = drives_[j];
    if (drive.nmt != NmtState::operational || frame.can_dlc != 8)
      return;  // PDOs only when operational
    if (function == cob_rpdo1) {
      drive.command.controlword = get_u16(frame.data);
      drive.command.target_position = get_i32(frame.data + 2);
      drive.command.torque_offset = get_i16(frame.data + 6);
    } else {
      drive.command.velocity_offset = get_i32(frame.data);
      drive.command.kp = get_u16(frame.data + 4);
      drive.command.kd = get_u16(frame.data + 6);
    }
    return;
  }
}

void DriveSimulator::on_sync(std::size_t, std::int64_t now) {
  // Every bus that will see a SYNC this cycle has seen it: apply the commands (CSP semantics),
  // step the mechanics once, and answer with the state PDOs.
  const double dt_s = 1.0 / config_.rate_hz;
  for (std::size_t j = 0; j < drives_.size(); ++j) {
    Drive& drive = drives_[j];
    const JointConfig& cfg = config_.joints[j];
    if (drive.nmt == NmtState::operational) apply_controlword(drive, drive.command.controlword);
    DriveTarget& t = targets_[j];
    t.enabled = drive.state == DriveState::operation_enabled;
    if (t.enabled) {
      t.position_rad = cfg.counts_to_position(drive.command.target_position);
      t.velocity_rad_s = cfg.counts_to_velocity(drive.command.velocity_offset);
      t.torque_ff_nm = cfg.permille_to_torque(drive.command.torque_offset);
      t.kp = drive.command.kp * 1.0;
      t.kd = drive.command.kd * 0.01;
    } else {
      t.position_rad = measured_[j].position_rad;
      t.velocity_rad_s = 0.0;
      t.torque_ff_nm = 0.0;
    }
  }
  if (plant_ != nullptr) {
    plant_->step(targets_, dt_s, measured_);
  } else {
    step_independent(config_, targets_, dt_s, measured_);
  }
  for (std::size_t j = 0; j < drives_.size(); ++j) {
    Drive& drive = drives_[j];
    const JointConfig& cfg = config_.joints[j];
    if (drive.disturbance_rad != 0.0) {
      measured_[j].position_rad += drive.disturbance_rad;
      drive.disturbance_rad = 0.0;
    }
    if (drive.nmt != NmtState::operational || !sync_pending_[cfg.bus]) continue;
    const double q = measured_[j].position_rad;
    const double following_error_rad = targets_[j].enabled ? targets_[j].position_rad - q : 0.0;
    drive.following_error = std::abs(following_error_rad) > following_error_window_rad;
    if (drive.following_error && drive.state == DriveState::operation_enabled) {
      fault(j, 0x8611, now);
    }
    StatePdo pdo;
    pdo.statusword =
        static_cast<std::uint16_t>(encode_drive_state(drive.state) | sw_voltage_enabled |
                                   sw_remote | (drive.following_error ? sw_following_error : 0));
    if (drive.state == DriveState::switch_on_disabled) {
      pdo.statusword = static_cast<std::uint16_t>(pdo.statusword & ~sw_voltage_enabled);
    }
    pdo.position = cfg.position_to_counts(q);
    pdo.velocity = cfg.velocity_to_counts(measured_[j].velocity_rad_s);
    pdo.torque = cfg.torque_to_permille(measured_[j].torque_nm);
    pdo.following_error =
        static_cast<std::int32_t>(std::lround(following_error_rad * cfg.counts_per_joint_rad()));
    if (drive.drop_cycles > 0) {
      --drive.drop_cycles;
      continue;
    }
    if (drive.delay_cycles > 0) {
      --drive.delay_cycles;
      delayed_.push_back(Delayed{cfg.bus, now + drive.delay_ns, encode_tpdo1(cfg.node, pdo)});
      delayed_.push_back(Delayed{cfg.bus, now + drive.delay_ns, encode_tpdo2(cfg.node, pdo)});
      continue;
    }
    emit(cfg.bus, encode_tpdo1(cfg.node, pdo));
    emit(cfg.bus, encode_tpdo2(cfg.node, pdo));
  }
  // The sensor nodes: both PDOs on every SYNC, quantised to their scales.
  if (!config_.sensors.empty()) {
    if (plant_ != nullptr) plant_->read_sensors(sensor_state_);
    for (std::size_t i = 0; i < config_.sensors.size(); ++i) {
      const SensorNodeConfig& sensor = config_.sensors[i];
      if (!sync_pending_[sensor.bus]) continue;
      const std::array<double, 3>& first =
          i == 0 ? sensor_state_.imu.angular_velocity_rad_s : sensor_state_.wrenches[i - 1].force_n;
      const std::array<double, 3>& second = i == 0 ? sensor_state_.imu.linear_acceleration_m_s2
                                                   : sensor_state_.wrenches[i - 1].torque_nm;
      const auto counts = [](double value, double scale) {
        return static_cast<std::int16_t>(std::clamp(std::lround(value / scale), -32768L, 32767L));
      };
      can_frame tpdo1{};
      can_frame tpdo2{};
      tpdo1.can_id = cob_tpdo1 + sensor.node;
      tpdo2.can_id = cob_tpdo2 + sensor.node;
      tpdo1.can_dlc = 6;
      tpdo2.can_dlc = 6;
      for (std::size_t k = 0; k < 3; ++k) {
        put_i16(tpdo1.data + 2 * k, counts(first[k], sensor.scale_1));
        put_i16(tpdo2.data + 2 * k, counts(second[k], sensor.scale_2));
      }
      emit(sensor.bus, tpdo1);
      emit(sensor.bus, tpdo2);
    }
  }
  std::fill(sync_pending_.begin(), sync_pending_.end(), false);
  last_sync_ns_.store(now);
  last_sync_cpu_.store(::sched_getcpu());
  syncs_.fetch_add(1);
}

void DriveSimulator::periodic(std::int64_t now) {
  // Late frames whose time has come.
  for (std::size_t i = 0; i < delayed_.size();) {
    if (delayed_[i].release_ns <= now) {
      emit(delayed_[i].bus, delayed_[i].frame);
      delayed_.erase(delayed_.begin() + static_cast<std::ptrdiff_t>(i));
    } else {
      ++i;
    }
  }
  const auto period_ns = static_cast<std::int64_t>(heartbeat_period_s * 1e9);
  const auto master_timeout_ns = static_cast<std::int64_t>(master_heartbeat_timeout_s * 1e9);
  for (std::size_t j = 0; j < drives_.size(); ++j) {
    Drive& drive = drives_[j];
    const JointConfig& cfg = config_.joints[j];
    const std::int64_t master_ns = master_heartbeat_ns_[cfg.bus];
    // Heartbeat consumer (0x1016) in the drive: losing the master's heartbeat is a
    // communication fault (error behaviour 0x1029: fault, torque off). A drive on a bus in
    // bus-off hears nothing and faults this way too. After the event the consumer waits for the
    // next heartbeat before it monitors again (CiA 301).
    const bool expired = master_ns != 0 && now > master_ns + master_timeout_ns;
    if (expired && !drive.consumer_event && drive.nmt == NmtState::operational &&
        drive.state == DriveState::operation_enabled) {
      fault(j, 0x8130, now);
    }
    if (expired) drive.consumer_event = true;
    if (bus_silent_[cfg.bus]) continue;
    if (drive.heartbeat && now >= drive.next_heartbeat_ns) {
      emit(cfg.bus, encode_heartbeat(cfg.node, drive.nmt));
      drive.next_heartbeat_ns = now + period_ns;
    }
  }
}

int DriveSimulator::process() {
  std::lock_guard lock(mutex_);
  int handled = 0;
  can_frame frame{};
  const std::int64_t now = rt::monotonic_ns();
  for (std::size_t b = 0; b < fds_.size(); ++b) {
    if (bus_stalled_[b]) continue;
    for (;;) {
      const ssize_t got = ::recv(fds_[b], &frame, sizeof(frame), MSG_DONTWAIT);
      if (got != static_cast<ssize_t>(sizeof(frame))) break;
      ++handled;
      if (bus_silent_[b]) continue;  // bus-off: nothing gets through
      handle(b, frame, now);
    }
  }
  // Step once every live bus has its SYNC (the master sends all RPDOs, then the SYNCs).
  bool any = false;
  bool all = true;
  for (std::size_t b = 0; b < fds_.size(); ++b) {
    if (bus_silent_[b] || bus_stalled_[b]) continue;
    any = any || sync_pending_[b];
    all = all && sync_pending_[b];
  }
  if (any && all) on_sync(0, now);
  periodic(now);
  return handled;
}

std::string DriveSimulator::start(int rt_priority, int cpu) {
  if (running_.exchange(true)) return {};
  std::promise<std::string> pinned;
  std::future<std::string> pin_error = pinned.get_future();
  thread_ = std::thread([this, rt_priority, cpu, &pinned] {
    thread_id_.store(static_cast<int>(::gettid()));
    pinned.set_value(rt::pin_thread_to_cpu(cpu));
    if (rt_priority > 0) {
      sched_param param{};
      param.sched_priority = rt_priority;
      (void)::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param);
    }
    std::vector<pollfd> polls(fds_.size());
    while (running_.load()) {
      {
        // A stalled bus is not polled: its pending frames would wake the thread at once.
        std::lock_guard lock(mutex_);
        for (std::size_t b = 0; b < fds_.size(); ++b) {
          polls[b] = pollfd{bus_stalled_[b] ? -1 : fds_[b], POLLIN, 0};
        }
      }
      (void)::poll(polls.data(), polls.size(), 1);
      process();
    }
  });
  return pin_error.get();
}

void DriveSimulator::stop() {
  if (!running_.exchange(false)) return;
  if (thread_.joinable()) thread_.join();
}

}  // namespace mcpc::hardware::can
