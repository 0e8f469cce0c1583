#include "mcpc/bridge/loopback_backend.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/handoff.hpp"
#include "mcpc/rt/latency_histogram.hpp"
#include "mcpc/rt/thread.hpp"

namespace mcpc::bridge {

using hardware::Result;

LoopbackBackend::LoopbackBackend(LoopbackOptions options) : options_(options) {}

void LoopbackBackend::configure() {
  if (options_.joint_count == 0) throw std::runtime_error("loopback backend: joints must be > 0");
  if (!(options_.period_s > 0.0))
    throw std::runtime_error("loopback backend: period_s must be > 0");
  const hardware::JointLimits& l = options_.limits;
  if (!(l.position_min < l.position_max) || !(l.velocity_max > 0.0) || !(l.effort_max > 0.0)) {
    throw std::runtime_error("loopback backend: limits must be ordered and positive");
  }
  names_.clear();
  for (std::size_t j = 0; j < options_.joint_count; ++j) {
    char name[32];
    std::snprintf(name, sizeof name, "joint_%02zu", j);
    names_.emplace_back(name);
  }
  limits_.assign(options_.joint_count, l);
  const double mid = 0.5 * (l.position_min + l.position_max);
  state_.position_rad.assign(options_.joint_count, mid);
  state_.velocity_rad_s.assign(options_.joint_count, 0.0);
  state_.torque_nm.assign(options_.joint_count, 0.0);
  configured_ = true;
}

Result LoopbackBackend::power(bool on) {
  if (!configured_) return Result::wrong_state;
  powered_.store(on, std::memory_order_relaxed);
  if (!on) servo_on_.store(false, std::memory_order_relaxed);
  return Result::ok;
}

Result LoopbackBackend::servo(bool on) {
  if (!powered_.load(std::memory_order_relaxed)) return Result::wrong_state;
  if (on && alarms() != hardware::alarm_none) return Result::alarm;
  servo_on_.store(on, std::memory_order_relaxed);
  if (on) next_deadline_ns_ = 0;
  return Result::ok;
}

Result LoopbackBackend::read(hardware::JointState& state) {
  if (!configured_) return Result::wrong_state;
  state.position_rad = state_.position_rad;
  state.velocity_rad_s = state_.velocity_rad_s;
  state.torque_nm = state_.torque_nm;
  state.stamp_ns = rt::monotonic_ns();
  return Result::ok;
}

Result LoopbackBackend::write(const hardware::JointCommand& command,
                              const std::vector<hardware::PdGains>& /*gains*/) {
  if (!servo_on_.load(std::memory_order_relaxed)) return Result::wrong_state;
  if (alarms() != hardware::alarm_none) return Result::alarm;
  const std::size_t n = options_.joint_count;
  if (command.position_rad.size() != n || command.velocity_rad_s.size() != n ||
      command.torque_ff_nm.size() != n) {
    invalid_writes_.fetch_add(1, std::memory_order_relaxed);
    return Result::invalid_command;
  }
  bool valid = std::isfinite(command.gain_scale);
  for (std::size_t j = 0; j < n; ++j) {
    const double q = command.position_rad[j];
    valid = valid && std::isfinite(q) && std::isfinite(command.velocity_rad_s[j]) &&
            std::isfinite(command.torque_ff_nm[j]) && q >= limits_[j].position_min &&
            q <= limits_[j].position_max;
  }
  if (!valid) {
    invalid_writes_.fetch_add(1, std::memory_order_relaxed);
    return Result::invalid_command;
  }
  state_.position_rad = command.position_rad;
  state_.velocity_rad_s = command.velocity_rad_s;
  state_.torque_nm = command.torque_ff_nm;
  writes_.fetch_add(1, std::memory_order_relaxed);
  return Result::ok;
}

Result LoopbackBackend::controlled_stop() {
  std::fill(state_.velocity_rad_s.begin(), state_.velocity_rad_s.end(), 0.0);
  std::fill(state_.torque_nm.begin(), state_.torque_nm.end(), 0.0);
  servo_on_.store(false, std::memory_order_relaxed);
  alarms_.fetch_or(hardware::alarm_controlled_stop, std::memory_order_relaxed);
  stops_.fetch_add(1, std::memory_order_relaxed);
  return Result::ok;
}

Result LoopbackBackend::wait_for_period() {
  const auto period_ns = static_cast<std::int64_t>(options_.period_s * 1e9);
  const std::int64_t now = rt::monotonic_ns();
  if (next_deadline_ns_ == 0) next_deadline_ns_ = now;
  next_deadline_ns_ += period_ns;
  if (now > next_deadline_ns_) {
    // Woke (or was called) after the deadline: skip the missed periods, say so.
    next_deadline_ns_ = now + period_ns;
    return Result::deadline_missed;
  }
  rt::sleep_until_ns(next_deadline_ns_);
  return Result::ok;
}

}  // namespace mcpc::bridge
