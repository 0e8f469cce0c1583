#include "mcpc/hardware/hardware_interface.hpp"
#include "mcpc/rt/clock.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <stdexcept>

namespace mcpc::hardware {

std::string_view to_string(LifecycleState state) {
  switch (state) {
    case LifecycleState::unconfigured:
      return "unconfigured";
    case LifecycleState::inactive:
      return "inactive";
    case LifecycleState::active:
      return "active";
    case LifecycleState::error:
      return "error";
    case LifecycleState::finalized:
      return "finalized";
  }
  return "unknown";
}

void TimingStats::add(std::int64_t duration_ns) {
  ++count;
  last_ns = duration_ns;
  max_ns = std::max(max_ns, duration_ns);
  mean_ns += (static_cast<double>(duration_ns) - mean_ns) / static_cast<double>(count);
}

HardwareInterface::HardwareInterface(std::unique_ptr<HardwareBackend> backend, SafetyConfig safety)
    : backend_(std::move(backend)), safety_(safety) {
  if (!backend_) throw std::invalid_argument("HardwareInterface: null backend");
  if (!(safety_.servo_on_ramp_s >= 0.0) || !(safety_.tracking_error_max_rad > 0.0) ||
      !(safety_.velocity_margin > 0.0) || safety_.stale_state_periods < 1 ||
      !(safety_.tracking_check_from_ramp >= 0.0 && safety_.tracking_check_from_ramp <= 1.0)) {
    throw std::invalid_argument(
        "HardwareInterface: safety settings need servo_on_ramp_s >= 0, tracking_error_max_rad > "
        "0, velocity_margin > 0, stale_state_periods >= 1");
  }
}

HardwareInterface::~HardwareInterface() {
  if (state_ != LifecycleState::unconfigured && state_ != LifecycleState::finalized) {
    (void)shutdown();
  }
}

void HardwareInterface::configure() {
  if (state_ != LifecycleState::unconfigured) {
    throw std::runtime_error("HardwareInterface::configure: already configured");
  }
  backend_->configure();
  joint_count_ = backend_->joint_names().size();
  if (backend_->limits().size() != joint_count_) {
    throw std::runtime_error("HardwareInterface::configure: backend '" +
                             std::string(backend_->name()) + "' has " +
                             std::to_string(backend_->limits().size()) + " limits for " +
                             std::to_string(joint_count_) + " joints");
  }
  if (!(backend_->period_s() > 0.0)) {
    throw std::runtime_error("HardwareInterface::configure: backend period must be positive");
  }
  if (gains_.size() != joint_count_) gains_.assign(joint_count_, PdGains{});
  scaled_gains_.assign(joint_count_, PdGains{});
  command_ = make_command();
  command_.gain_scale = 0.0;
  measured_rad_.assign(joint_count_, 0.0);
  if (backend_->power(true) != Result::ok) {
    throw std::runtime_error("HardwareInterface::configure: backend '" +
                             std::string(backend_->name()) + "' refused power on");
  }
  state_ = LifecycleState::inactive;
}

void HardwareInterface::set_gains(const std::vector<PdGains>& gains) {
  if (joint_count_ != 0 && gains.size() != joint_count_) {
    throw std::invalid_argument("HardwareInterface::set_gains: " + std::to_string(gains.size()) +
                                " gains for " + std::to_string(joint_count_) + " joints");
  }
  gains_ = gains;
}

JointState HardwareInterface::make_state() const {
  JointState state;
  state.position_rad.assign(joint_count_, 0.0);
  state.velocity_rad_s.assign(joint_count_, 0.0);
  state.torque_nm.assign(joint_count_, 0.0);
  return state;
}

JointCommand HardwareInterface::make_command() const {
  JointCommand command;
  command.position_rad.assign(joint_count_, 0.0);
  command.velocity_rad_s.assign(joint_count_, 0.0);
  command.torque_ff_nm.assign(joint_count_, 0.0);
  return command;
}

SensorState HardwareInterface::make_sensor_state() const {
  SensorState state;
  if (const SensorLayout* layout = backend_->sensors()) {
    state.wrenches.assign(layout->force_sensors.size(), WrenchSample{});
  }
  return state;
}

Result HardwareInterface::read_sensors(SensorState& state) {
  if (state_ == LifecycleState::unconfigured || state_ == LifecycleState::finalized) {
    return Result::wrong_state;
  }
  const SensorLayout* layout = backend_->sensors();
  if (layout == nullptr) return Result::wrong_state;
  if (state.wrenches.size() != layout->force_sensors.size()) return Result::invalid_command;
  const std::int64_t begin = rt::monotonic_ns();
  const Result result = backend_->read_sensors(state);
  stats_.sensors.add(rt::monotonic_ns() - begin);
  return result;
}

Result HardwareInterface::activate() {
  if (state_ != LifecycleState::inactive) return Result::wrong_state;
  if (alarms_ != alarm_none) return Result::alarm;
  if (!have_measurement_) return Result::stale_state;  // read() first: the hold needs q
  // hrpsys practice: command = measured angle, zero velocity and feed-forward, gains from zero.
  std::copy(measured_rad_.begin(), measured_rad_.end(), command_.position_rad.begin());
  std::fill(command_.velocity_rad_s.begin(), command_.velocity_rad_s.end(), 0.0);
  std::fill(command_.torque_ff_nm.begin(), command_.torque_ff_nm.end(), 0.0);
  command_.gain_scale = 1.0;
  ramp_ = safety_.servo_on_ramp_s > 0.0 ? 0.0 : 1.0;
  for (std::size_t j = 0; j < joint_count_; ++j) {
    scaled_gains_[j] = PdGains{gains_[j].kp * ramp_, gains_[j].kd * ramp_};
  }
  const Result servo = backend_->servo(true);
  if (servo != Result::ok) return servo;
  ramp_periods_ = 0;
  state_ = LifecycleState::active;
  return backend_->write(command_, scaled_gains_);
}

Result HardwareInterface::deactivate() {
  if (state_ != LifecycleState::active) return Result::wrong_state;
  const Result stop = backend_->controlled_stop();
  ramp_ = 0.0;
  state_ = LifecycleState::inactive;
  return stop;
}

Result HardwareInterface::shutdown() {
  if (state_ == LifecycleState::finalized) return Result::ok;
  if (state_ == LifecycleState::unconfigured) {
    state_ = LifecycleState::finalized;
    return Result::ok;
  }
  Result result = Result::ok;
  if (state_ == LifecycleState::active) result = backend_->controlled_stop();
  const Result servo = backend_->servo(false);
  const Result power = backend_->power(false);
  state_ = LifecycleState::finalized;
  if (result == Result::ok) result = servo;
  if (result == Result::ok) result = power;
  return result;
}

Result HardwareInterface::clear_alarms() {
  if (state_ == LifecycleState::unconfigured || state_ == LifecycleState::finalized) {
    return Result::wrong_state;
  }
  backend_->clear_alarms();
  alarms_ = alarm_none;
  first_bad_joint_ = -1;
  stale_periods_ = 0;
  if (backend_->alarms() != alarm_none) {
    // The cause is still present (e.g. the bus is still off): stay in error.
    alarms_ = backend_->alarms();
    state_ = LifecycleState::error;
    return Result::alarm;
  }
  if (state_ == LifecycleState::error) state_ = LifecycleState::inactive;
  return Result::ok;
}

void HardwareInterface::request_stop() {
  raise(alarm_controlled_stop, -1);
}

void HardwareInterface::raise(std::uint32_t bits, int joint) {
  const bool first = alarms_ == alarm_none;
  alarms_ |= bits;
  if (first) first_bad_joint_ = joint;
  if (state_ == LifecycleState::active) {
    (void)backend_->controlled_stop();
    ++stats_.controlled_stops;
    ramp_ = 0.0;
  }
  if (state_ == LifecycleState::active || state_ == LifecycleState::inactive) {
    state_ = LifecycleState::error;
  }
}

Result HardwareInterface::read(JointState& state) {
  if (state_ == LifecycleState::unconfigured || state_ == LifecycleState::finalized) {
    return Result::wrong_state;
  }
  if (state.position_rad.size() != joint_count_ || state.velocity_rad_s.size() != joint_count_ ||
      state.torque_nm.size() != joint_count_) {
    return Result::invalid_command;
  }
  const std::int64_t begin = rt::monotonic_ns();
  Result result = backend_->read(state);
  stats_.read.add(rt::monotonic_ns() - begin);

  // Stale state: the backend says so, or the stamps stop advancing.
  if (result == Result::ok) {
    if (have_measurement_ && state.stamp_ns <= last_stamp_ns_) {
      if (++stale_periods_ >= safety_.stale_state_periods) result = Result::stale_state;
    } else {
      stale_periods_ = 0;
      last_stamp_ns_ = state.stamp_ns;
    }
  }
  if (result == Result::ok || result == Result::stale_state) {
    bool finite = true;
    for (std::size_t j = 0; j < joint_count_; ++j)
      finite = finite && std::isfinite(state.position_rad[j]);
    if (finite && result == Result::ok && state.stamp_ns != 0) {
      std::copy(state.position_rad.begin(), state.position_rad.end(), measured_rad_.begin());
      have_measurement_ = true;
    }
  }

  const std::uint32_t backend_alarms = backend_->alarms();
  if (backend_alarms != alarm_none && (backend_alarms & ~alarms_) != 0) {
    raise(backend_alarms, -1);
  }
  if (result == Result::stale_state && state_ == LifecycleState::active) {
    raise(alarm_stale_state, -1);
  } else if ((result == Result::drive_fault || result == Result::bus_error) &&
             (alarms_ & backend_alarms) == alarm_none) {
    raise(result == Result::drive_fault ? alarm_drive_fault : alarm_bus_error, -1);
  }

  if (state_ == LifecycleState::active && result == Result::ok &&
      ramp_ >= safety_.tracking_check_from_ramp) {
    for (std::size_t j = 0; j < joint_count_; ++j) {
      const double error = std::abs(state.position_rad[j] - command_.position_rad[j]);
      if (!(error <= safety_.tracking_error_max_rad)) {
        raise(alarm_tracking_error, static_cast<int>(j));
        break;
      }
    }
  }
  if (result != Result::ok) return result;
  return alarms_ != alarm_none ? Result::alarm : Result::ok;
}

bool HardwareInterface::check_command(const JointCommand& command) {
  const auto& limits = backend_->limits();
  const double period = backend_->period_s();
  for (std::size_t j = 0; j < joint_count_; ++j) {
    const double q = command.position_rad[j];
    const double v = command.velocity_rad_s[j];
    const double tau = command.torque_ff_nm[j];  // clamped to the effort limit in write()
    const int joint = static_cast<int>(j);
    if (!std::isfinite(q) || !std::isfinite(v) || !std::isfinite(tau)) {
      raise(alarm_position_limit, joint);
      return false;
    }
    if (q < limits[j].position_min || q > limits[j].position_max) {
      raise(alarm_position_limit, joint);
      return false;
    }
    const double v_max = limits[j].velocity_max * safety_.velocity_margin;
    const double step_rate = std::abs(q - command_.position_rad[j]) / period;
    if (std::abs(v) > v_max || step_rate > v_max) {
      raise(alarm_velocity_limit, joint);
      return false;
    }
  }
  return true;
}

Result HardwareInterface::write(const JointCommand& command) {
  if (state_ == LifecycleState::error) {
    ++stats_.refused_commands;
    return Result::alarm;
  }
  if (state_ != LifecycleState::active) {
    ++stats_.refused_commands;
    return Result::wrong_state;
  }
  if (command.position_rad.size() != joint_count_ ||
      command.velocity_rad_s.size() != joint_count_ ||
      command.torque_ff_nm.size() != joint_count_ || !(command.gain_scale >= 0.0) ||
      !(command.gain_scale <= 1.0)) {
    ++stats_.refused_commands;
    return Result::invalid_command;
  }
  if (!check_command(command)) {
    ++stats_.refused_commands;
    return Result::invalid_command;
  }
  const std::int64_t begin = rt::monotonic_ns();
  const double scale = ramp_ * command.gain_scale;
  for (std::size_t j = 0; j < joint_count_; ++j) {
    command_.position_rad[j] = command.position_rad[j];
    command_.velocity_rad_s[j] = command.velocity_rad_s[j];
    // Feed-forward beyond the joint's effort limit is clamped, not refused: it cannot move the
    // joint outside its limits, and the drive clamps it as well.
    const double effort = backend_->limits()[j].effort_max;
    command_.torque_ff_nm[j] = effort > 0.0 ? std::clamp(command.torque_ff_nm[j], -effort, effort)
                                            : command.torque_ff_nm[j];
    scaled_gains_[j] = PdGains{gains_[j].kp * scale, gains_[j].kd * scale};
  }
  command_.gain_scale = scale;
  const Result result = backend_->write(command_, scaled_gains_);
  stats_.write.add(rt::monotonic_ns() - begin);
  if (result != Result::ok) {
    if (result == Result::bus_error) raise(alarm_bus_error, -1);
    if (result == Result::drive_fault) raise(alarm_drive_fault, -1);
  }
  return result;
}

Result HardwareInterface::wait_for_period() {
  if (state_ == LifecycleState::unconfigured || state_ == LifecycleState::finalized) {
    return Result::wrong_state;
  }
  const Result result = backend_->wait_for_period();
  // The ramp counts servo periods, not wall time, so a simulated robot running faster than real
  // time ramps over the same simulated time. Without a caller command in a period, the hold
  // command goes out with the grown gains.
  if (state_ == LifecycleState::active && ramp_ < 1.0) {
    ++ramp_periods_;
    const double elapsed_s = static_cast<double>(ramp_periods_) * backend_->period_s();
    ramp_ = std::min(1.0, elapsed_s / safety_.servo_on_ramp_s);
  }
  const std::int64_t woke = backend_->last_wake_ns();
  const std::int64_t wake = woke != 0 ? woke : rt::monotonic_ns();
  const std::int64_t deadline = backend_->last_deadline_ns();
  if (deadline != 0 && wake >= deadline) stats_.wake_latency.add(wake - deadline);
  if (result == Result::deadline_missed) ++stats_.missed_deadlines;
  return result;
}

}  // namespace mcpc::hardware
