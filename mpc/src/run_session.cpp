#include "mcpc/mpc/run_session.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <Eigen/Geometry>

#include "mcpc/dds/endpoint.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/periodic_timer.hpp"

namespace mcpc::mpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Plan ids whose first reference's time is recorded (RunResult::plan_first_sent_ns).
constexpr std::size_t kRecordedPlans = 4096;

// The base state's topic of the mock's ground truth (the contract with the robot side: the same
// message as rt/mcpc/base_state, published only by the mock).
std::string base_truth_topic(const std::string& suffix) {
  return "rt/mcpc/base_truth" + suffix;
}

double tilt_of_xyzw(const std::array<double, 4>& q) {
  // The base's z axis in the world: R e_z = (2(xz + wy), 2(yz − wx), 1 − 2(x² + y²)).
  const double x = q[0], y = q[1];
  const double zz = 1.0 - 2.0 * (x * x + y * y);
  return std::acos(std::clamp(zz, -1.0, 1.0));
}

// The phase (mod period) of the bridge's servo ticks on CLOCK_MONOTONIC, from the stamps of its
// joint states (system time at publication, right after the tick's write and read): the circular
// mean of the stamps' residues. The bridge runs on this machine (DDS loopback), so the two clocks
// differ by a constant read here.
std::int64_t tick_phase_ns(const std::vector<std::int64_t>& stamps_system_ns,
                           std::int64_t period_ns) {
  if (stamps_system_ns.empty()) return -1;
  const std::int64_t to_monotonic = rt::monotonic_ns() - rt::system_ns();
  double c = 0.0, s = 0.0;
  for (const std::int64_t stamp : stamps_system_ns) {
    const std::int64_t residue = ((stamp + to_monotonic) % period_ns + period_ns) % period_ns;
    const double angle =
        2.0 * std::numbers::pi * static_cast<double>(residue) / static_cast<double>(period_ns);
    c += std::cos(angle);
    s += std::sin(angle);
  }
  double angle = std::atan2(s, c);
  if (angle < 0.0) angle += 2.0 * std::numbers::pi;
  return static_cast<std::int64_t>(angle / (2.0 * std::numbers::pi) *
                                   static_cast<double>(period_ns));
}

// What the sampler's thread measured last, for the closed loop's thread (a latest-value slot:
// neither waits). The vectors keep their size: copies allocate nothing.
struct MeasuredSnapshot {
  double t_s = 0.0;  // motion time of the cycle that took it
  bool valid = false;
  StateTiming timing;
  std::vector<double> q, v;  // the bridge's joint order
  std::array<double, 3> p{}, v_base{}, w_base{};
  std::array<double, 4> xyzw{0.0, 0.0, 0.0, 1.0};
};

// The sampler's port in a run: publishes each reference to the bridge, takes the newest states
// and records one row and the running measurements. Runs on the sampler's thread; everything it
// touches is sized in the constructor.
class RunPort final : public ReferencePort {
 public:
  RunPort(bridge::BridgeClient& client, dds::Subscriber<dds::BaseStateMessage>& truth,
          const planner::Scenario& scenario, const ExecutablePlan& plan,
          const std::vector<std::string>& joints, const RunOptions& options, std::size_t max_rows,
          bool have_base, RunResult& result)
      : have_base_(have_base),
        client_(client),
        truth_sub_(truth),
        truth_(client.base()),
        scenario_(scenario),
        plan_(plan),
        options_(options),
        result_(result),
        previous_command_(client.state().position_rad),
        snapshot_([&] {
          MeasuredSnapshot prototype;
          prototype.q.assign(joints.size(), 0.0);
          prototype.v.assign(joints.size(), 0.0);
          return prototype;
        }()) {
    const std::size_t n = joints.size();
    auto& c = result_.columns;
    c = {"t_s", "stage", "plan_id", "phase", "tracking_rad", "tracking_joint"};
    for (const char* kind : {"q_", "cmd_", "q_measured_", "tau_"})
      for (const auto& j : joints) c.push_back(kind + j);
    // Without a base state the pose columns are left out (the viewer then draws the base where
    // the plan has it) rather than filled with what was never measured.
    if (have_base_)
      for (const char* who : {"base_", "base_true_"})
        for (const char* axis : {"x", "y", "z", "qw", "qx", "qy", "qz"})
          c.push_back(std::string(who) + axis);
    for (const char* axis : {"x", "y", "z"}) c.push_back(std::string("base_plan_") + axis);
    c.push_back("base_estimate_error_m");
    const dds::BaseStateMessage& base = client.base();
    for (const auto& contact : scenario.contacts) {
      const std::string& name = contact.name;
      c.push_back("active_" + name);
      for (std::size_t k = 0; k < contact.points.size(); ++k)
        for (const char* what : {"p_", "f_"})
          for (const char* axis : {"x", "y", "z"})
            c.push_back(what + name + "_" + std::to_string(k) + "_" + axis);
      c.push_back("fplan_" + name + "_z");
      for (const char* axis : {"x", "y", "z"}) c.push_back("fmeas_" + name + "_" + axis);
      for (const char* what : {"sensed_", "mismatch_", "slip_"}) c.push_back(what + name);
      int measured = -1;
      for (std::size_t i = 0; i < base.contacts.size(); ++i)
        if (base.contacts[i].frame_id == name) measured = static_cast<int>(i);
      contacts_.push_back({measured});
      if (measured < 0) result_.unmeasured_contacts.push_back(name);
    }
    (void)n;
    width_ = c.size();
    result_.rows.assign(max_rows * width_, kNaN);
    max_rows_ = max_rows;
  }

  void publish(const SamplerOutput& out) noexcept override {
    if (out.plan_id != last_sent_plan_) {
      // The first reference of a plan: when it goes to the client (the closed loop's latency).
      last_sent_plan_ = out.plan_id;
      if (out.plan_id < first_sent_ns_.size() && first_sent_ns_[out.plan_id] == 0)
        first_sent_ns_[out.plan_id] = rt::monotonic_ns();
    }
    client_.send(out.position_rad, out.velocity_rad_s, out.torque_ff_nm, out.plan_id,
                 out.active_contacts);
    client_.take_state();
    client_.take_base();
    const std::int64_t taken_ns = rt::monotonic_ns();
    if (truth_sub_.take_latest(truth_)) have_truth_.store(true, std::memory_order_relaxed);
    const bool truth = have_truth_.load(std::memory_order_relaxed);
    const bool measuring = out.stage == Stage::plan || out.stage == Stage::holding;
    const dds::BaseStateMessage& base = client_.base();
    const std::vector<double>& measured = client_.state().position_rad;
    if (out.stage == Stage::plan || out.stage == Stage::holding) {
      MeasuredSnapshot& snap = snapshot_.back();
      const std::vector<double>& velocity = client_.state().velocity_rad_s;
      snap.t_s = out.t_s;
      snap.timing.arrival_ns = taken_ns;
      snap.timing.measured_ns = have_base_ ? base.stamp_ns : 0;
      snap.valid = measured.size() == snap.q.size() && velocity.size() == snap.v.size();
      if (snap.valid) {
        std::copy(measured.begin(), measured.end(), snap.q.begin());
        std::copy(velocity.begin(), velocity.end(), snap.v.begin());
      }
      snap.p = base.position_m;
      snap.xyzw = base.orientation_xyzw;
      snap.v_base = base.linear_velocity_m_s;
      snap.w_base = base.angular_velocity_rad_s;
      snapshot_.publish();
    }

    double tracking = 0.0;
    int worst = -1;
    for (std::size_t j = 0; j < measured.size() && j < previous_command_.size(); ++j) {
      const double e = std::abs(measured[j] - previous_command_[j]);
      if (e > tracking) {
        tracking = e;
        worst = static_cast<int>(j);
      }
    }
    std::copy(out.position_rad.begin(), out.position_rad.end(), previous_command_.begin());
    if (measuring && tracking > max_tracking_.load(std::memory_order_relaxed)) {
      max_tracking_.store(tracking, std::memory_order_relaxed);
      worst_joint_ = worst;
    }

    const dds::BaseStateMessage& body = truth ? truth_ : base;
    if (out.stage != Stage::waiting && !result_.fell && (truth || have_base_)) {
      if (body.position_m[2] < options_.fall_height_m) {
        result_.fell = true;
        fall_kind_ = 1;
      } else if (tilt_of_xyzw(body.orientation_xyzw) > options_.fall_tilt_rad) {
        result_.fell = true;
        fall_kind_ = 2;
      }
      if (result_.fell) fall_time_s_ = out.t_s;
    }
    double estimate_error = kNaN;
    if (truth) {
      double d2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double d = base.position_m[k] - truth_.position_m[k];
        d2 += d * d;
      }
      estimate_error = std::sqrt(d2);
      if (measuring) max_estimate_error_ = std::max(max_estimate_error_, estimate_error);
    }

    double* row = nullptr;
    const std::size_t r = rows_.load(std::memory_order_relaxed);
    if (r < max_rows_) row = &result_.rows[r * width_];
    std::size_t i = 0;
    const auto put = [&](double v) {
      if (row != nullptr) row[i] = v;
      ++i;
    };
    const planner::PlanSample* s = out.planned;
    put(out.t_s);
    put(static_cast<double>(out.stage));
    put(static_cast<double>(out.plan_id));
    put(s != nullptr ? s->phase : -1.0);
    put(tracking);
    put(worst);
    const std::vector<int>& coordinate = plan_.coordinate_of_joint();
    for (std::size_t j = 0; j < coordinate.size(); ++j)
      put(s != nullptr ? s->x(coordinate[j]) : out.position_rad[j]);
    for (const double q : out.position_rad) put(q);
    for (const double q : measured) put(q);
    for (const double t : out.torque_ff_nm) put(t);
    const auto put_pose = [&](const dds::BaseStateMessage& m, bool valid) {
      for (int k = 0; k < 3; ++k) put(valid ? m.position_m[k] : kNaN);
      const auto& q = m.orientation_xyzw;
      for (const double v : {q[3], q[0], q[1], q[2]}) put(valid ? v : kNaN);
    };
    if (have_base_) {
      put_pose(base, true);
      put_pose(truth_, truth);
    }
    for (int k = 0; k < 3; ++k) put(s != nullptr ? s->x(k) : kNaN);
    put(estimate_error);

    for (std::size_t c = 0; c < scenario_.contacts.size(); ++c) {
      const planner::ContactSample* planned =
          s != nullptr && c < s->contacts.size() ? &s->contacts[c] : nullptr;
      const bool active = planned != nullptr && planned->active;
      put(active ? 1.0 : 0.0);
      double planned_z = 0.0;
      const std::size_t points = scenario_.contacts[c].points.size();
      for (std::size_t k = 0; k < points; ++k) {
        const bool have = planned != nullptr && k < planned->p_world.size();
        for (int a = 0; a < 3; ++a) put(have ? planned->p_world[k](a) : kNaN);
        for (int a = 0; a < 3; ++a) put(have ? planned->f_world[k](a) : kNaN);
        if (have) planned_z += planned->f_world[k](2);
      }
      put(planned_z);
      ContactTrack& track = contacts_[c];
      const bool mapped =
          track.measured >= 0 && static_cast<std::size_t>(track.measured) < base.contacts.size();
      const dds::ContactWrench* wrench = mapped ? &base.contacts[track.measured] : nullptr;
      for (int a = 0; a < 3; ++a) put(wrench != nullptr ? wrench->force_n[a] : kNaN);
      const bool sensed = wrench != nullptr && wrench->force_n[2] > options_.sensed_force_n;
      put(wrench != nullptr ? (sensed ? 1.0 : 0.0) : kNaN);
      const bool mismatch =
          wrench != nullptr &&
          ((active && planned_z >= options_.planned_force_n && !sensed) || (!active && sensed));
      put(mismatch ? 1.0 : 0.0);
      if (measuring && mismatch) {
        ++result_.contact_mismatch_periods;
        if (++track.mismatch_run == options_.mismatch_periods) ++result_.contact_mismatches;
      } else {
        track.mismatch_run = 0;
      }
      // Slip: where the contact acts, from the truth when published.
      double slip = 0.0;
      const dds::ContactWrench* where =
          truth && static_cast<std::size_t>(std::max(track.measured, 0)) < truth_.contacts.size()
              ? &truth_.contacts[track.measured]
              : wrench;
      if (measuring && active && sensed && where != nullptr) {
        if (!track.anchored) {
          track.anchor = where->position_m;
          track.anchored = true;
        }
        slip = std::hypot(where->position_m[0] - track.anchor[0],
                          where->position_m[1] - track.anchor[1]);
        result_.max_contact_slip_m = std::max(result_.max_contact_slip_m, slip);
      } else {
        track.anchored = false;
      }
      put(slip);
    }
    if (row != nullptr) rows_.store(r + 1, std::memory_order_release);
  }

  std::size_t rows() const { return rows_.load(std::memory_order_acquire); }
  // After the sampler's thread has stopped.
  const std::vector<std::int64_t>& first_sent_ns() const { return first_sent_ns_; }
  // The closed loop's side of the snapshot slot (one consumer thread).
  bool take_snapshot() { return snapshot_.take(); }
  const MeasuredSnapshot& snapshot() const { return snapshot_.front(); }
  std::size_t width() const { return width_; }
  bool have_truth() const { return have_truth_.load(std::memory_order_relaxed); }
  double max_estimate_error() const { return max_estimate_error_; }
  int worst_joint() const { return worst_joint_; }
  double max_tracking() const { return max_tracking_.load(std::memory_order_relaxed); }
  int fall_kind() const { return fall_kind_; }
  double fall_time_s() const { return fall_time_s_; }

 private:
  struct ContactTrack {
    int measured = -1;  // index in the base state's contacts; −1: not measured
    int mismatch_run = 0;
    bool anchored = false;
    std::array<double, 3> anchor{};
  };

  bool have_base_;
  bridge::BridgeClient& client_;
  dds::Subscriber<dds::BaseStateMessage>& truth_sub_;
  dds::BaseStateMessage truth_;
  const planner::Scenario& scenario_;
  const ExecutablePlan& plan_;
  const RunOptions& options_;
  RunResult& result_;
  std::vector<double> previous_command_;
  std::vector<ContactTrack> contacts_;
  std::size_t width_ = 0, max_rows_ = 0;
  std::atomic<std::size_t> rows_{0};
  std::atomic<bool> have_truth_{false};
  std::atomic<double> max_tracking_{0.0};
  double max_estimate_error_ = 0.0;
  int worst_joint_ = -1;
  int fall_kind_ = 0;
  double fall_time_s_ = 0.0;
  rt::LatestSlot<MeasuredSnapshot> snapshot_;
  std::uint64_t last_sent_plan_ = 0;
  std::vector<std::int64_t> first_sent_ns_ = std::vector<std::int64_t>(kRecordedPlans, 0);
};

// The planner's state of a snapshot: joints from the bridge's order into the model's (joints the
// bridge does not drive stay at the plan's posture `fallback`), the base from the base state.
planner::State state_of(const MeasuredSnapshot& snap, const std::vector<int>& model_of_bridge,
                        const Eigen::VectorXd& fallback) {
  planner::State state;
  state.t_s = snap.t_s;
  state.q = fallback;
  state.v = Eigen::VectorXd::Zero(fallback.size());
  for (std::size_t j = 0; j < model_of_bridge.size(); ++j) {
    const int m = model_of_bridge[j];
    if (m < 0) continue;
    state.q(m) = snap.q[j];
    state.v(m) = snap.v[j];
  }
  state.base.p = Eigen::Vector3d(snap.p[0], snap.p[1], snap.p[2]);
  state.base.R = Eigen::Quaterniond(snap.xyzw[3], snap.xyzw[0], snap.xyzw[1], snap.xyzw[2])
                     .normalized()
                     .toRotationMatrix();
  state.base.v = Eigen::Vector3d(snap.v_base[0], snap.v_base[1], snap.v_base[2]);
  state.base.w = Eigen::Vector3d(snap.w_base[0], snap.w_base[1], snap.w_base[2]);
  return state;
}

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, result.ptr);
}

}  // namespace

RunResult run_plan(bridge::BridgeClient& client, const planner::Plan& plan,
                   const planner::Scenario& scenario, const RunOptions& options) {
  if (!client.connected()) throw std::runtime_error("run: the bridge client is not connected");
  if (!(options.servo_rate_hz > 0.0)) throw std::runtime_error("run: servo_rate_hz must be > 0");
  RunResult result;
  result.joint_names = client.joint_names();
  const double dt_s = 1.0 / options.servo_rate_hz;
  const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(dt_s * 1e9));

  ExecutablePlan executable(plan, scenario, 1, 0.0, result.joint_names);
  result.motion_duration_s = executable.end_s();

  // Settle: the bridge's robot comes up (gain ramp, crane); the stamps of its last states give the
  // phase of its servo ticks.
  bool have_base = client.take_base();
  std::vector<std::int64_t> stamps;
  stamps.reserve(static_cast<std::size_t>(options.settle_s / dt_s) + 2);
  rt::PeriodicTimer settle_timer(period_ns);
  for (double t = 0.0; t < options.settle_s; t += dt_s) {
    settle_timer.wait();
    if (client.take_state() && t > options.settle_s - 1.0)
      stamps.push_back(client.state().stamp_ns);
    client.take_base();
  }

  dds::BaseStateMessage truth_prototype = client.base();
  dds::Subscriber<dds::BaseStateMessage> truth(client.participant(),
                                               base_truth_topic(client.options().topic_suffix),
                                               client.options().reliability, truth_prototype);
  dds::BridgeStatusMessage status_prototype;
  dds::Subscriber<dds::BridgeStatusMessage> status(
      client.participant(), dds::topics::bridge_status(client.options().topic_suffix),
      client.options().reliability, status_prototype);

  const double total_s = options.blend_s + executable.end_s() + options.hold_s;
  // A closed loop's windows may end later than the offline plan (their durations are variables
  // within the scenario's bounds): room for twice the motion.
  const double rows_s = options.replan ? total_s + executable.end_s() : total_s;
  const std::size_t max_rows = static_cast<std::size_t>(rows_s / dt_s * 1.05) + 400;
  result.base_state_seen = have_base;
  RunPort port(client, truth, scenario, executable, result.joint_names, options, max_rows,
               have_base, result);

  SamplerConfig config;
  config.period_ns = period_ns;
  config.hold_rad = client.state().position_rad;
  config.blend_s = options.blend_s;
  config.switch_blend_s = options.switch_blend_s;
  config.realtime_priority = options.realtime_priority;
  const std::int64_t tick = tick_phase_ns(stamps, period_ns);
  config.phase_ns = tick < 0 ? -1 : (tick + period_ns / 2) % period_ns;
  ReferenceSampler sampler(config, port);
  if (!sampler.hand_over(executable)) throw std::runtime_error("run: the plan's joints do not fit");

  const auto take_status = [&] {
    if (status.take_latest(result.bridge_status)) result.bridge_status_seen = true;
  };
  // The closed loop's map from the bridge's joints to the model's.
  std::vector<int> model_of_bridge;
  for (const std::string& name : result.joint_names)
    model_of_bridge.push_back(scenario.robot.model.joint_index(name));
  const Eigen::VectorXd& posture = scenario.initial_joints;
  sampler.start();
  double end_s = executable.end_s() + options.hold_s;
  const auto started = std::chrono::steady_clock::now();
  double next_progress_s = 0.0, next_replan_s = 0.0;
  while (true) {
    std::this_thread::sleep_for(std::chrono::milliseconds(options.replan ? 2 : 20));
    take_status();
    const ReferenceSampler::Counters c = sampler.counters();
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (c.stage != Stage::waiting && c.motion_time_s >= end_s) {
      result.completed = true;
      break;
    }
    if (elapsed_s > options.blend_s + end_s + 10.0) break;
    if (options.replan && (c.stage == Stage::plan || c.stage == Stage::holding) &&
        c.motion_time_s >= next_replan_s && port.take_snapshot() && port.snapshot().valid) {
      const MeasuredSnapshot& snap = port.snapshot();
      next_replan_s = snap.t_s + options.replan_period_s;
      const double handed_end =
          options.replan(state_of(snap, model_of_bridge, posture), sampler, snap.timing);
      if (handed_end > 0.0) end_s = handed_end + options.hold_s;
    }
    if (options.progress && elapsed_s >= next_progress_s) {
      next_progress_s = elapsed_s + options.progress_period_s;
      const std::size_t rows = port.rows();
      if (rows > 0) {
        const double* row = &result.rows[(rows - 1) * port.width()];
        char line[200];
        std::snprintf(line, sizeof line,
                      "t %6.2f s  %-8s  phase %2d  tracking %.4f rad  (max %.4f)  bridge %s",
                      row[0], to_string(static_cast<Stage>(static_cast<int>(row[1]))),
                      static_cast<int>(row[3]), row[4], port.max_tracking(),
                      result.bridge_status_seen ? dds::to_string(result.bridge_status.mode)
                                                : "(no status yet)");
        options.progress(line);
      }
    }
  }
  sampler.stop();
  result.motion_duration_s = end_s - options.hold_s;  // a closed loop's windows may end elsewhere
  const ReferenceSampler::Counters c = sampler.counters();
  // The bridge's count of applied references, once it has seen the last one sent.
  for (int i = 0; i < 100; ++i) {
    take_status();
    if (result.bridge_status_seen &&
        result.bridge_status.last_reference_seq >= client.references_sent())
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  result.sampler_cycles = c.cycles;
  result.sampler_skipped_periods = c.skipped_periods;
  result.deadline_misses = c.missed_deadlines;
  result.sampler_realtime = c.realtime;
  result.cycle_time = sampler.cycle_time();
  result.final_plan_id = c.executing_plan_id;
  result.plan_switches = c.plan_switches;
  result.faded_switches = c.faded_switches;
  result.largest_switch_offset_rad = c.largest_switch_offset_rad;
  result.plan_first_sent_ns = port.first_sent_ns();
  result.references_applied = result.bridge_status.references_applied;
  const std::uint64_t periods = c.cycles + c.skipped_periods;
  result.stream_gaps = result.bridge_status_seen && periods > result.references_applied
                           ? periods - result.references_applied
                           : (result.bridge_status_seen ? 0 : periods);
  if (result.completed && result.bridge_status_seen &&
      (result.bridge_status.watchdog_stops > 0 || result.bridge_status.hardware_errors > 0 ||
       result.bridge_status.mode == dds::BridgeMode::fault)) {
    result.completed = false;
  }
  result.row_count = port.rows();
  result.rows.resize(result.row_count * port.width());
  result.max_tracking_error_rad = port.max_tracking();
  if (port.worst_joint() >= 0)
    result.max_tracking_joint = result.joint_names[static_cast<std::size_t>(port.worst_joint())];
  if (port.have_truth()) {
    result.max_base_estimate_error_m = port.max_estimate_error();
  } else {
    result.base_truth_note = "no message on " + base_truth_topic(client.options().topic_suffix) +
                             ": the bridge publishes no ground truth beside its base state";
  }
  if (result.fell) {
    std::ostringstream why;
    why << (port.fall_kind() == 1 ? "base below " : "base tilted beyond ")
        << (port.fall_kind() == 1 ? options.fall_height_m : options.fall_tilt_rad)
        << (port.fall_kind() == 1 ? " m" : " rad") << " at t = " << port.fall_time_s() << " s ("
        << (port.have_truth() ? "true" : "estimated") << " base)";
    result.fall_reason = why.str();
  }
  // The robot side's own fall rule (the mock's: a link other than the phase's active contact bodies
  // touching the world, a contact body pressing where its phase has none; docs/bridge.md) counts
  // too: the base may stay up while a knee or a forearm rests on the world.
  if (result.bridge_status_seen && result.bridge_status.fallen) {
    if (!result.fell) {
      result.fall_reason =
          "the robot side's fall rule (mcpc bridge: a link other than the phase's active contact "
          "bodies touched the world, or a contact body pressed where its phase has none; its log "
          "says when)";
    }
    result.fell = true;
    result.base_state_seen = true;
  }
  return result;
}

nlohmann::json RunResult::summary() const {
  nlohmann::json j;
  j["completed"] = completed;
  if (base_state_seen || max_base_estimate_error_m) {
    j["fell"] = fell;
    if (fell) j["fall_reason"] = fall_reason;
  } else {
    j["fell"] = nullptr;
    j["fall_note"] =
        "no base state from the bridge (rt/mcpc/base_state): its backend publishes none, so "
        "falls, slip and contact forces were not measured";
  }
  j["stream_gaps"] = stream_gaps;
  j["max_tracking_error_rad"] = max_tracking_error_rad;
  j["max_tracking_error_joint"] = max_tracking_joint;
  j["max_contact_slip_m"] = max_contact_slip_m;
  if (max_base_estimate_error_m) {
    j["max_base_estimate_error_m"] = *max_base_estimate_error_m;
  } else {
    j["max_base_estimate_error_m"] = nullptr;
    j["max_base_estimate_error_note"] = base_truth_note;
  }
  j["contact_mismatches"] = contact_mismatches;
  j["contact_mismatch_periods"] = contact_mismatch_periods;
  j["unmeasured_contacts"] = unmeasured_contacts;
  j["deadline_misses"] = deadline_misses;
  j["replans"] = nlohmann::json::array();
  j["motion_duration_s"] = motion_duration_s;
  j["final_plan_id"] = final_plan_id;
  j["plan_switches"] = plan_switches;
  j["faded_switches"] = faded_switches;
  j["largest_switch_offset_rad"] = largest_switch_offset_rad;
  j["sampler"] = {
      {"cycles", sampler_cycles},
      {"skipped_periods", sampler_skipped_periods},
      {"realtime", sampler_realtime},
      {"cycle_time_us",
       {{"p50", cycle_time.p50_us}, {"p99", cycle_time.p99_us}, {"max", cycle_time.max_us}}}};
  if (bridge_status_seen) {
    j["bridge"] = {{"mode", dds::to_string(bridge_status.mode)},
                   {"references_received", bridge_status.references_received},
                   {"references_applied", bridge_status.references_applied},
                   {"references_superseded", bridge_status.references_superseded},
                   {"sequence_gaps", bridge_status.sequence_gaps},
                   {"watchdog_holds", bridge_status.watchdog_holds},
                   {"watchdog_stops", bridge_status.watchdog_stops},
                   {"hardware_errors", bridge_status.hardware_errors},
                   {"deadline_misses", bridge_status.deadline_misses},
                   {"last_event", bridge_status.last_event}};
  } else {
    j["bridge"] = nullptr;
  }
  j["rows"] = row_count;
  return j;
}

void write_run_csv(const std::string& path, const RunResult& result) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  const std::size_t width = result.columns.size();
  for (std::size_t c = 0; c < width; ++c) out << (c ? "," : "") << result.columns[c];
  out << "\n";
  for (std::size_t r = 0; r < result.row_count; ++r) {
    for (std::size_t c = 0; c < width; ++c)
      out << (c ? "," : "") << format_number(result.rows[r * width + c]);
    out << "\n";
  }
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace mcpc::mpc
