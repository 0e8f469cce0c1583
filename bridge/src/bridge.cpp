#include "mcpc/bridge/bridge.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "mcpc/bridge/reference_validator.hpp"
#include "mcpc/dds/endpoint.hpp"
#include "mcpc/dds/log.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/handoff.hpp"
#include "mcpc/rt/latency_histogram.hpp"
#include "mcpc/rt/thread.hpp"

namespace mcpc::bridge {

using hardware::Result;

namespace {

// What the servo loop wants logged; the status thread turns it into text.
struct ServoEvent {
  enum class Kind : std::uint8_t {
    started,
    streaming,
    hold,
    stop,
    resume,
    resume_refused,
    hardware_error,
    motion_start,
    push,
    fell,
    finished,
  };
  Kind kind = Kind::started;
  std::int64_t time_ns = 0;
  std::uint64_t seq = 0;
  double value = 0.0;          // seconds since the last reference, or the position error
  std::uint64_t received = 0;  // valid references taken from DDS so far
  Result result = Result::ok;
  const char* call = "";
};

std::string describe(const ServoEvent& event) {
  std::ostringstream text;
  switch (event.kind) {
    case ServoEvent::Kind::started:
      text << "servo loop started, holding the measured position until a reference arrives";
      break;
    case ServoEvent::Kind::streaming:
      text << "streaming: first reference seq " << event.seq;
      break;
    case ServoEvent::Kind::hold:
      text << "watchdog: no reference for " << event.value * 1e3
           << " ms, holding last position (seq " << event.seq
           << ") with zero feed-forward; references received " << event.received;
      break;
    case ServoEvent::Kind::stop:
      text << "watchdog: no reference for " << event.value
           << " s, controlled stop requested; references received " << event.received;
      break;
    case ServoEvent::Kind::resume:
      text << "resumed streaming on fresh reference seq " << event.seq;
      break;
    case ServoEvent::Kind::resume_refused:
      text << "reference seq " << event.seq << " is " << event.value
           << " rad from the measured position: not starting or resuming from it";
      break;
    case ServoEvent::Kind::hardware_error:
      text << "hardware " << event.call << " returned " << hardware::to_string(event.result);
      break;
    case ServoEvent::Kind::motion_start:
      text << "motion time T = 0: first reference of plan " << event.seq
           << " after servo-on and the crane";
      break;
    case ServoEvent::Kind::push:
      if (event.result == Result::ok) {
        text << "push: " << event.value << " N along " << event.call << " on the base";
      } else {
        text << "push of " << event.value
             << " N refused by the backend: " << hardware::to_string(event.result);
      }
      break;
    case ServoEvent::Kind::fell:
      text << "the robot fell at motion time " << event.value << " s: " << event.call;
      break;
    case ServoEvent::Kind::finished:
      text << "servo loop finished, controlled stop";
      break;
  }
  return text.str();
}

}  // namespace

BaseSource parse_base_source(const std::string& text) {
  if (text == "estimate") return BaseSource::estimate;
  if (text == "truth") return BaseSource::truth;
  throw std::invalid_argument("base source '" + text + "' is neither estimate nor truth");
}

Push parse_push(const std::string& text) {
  const auto fail = [&text](const std::string& why) {
    throw std::invalid_argument("--push '" + text + "': " + why +
                                " (expected N@T[:+x|-x|+y|-y], e.g. 60@2.5:+y)");
  };
  const std::size_t at = text.find('@');
  if (at == std::string::npos) fail("no '@'");
  const std::size_t colon = text.find(':', at);
  const std::string force = text.substr(0, at);
  const std::string time =
      text.substr(at + 1, colon == std::string::npos ? std::string::npos : colon - at - 1);
  Push push;
  const auto number = [&fail](const std::string& field, const char* what) {
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(field, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != field.size() || !std::isfinite(value)) {
      fail(std::string(what) + " '" + field + "' is not a number");
    }
    return value;
  };
  push.force_n = number(force, "force");
  push.at_s = number(time, "time");
  if (!(push.force_n > 0.0)) fail("the force must be > 0 N");
  if (!(push.at_s >= 0.0)) fail("the time must be >= 0 s");
  if (colon != std::string::npos) {
    const std::string direction = text.substr(colon + 1);
    if (direction == "+x") {
      push.direction = {1.0, 0.0};
    } else if (direction == "-x") {
      push.direction = {-1.0, 0.0};
    } else if (direction == "+y") {
      push.direction = {0.0, 1.0};
    } else if (direction == "-y") {
      push.direction = {0.0, -1.0};
    } else {
      fail("direction '" + direction + "' is not one of +x, -x, +y, -y");
    }
  }
  return push;
}

struct Bridge::Impl {
  Impl(hardware::HardwareInterface& robot, BridgeConfig settings)
      : hardware(robot),
        config(std::move(settings)),
        joint_count(hardware.joint_names().size()),
        period_ns(static_cast<std::int64_t>(hardware.period_s() * 1e9)),
        validator(hardware.limits()),
        participant(config.domain_id),
        states(participant, dds::topics::joint_states(config.topic_suffix), config.reliability,
               state_prototype()),
        status_out(participant, dds::topics::bridge_status(config.topic_suffix), config.reliability,
                   dds::BridgeStatusMessage{}),
        has_truth(hardware.base_truth(truth_sample)),
        estimator(make_estimator()),
        has_base_state(estimator != nullptr || has_truth),
        base_out(participant, dds::topics::base_state(config.topic_suffix), config.reliability,
                 base_prototype(estimator != nullptr ? estimator->estimate() : truth_sample)),
        truth_out(participant, dds::topics::base_truth(config.topic_suffix), config.reliability,
                  base_prototype(truth_sample)),
        references(
            participant, dds::topics::joint_reference(config.topic_suffix), config.reliability,
            reference_prototype(),
            [this](const dds::JointReference& reference, const dds::SampleMeta& meta) {
              return intake(reference, meta);
            },
            config.receive) {
    if (joint_count == 0) throw std::runtime_error("bridge: the backend has no joints");
    if (hardware.limits().size() != joint_count) {
      throw std::runtime_error("bridge: the backend has " + std::to_string(joint_count) +
                               " joints but " + std::to_string(hardware.limits().size()) +
                               " limits");
    }
    if (period_ns <= 0) throw std::runtime_error("bridge: the backend's period must be > 0");
    if (config.hold_after_missed_periods < 1) {
      throw std::runtime_error("bridge: watchdog.hold_after_missed_periods must be >= 1");
    }
    if (!(config.stop_after_s > 0.0))
      throw std::runtime_error("bridge: watchdog.stop_after_s must be > 0");
    measured.position_rad.assign(joint_count, 0.0);
    measured.velocity_rad_s.assign(joint_count, 0.0);
    measured.torque_nm.assign(joint_count, 0.0);
    command.position_rad.assign(joint_count, 0.0);
    command.velocity_rad_s.assign(joint_count, 0.0);
    command.torque_ff_nm.assign(joint_count, 0.0);
    hold_position.assign(joint_count, 0.0);
    current = reference_prototype();
    incoming = reference_prototype();
    state_message = state_prototype();
    base_message = base_prototype(estimator != nullptr ? estimator->estimate() : truth_sample);
    truth_message = base_prototype(truth_sample);
    if (estimator != nullptr) sensor_state = hardware.make_sensor_state();
    if (estimator != nullptr) {
      dds::log_line("base_state: the estimate from the encoders, IMU and " +
                    std::to_string(sensor_state.wrenches.size()) + " force sensors" +
                    (has_truth ? "; the ground truth on base_truth" : ""));
    } else if (has_truth) {
      dds::log_line(config.base_source == BaseSource::truth
                        ? "base_state: the backend's ground truth (base source: truth)"
                        : "base_state: the backend's ground truth (no sensors or no robot "
                          "description for an estimate)");
    }
    if (config.realtime_priority > 0) {
      const int p = config.realtime_priority;
      const bool ok = references.set_thread_priority(std::max(1, p - 1)) &&
                      states.set_thread_priority(std::max(1, p - 2)) &&
                      status_out.set_thread_priority(std::max(1, p - 2));
      if (!ok)
        dds::log_line("SCHED_FIFO refused for the DDS threads; they keep the default scheduler");
    }
    status_thread = std::thread([this] { run_status(); });
  }

  ~Impl() {
    status_stopping.store(true, std::memory_order_release);
    status_wake.notify();
    status_thread.join();
  }

  dds::JointReference reference_prototype() const {
    dds::JointReference reference;
    reference.resize_joints(joint_count);
    return reference;
  }

  // The estimator, when the base state is to be estimated and can be: sensors and a robot.
  std::unique_ptr<hardware::BaseEstimator> make_estimator() {
    if (config.base_source != BaseSource::estimate || config.robot_yaml.empty() ||
        hardware.sensors() == nullptr) {
      return nullptr;
    }
    estimator_robot = std::make_unique<model::Robot>(model::load_robot(config.robot_yaml));
    return std::make_unique<hardware::BaseEstimator>(*estimator_robot, hardware.joint_names(),
                                                     *hardware.sensors(), config.estimator);
  }

  // A base state message shaped like `sample` (no contacts when it has none).
  static dds::BaseStateMessage base_prototype(const hardware::BaseSample& sample) {
    dds::BaseStateMessage message;
    message.frame_id = "world";
    for (const auto& contact : sample.contacts) {
      dds::ContactWrench wrench;
      wrench.frame_id = contact.name;
      message.contacts.push_back(wrench);
    }
    return message;
  }

  dds::JointStateMessage state_prototype() const {
    dds::JointStateMessage state;
    state.resize_joints(joint_count);
    state.name = hardware.joint_names();
    state.frame_id = config.frame_id;
    return state;
  }

  // ---- receive thread ------------------------------------------------------------------------

  // Sequence tracking per controller (its writer) and validation; false keeps the reference
  // from the servo loop.
  bool intake(const dds::JointReference& reference, const dds::SampleMeta& meta) {
    received.fetch_add(1, std::memory_order_relaxed);
    if (meta.publication_handle != last_writer) {
      dds::log_line("reference stream from a new controller (writer " +
                    std::to_string(meta.publication_handle) + "), first seq " +
                    std::to_string(reference.seq) + ", plan " + std::to_string(reference.plan_id));
      last_writer = meta.publication_handle;
      have_seq = false;
    }
    if (have_seq && reference.seq <= last_seq) {
      return reject(Rejection{RejectReason::stale, 0, static_cast<double>(reference.seq)},
                    reference);
    }
    if (have_seq && reference.seq > last_seq + 1) {
      const std::uint64_t missing = reference.seq - last_seq - 1;
      const std::uint64_t total = gaps.fetch_add(missing, std::memory_order_relaxed) + missing;
      if (++gap_logs <= 10 || gap_logs % 1000 == 0) {
        dds::log_line("sequence gap: " + std::to_string(missing) + " reference(s) before seq " +
                      std::to_string(reference.seq) + " never arrived [" + std::to_string(total) +
                      " so far]");
      }
    }
    last_seq = reference.seq;
    have_seq = true;
    if (const auto rejection = validator.check(reference)) return reject(*rejection, reference);
    accepted_ns.store(rt::monotonic_ns(), std::memory_order_release);
    return true;
  }

  bool reject(const Rejection& rejection, const dds::JointReference& reference) {
    const auto index = static_cast<std::size_t>(rejection.reason);
    const std::uint64_t count = rejected[index].fetch_add(1, std::memory_order_relaxed) + 1;
    // Every rejection is counted; the first ten of each reason and then every thousandth are
    // logged.
    if (count <= 10 || count % 1000 == 0) {
      dds::log_line(describe(rejection, reference) + " [" + std::to_string(count) + " " +
                    std::string(to_string(rejection.reason)) + " so far]");
    }
    return false;
  }

  // ---- servo thread --------------------------------------------------------------------------

  void event(ServoEvent::Kind kind, std::uint64_t seq = 0, double value = 0.0,
             Result result = Result::ok, const char* call = "") noexcept {
    ServoEvent e;
    e.kind = kind;
    e.time_ns = rt::monotonic_ns();
    e.seq = seq;
    e.value = value;
    e.result = result;
    e.call = call;
    e.received = received.load(std::memory_order_relaxed);
    events.push(e);
    status_wake.notify();
  }

  void hardware_result(Result result, const char* call) noexcept {
    // The last result of each hardware call, so that an error is logged when it starts or
    // changes, not at every period (nor again after another call succeeded in between).
    Result* last = nullptr;
    for (auto& [name, previous] : last_results) {
      if (name == nullptr) name = call;
      if (std::strcmp(name, call) == 0) {
        last = &previous;
        break;
      }
    }
    if (result != Result::ok) hardware_errors.fetch_add(1, std::memory_order_relaxed);
    if (result != Result::ok && (last == nullptr || result != *last)) {
      event(ServoEvent::Kind::hardware_error, 0, 0.0, result, call);
    }
    if (last != nullptr) *last = result;
  }

  void set_mode(dds::BridgeMode next) noexcept { mode.store(next, std::memory_order_relaxed); }
  dds::BridgeMode get_mode() const noexcept { return mode.load(std::memory_order_relaxed); }

  void on_fresh_reference(std::int64_t now_ns) noexcept {
    const dds::BridgeMode before = get_mode();
    // Starting or restarting: the reference must be close to where the robot is.
    if (before == dds::BridgeMode::stopped || before == dds::BridgeMode::waiting) {
      double error = 0.0;
      for (std::size_t j = 0; j < joint_count; ++j) {
        error = std::max(error, std::abs(incoming.position_rad[j] - measured.position_rad[j]));
      }
      if (error > config.resume_max_position_error_rad) {
        ++ticks_since_fresh;
        if (!resume_refused_reported) event(ServoEvent::Kind::resume_refused, incoming.seq, error);
        resume_refused_reported = true;
        return;
      }
    }
    if (before == dds::BridgeMode::stopped) {
      static_cast<void>(hardware.clear_alarms());
      const Result result = servo_on();
      hardware_result(result, "servo(on)");
      if (result != Result::ok) {
        ++ticks_since_fresh;
        return;
      }
    }
    resume_refused_reported = false;
    current = incoming;  // same shape: no allocation
    ticks_since_fresh = 0;
    last_fresh_ns = now_ns;
    fresh_this_tick = true;
    plan_id.store(current.plan_id, std::memory_order_relaxed);
    last_applied_seq.store(current.seq, std::memory_order_relaxed);
    if (before == dds::BridgeMode::streaming) return;
    if (before == dds::BridgeMode::waiting) {
      event(ServoEvent::Kind::streaming, current.seq);
    } else {
      resumes.fetch_add(1, std::memory_order_relaxed);
      event(ServoEvent::Kind::resume, current.seq);
    }
    set_mode(dds::BridgeMode::streaming);
  }

  void watchdog(std::int64_t now_ns) noexcept {
    const double age_s = static_cast<double>(now_ns - last_fresh_ns) * 1e-9;
    if (get_mode() == dds::BridgeMode::streaming &&
        ticks_since_fresh >= static_cast<std::uint64_t>(config.hold_after_missed_periods)) {
      std::copy(current.position_rad.begin(), current.position_rad.end(), hold_position.begin());
      hold_gain_scale = current.gain_scale;
      set_mode(dds::BridgeMode::holding);
      holds.fetch_add(1, std::memory_order_relaxed);
      event(ServoEvent::Kind::hold, current.seq, age_s);
    }
    if (get_mode() == dds::BridgeMode::holding && age_s >= config.stop_after_s) {
      stop_robot();
      set_mode(dds::BridgeMode::stopped);
      stops.fetch_add(1, std::memory_order_relaxed);
      event(ServoEvent::Kind::stop, current.seq, age_s);
    }
  }

  void write_command() noexcept {
    const dds::BridgeMode now_mode = get_mode();
    if (now_mode == dds::BridgeMode::stopped) return;
    if (now_mode == dds::BridgeMode::streaming) {
      // A tick without a fresh reference (fewer than hold_after_missed_periods in a row) goes on
      // along the last one's velocity: q + v · (ticks since it) · period, inside the joint's
      // limits. Writing the last position again would stop the command for a period, and the next
      // fresh reference would then step two periods at once, which the hardware's step check
      // refuses for a joint moving faster than half its velocity limit (docs/bridge.md).
      const double ahead_s = static_cast<double>(ticks_since_fresh) * period_s;
      const auto& limits = hardware.backend().limits();
      for (std::size_t j = 0; j < joint_count; ++j) {
        const double q = current.position_rad[j] + current.velocity_rad_s[j] * ahead_s;
        command.position_rad[j] =
            ahead_s > 0.0 ? std::clamp(q, limits[j].position_min, limits[j].position_max)
                          : current.position_rad[j];
      }
      std::copy(current.velocity_rad_s.begin(), current.velocity_rad_s.end(),
                command.velocity_rad_s.begin());
      std::copy(current.torque_ff_nm.begin(), current.torque_ff_nm.end(),
                command.torque_ff_nm.begin());
      command.gain_scale = current.gain_scale;
    } else {
      std::copy(hold_position.begin(), hold_position.end(), command.position_rad.begin());
      std::fill(command.velocity_rad_s.begin(), command.velocity_rad_s.end(), 0.0);
      std::fill(command.torque_ff_nm.begin(), command.torque_ff_nm.end(), 0.0);
      command.gain_scale = hold_gain_scale;
    }
    const Result result = hardware.write(command);
    hardware_result(result, "write");
    if (result == Result::ok && now_mode == dds::BridgeMode::streaming && fresh_this_tick) {
      applied.fetch_add(1, std::memory_order_relaxed);
    }
  }

  void publish_state() noexcept {
    state_message.stamp_ns = rt::system_ns();
    std::copy(measured.position_rad.begin(), measured.position_rad.end(),
              state_message.position_rad.begin());
    std::copy(measured.velocity_rad_s.begin(), measured.velocity_rad_s.end(),
              state_message.velocity_rad_s.begin());
    std::copy(measured.torque_nm.begin(), measured.torque_nm.end(),
              state_message.effort_nm.begin());
    states.publish(state_message);
    const std::int64_t now_ns = rt::monotonic_ns();
    const bool truth = has_truth && hardware.base_truth(truth_sample);
    if (truth) {
      fill_base(truth_message, truth_sample, now_ns);
      truth_out.publish(truth_message);
    }
    if (estimator != nullptr) {
      const Result sensors = hardware.read_sensors(sensor_state);
      hardware_result(sensors, "read_sensors");
      if (sensors == Result::ok) {
        const Result update = estimator->update(measured, sensor_state, hardware.period_s());
        hardware_result(update, "estimator");
        if (update == Result::ok) {
          fill_base(base_message, estimator->estimate(), now_ns);
          base_out.publish(base_message);
        }
      }
    } else if (truth) {
      fill_base(base_message, truth_sample, now_ns);
      base_out.publish(base_message);
    }
  }

  static void fill_base(dds::BaseStateMessage& message, const hardware::BaseSample& sample,
                        std::int64_t stamp_ns) noexcept {
    message.stamp_ns = stamp_ns;
    message.position_m = sample.position_m;
    const auto& q = sample.orientation_wxyz;
    message.orientation_xyzw = {q[1], q[2], q[3], q[0]};
    message.linear_velocity_m_s = sample.linear_velocity_m_s;
    message.angular_velocity_rad_s = sample.angular_velocity_rad_s;
    const std::size_t count = std::min(message.contacts.size(), sample.contacts.size());
    for (std::size_t i = 0; i < count; ++i) {
      message.contacts[i].position_m = sample.contacts[i].position_world_m;
      message.contacts[i].force_n = sample.contacts[i].force_world_n;
      message.contacts[i].torque_nm = sample.contacts[i].torque_world_nm;
      message.contacts[i].in_contact = sample.contacts[i].in_contact;
    }
  }

  // The motion's own time (docs/bridge.md), the active contacts, the pushes and the fall flag:
  // once per tick, after the command was written.
  void motion_tick() noexcept {
    const bool ready = hardware.state() == hardware::LifecycleState::active &&
                       hardware.gain_ramp() >= 1.0 && hardware.backend().ready_for_motion();
    robot_ready.store(ready, std::memory_order_relaxed);
    if (fresh_this_tick) hardware.backend().set_active_contacts(current.active_contacts);
    if (motion_ticks < 0 && ready && fresh_this_tick && current.plan_id != 0 &&
        get_mode() == dds::BridgeMode::streaming) {
      motion_ticks = 0;
      event(ServoEvent::Kind::motion_start, current.plan_id);
    } else if (motion_ticks >= 0) {
      ++motion_ticks;
    }
    const double t = motion_ticks < 0 ? -1.0 : static_cast<double>(motion_ticks) * period_s;
    motion_time_bits.store(t, std::memory_order_relaxed);
    if (motion_ticks >= 0) {
      for (std::size_t i = 0; i < push_count; ++i) {
        PendingPush& p = pushes[i];
        if (p.done || t + 1e-9 < p.push.at_s) continue;
        p.done = true;
        const std::array<double, 3> force{p.push.force_n * p.push.direction[0],
                                          p.push.force_n * p.push.direction[1], 0.0};
        const Result result = hardware.backend().push_base(force, p.push.duration_s);
        if (result == Result::ok) pushes_applied.fetch_add(1, std::memory_order_relaxed);
        event(ServoEvent::Kind::push, 0, p.push.force_n, result, direction_name(p.push));
      }
    }
    if (!fallen_reported && hardware.backend().fallen()) {
      fallen_reported = true;
      fallen.store(true, std::memory_order_relaxed);
      event(ServoEvent::Kind::fell, 0, t, Result::ok, hardware.backend().fall_reason());
    }
  }

  static const char* direction_name(const Push& push) noexcept {
    if (push.direction[0] > 0.5) return "+x";
    if (push.direction[0] < -0.5) return "-x";
    if (push.direction[1] > 0.5) return "+y";
    return "-y";
  }

  // Servo on with the interface's gain ramp from the measured position (inactive -> active).
  Result servo_on() noexcept {
    if (hardware.state() == hardware::LifecycleState::active) return Result::ok;
    return hardware.activate();
  }

  // A controlled stop through the interface: it stops the drives and latches
  // alarm_controlled_stop until the next clear_alarms().
  void stop_robot() noexcept { hardware.request_stop(); }

  std::string name() const { return std::string(hardware.backend().name()); }

  bool read_measured() noexcept {
    Result result = hardware.read(measured);
    // After the watchdog's stop the interface reports the controlled stop it latched: expected,
    // and the state was read all the same.
    if (result == Result::alarm && hardware.alarms() == hardware::alarm_controlled_stop) {
      result = Result::ok;
    }
    hardware_result(result, "read");
    return result == Result::ok && measured.position_rad.size() == joint_count;
  }

  void run(const std::atomic<bool>& stop, double duration_s) {
    // Set-up: errors here are configuration errors and throw.
    // configure() powered the robot; a latched alarm from before is cleared once.
    if (hardware.state() == hardware::LifecycleState::unconfigured ||
        hardware.state() == hardware::LifecycleState::finalized) {
      throw std::runtime_error(std::string("bridge: ") + name() + " is " +
                               std::string(hardware::to_string(hardware.state())) +
                               ", not configured");
    }
    static_cast<void>(hardware.clear_alarms());
    // The measured position first: the hold before the first reference starts from it, and the
    // hardware wrapper's servo-on needs it.
    // A bus backend has state only after a period's SYNC, and drives may need a few periods
    // after power-on: wait periods until a read succeeds, for at most kFirstStateS.
    constexpr double kFirstStateS = 1.0;
    const auto first_state_periods =
        static_cast<int>(std::ceil(kFirstStateS / std::max(hardware.period_s(), 1e-4)));
    bool have_state = false;
    Result last_read = Result::ok;
    for (int k = 0; k < first_state_periods && !have_state; ++k) {
      static_cast<void>(hardware.wait_for_period());
      last_read = hardware.read(measured);
      have_state = last_read == Result::ok && measured.position_rad.size() == joint_count;
    }
    if (!have_state) {
      throw std::runtime_error(std::string("bridge: no state from ") + name() + " within " +
                               std::to_string(kFirstStateS) + " s of power-on (last read: " +
                               std::string(hardware::to_string(last_read)) + ")");
    }
    if (const Result result = servo_on(); result != Result::ok) {
      throw std::runtime_error(std::string("bridge: ") + name() +
                               " servo(on) failed: " + std::string(hardware::to_string(result)));
    }
    std::copy(measured.position_rad.begin(), measured.position_rad.end(), hold_position.begin());
    if (const std::string error = rt::pin_thread_to_cpu(config.servo_cpu); !error.empty()) {
      dds::log_line("servo_cpu refused for the servo thread, which stays unpinned: " + error);
    }
    if (config.realtime_priority > 0 &&
        !rt::set_fifo_priority(pthread_self(), std::clamp(config.realtime_priority, 1, 99))) {
      dds::log_line("SCHED_FIFO refused for the servo thread; it keeps the default scheduler");
    }
    set_mode(dds::BridgeMode::waiting);
    event(ServoEvent::Kind::started);

    const std::int64_t start_ns = rt::monotonic_ns();
    const std::int64_t end_ns = duration_s > 0.0
                                    ? start_ns + static_cast<std::int64_t>(duration_s * 1e9)
                                    : std::numeric_limits<std::int64_t>::max();
    last_fresh_ns = start_ns;
    // tick: reference. Without a fresh reference the servo ticks anyway, half a period after the
    // next one was due and then every period: a deadline of one period after the tick would
    // expire just as references sent at the servo period arrive, and the servo would run an
    // empty tick before many of them (docs/bridge.md has the measurements).
    std::int64_t fallback_ns = start_ns + period_ns;
    // Each tick: take the newest reference, run the watchdog, write, then read and publish the
    // state, so the state published is the newest measurement (with the loopback stand-in it
    // already reflects this tick's command), then wait for the next tick.
    while (!stop.load(std::memory_order_relaxed)) {
      const std::int64_t now_ns = rt::monotonic_ns();
      if (now_ns >= end_ns) break;
      ticks.fetch_add(1, std::memory_order_relaxed);
      const std::uint32_t arrivals_seen = references.arrivals().value();
      fresh_this_tick = false;
      if (references.take_latest(incoming)) {
        reference_to_tick.record(now_ns - accepted_ns.load(std::memory_order_acquire));
        on_fresh_reference(now_ns);
      } else {
        ++ticks_since_fresh;
      }
      watchdog(now_ns);
      write_command();
      motion_tick();
      if (read_measured()) {
        publish_state();
        tick_to_state.record(rt::monotonic_ns() - now_ns);
      }
      alarms.store(hardware.alarms(), std::memory_order_relaxed);

      if (config.tick == TickSource::reference) {
        fallback_ns = fresh_this_tick ? now_ns + period_ns + period_ns / 2
                                      : std::max(fallback_ns + period_ns, now_ns + period_ns);
        references.arrivals().wait_until(arrivals_seen, fallback_ns);
      } else {
        const Result result = hardware.wait_for_period();
        if (result == Result::deadline_missed) {
          deadline_misses.fetch_add(1, std::memory_order_relaxed);
        } else {
          hardware_result(result, "wait_for_period");
        }
      }
    }
    if (get_mode() != dds::BridgeMode::stopped) stop_robot();
    set_mode(dds::BridgeMode::stopped);
    alarms.store(hardware.alarms(), std::memory_order_relaxed);
    event(ServoEvent::Kind::finished);
  }

  // ---- status thread -------------------------------------------------------------------------

  void run_status() {
    const auto period = static_cast<std::int64_t>(config.status_period_s * 1e9);
    std::uint32_t seen = status_wake.value();
    std::int64_t next_publish = rt::monotonic_ns();
    while (!status_stopping.load(std::memory_order_acquire)) {
      seen = status_wake.wait_until(seen, next_publish);
      bool changed = false;
      while (const auto e = events.pop()) {
        const std::string text = describe(*e);
        dds::log_line(text);
        const std::lock_guard lock(event_mutex);
        last_event = text;
        changed = true;
      }
      const std::int64_t now = rt::monotonic_ns();
      if (changed || now >= next_publish) {
        status_out.publish(snapshot());
        if (now >= next_publish) next_publish = now + period;
      }
    }
    while (const auto e = events.pop()) dds::log_line(describe(*e));
  }

  dds::BridgeStatusMessage snapshot() const {
    dds::BridgeStatusMessage s;
    s.stamp_ns = rt::system_ns();
    s.mode = get_mode();
    s.plan_id = plan_id.load(std::memory_order_relaxed);
    s.last_reference_seq = last_applied_seq.load(std::memory_order_relaxed);
    s.references_received = received.load(std::memory_order_relaxed);
    s.references_applied = applied.load(std::memory_order_relaxed);
    s.references_superseded = references.superseded();
    s.sequence_gaps = gaps.load(std::memory_order_relaxed);
    const auto count = [this](RejectReason reason) {
      return rejected[static_cast<std::size_t>(reason)].load(std::memory_order_relaxed);
    };
    s.rejected_stale = count(RejectReason::stale);
    s.rejected_joint_count = count(RejectReason::joint_count);
    s.rejected_non_finite = count(RejectReason::non_finite);
    s.rejected_position_limit = count(RejectReason::position_limit);
    s.rejected_velocity_limit = count(RejectReason::velocity_limit);
    s.rejected_torque_limit = count(RejectReason::torque_limit);
    s.rejected_gain_scale = count(RejectReason::gain_scale);
    const dds::EndpointStatus& endpoint = references.status();
    s.controllers_matched = endpoint.matched.load(std::memory_order_relaxed);
    s.incompatible_qos = endpoint.incompatible_qos.load(std::memory_order_relaxed);
    s.last_incompatible_policy = endpoint.last_incompatible_policy.load(std::memory_order_relaxed);
    s.watchdog_holds = holds.load(std::memory_order_relaxed);
    s.watchdog_stops = stops.load(std::memory_order_relaxed);
    s.resumes = resumes.load(std::memory_order_relaxed);
    s.hardware_errors = hardware_errors.load(std::memory_order_relaxed);
    s.hardware_alarms = alarms.load(std::memory_order_relaxed);
    s.servo_ticks = ticks.load(std::memory_order_relaxed);
    s.deadline_misses = deadline_misses.load(std::memory_order_relaxed);
    s.motion_time_s = motion_time_bits.load(std::memory_order_relaxed);
    s.robot_ready = robot_ready.load(std::memory_order_relaxed);
    s.fallen = fallen.load(std::memory_order_relaxed);
    s.pushes_applied = pushes_applied.load(std::memory_order_relaxed);
    const std::lock_guard lock(event_mutex);
    s.last_event = last_event;
    return s;
  }

  hardware::HardwareInterface& hardware;
  BridgeConfig config;
  std::size_t joint_count;
  std::int64_t period_ns;
  ReferenceValidator validator;

  // Counters: written by one thread each, read by the status thread.
  std::atomic<dds::BridgeMode> mode{dds::BridgeMode::waiting};
  std::atomic<std::uint64_t> received{0};
  std::atomic<std::uint64_t> applied{0};
  std::atomic<std::uint64_t> gaps{0};
  std::array<std::atomic<std::uint64_t>, kRejectReasonCount> rejected{};
  std::atomic<std::uint64_t> plan_id{0};
  std::atomic<std::uint64_t> last_applied_seq{0};
  std::atomic<std::uint32_t> holds{0};
  std::atomic<std::uint32_t> stops{0};
  std::atomic<std::uint32_t> resumes{0};
  std::atomic<std::uint32_t> hardware_errors{0};
  std::atomic<std::uint32_t> alarms{0};
  std::atomic<std::uint64_t> ticks{0};
  std::atomic<std::int64_t> accepted_ns{0};  // when the newest reference was accepted
  rt::LatencyHistogram reference_to_tick;    // recorded by the servo thread
  rt::LatencyHistogram tick_to_state;
  std::atomic<std::uint64_t> deadline_misses{0};
  std::atomic<double> motion_time_bits{-1.0};
  std::atomic<bool> robot_ready{false};
  std::atomic<bool> fallen{false};
  std::atomic<std::uint32_t> pushes_applied{0};

  // Receive thread only.
  dds_instance_handle_t last_writer = 0;
  std::uint64_t last_seq = 0;
  bool have_seq = false;
  std::uint64_t gap_logs = 0;

  // Servo thread only, sized once.
  hardware::JointState measured;
  hardware::JointCommand command;
  std::vector<double> hold_position;
  double hold_gain_scale = 1.0;
  dds::JointReference current;
  dds::JointReference incoming;
  dds::JointStateMessage state_message;
  dds::BaseStateMessage base_message;
  std::uint64_t ticks_since_fresh = 0;
  std::int64_t last_fresh_ns = 0;
  bool fresh_this_tick = false;
  bool resume_refused_reported = false;
  std::int64_t motion_ticks = -1;  // servo ticks since T = 0; -1 before
  bool fallen_reported = false;
  double period_s = hardware.period_s();
  struct PendingPush {
    Push push;
    bool done = false;
  };
  static constexpr std::size_t kMaxPushes = 16;
  std::array<PendingPush, kMaxPushes> pushes{};
  std::size_t push_count = 0;
  hardware::SensorState sensor_state;
  // Per hardware call (name, last result); five calls are made, slots to spare.
  std::array<std::pair<const char*, Result>, 8> last_results{};

  // Servo -> status thread.
  rt::SpscRing<ServoEvent, 256> events;
  rt::EventCounter status_wake;
  std::atomic<bool> status_stopping{false};
  mutable std::mutex event_mutex;  // status thread and snapshot() callers, never the servo thread
  std::string last_event;

  // DDS, after everything the receive thread's filter uses; destroyed first.
  dds::Participant participant;
  dds::Publisher<dds::JointStateMessage> states;
  dds::Publisher<dds::BridgeStatusMessage> status_out;
  hardware::BaseSample truth_sample;  // filled by the backend; sized at construction
  bool has_truth = false;
  std::unique_ptr<model::Robot> estimator_robot;
  std::unique_ptr<hardware::BaseEstimator> estimator;
  bool has_base_state = false;
  dds::Publisher<dds::BaseStateMessage> base_out;
  dds::Publisher<dds::BaseStateMessage> truth_out;
  dds::BaseStateMessage truth_message;
  dds::Subscriber<dds::JointReference> references;
  std::thread status_thread;
};

Bridge::Bridge(hardware::HardwareInterface& hardware, BridgeConfig config)
    : impl_(std::make_unique<Impl>(hardware, std::move(config))) {}

Bridge::~Bridge() = default;

void Bridge::run(const std::atomic<bool>& stop, double duration_s) {
  impl_->run(stop, duration_s);
}

dds::BridgeStatusMessage Bridge::status() const {
  return impl_->snapshot();
}

void Bridge::schedule_push(const Push& push) {
  if (!(push.force_n > 0.0) || !(push.at_s >= 0.0) || !(push.duration_s > 0.0) ||
      !std::isfinite(push.force_n) || !std::isfinite(push.at_s)) {
    throw std::invalid_argument("bridge: a push needs force_n > 0, at_s >= 0, duration_s > 0");
  }
  if (impl_->push_count == Impl::kMaxPushes) {
    throw std::invalid_argument("bridge: at most " + std::to_string(Impl::kMaxPushes) + " pushes");
  }
  impl_->pushes[impl_->push_count++] = Impl::PendingPush{push, false};
}

bool Bridge::publishes_estimate() const {
  return impl_->estimator != nullptr;
}

Bridge::Latency Bridge::latency() const {
  return {impl_->reference_to_tick.summary(), impl_->tick_to_state.summary(),
          impl_->states.handover_latency().summary()};
}

}  // namespace mcpc::bridge
