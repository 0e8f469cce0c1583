// The reference sampler: the controller's real-time thread. Once per servo period it evaluates the
// executing plan exactly (planner::PlanSampler: positions, velocities and the feed-forward torques
// of the plan's own dynamics, the same numbers as `mcpc sample`) and publishes them through a
// ReferencePort (the bridge's reference topic in a run). It allocates nothing, takes no lock and
// returns no error after set-up.
//
// Motion time. t = 0 is the first plan's start (ExecutablePlan::start_s of the first plan taken).
// Before it the sampler blends from the posture it was given (the robot's measured one) to the
// first plan's first sample: a cosine blend of `blend_s` seconds, torques scaled by the same
// factor. After the executing plan's end it holds that plan's last sample (a plan ends at rest).
//
// Plan hand-over. Another thread (the preview controller, mpc::PreviewController) hands a plan
// over through a lock-free single-producer ring of pointers (rt::SpscRing). The sampler looks at
// it only at the start of a cycle, before it evaluates anything, so every published reference
// comes entirely from one plan: a plan switches at a sample boundary and nowhere else. A plan
// whose start (ExecutablePlan::start_s) lies ahead of the motion time waits, the executing plan
// going on, until the first sample boundary at or after its start — a window of the preview
// controller starts at the t + δ it was planned for, and the next window is planned along it.
// A plan supersedes the waiting plans that start at or after its own start; when several waiting
// plans have started by a boundary, the last of them takes over.
//
// Bumpless switches (SamplerConfig::switch_blend_s > 0). A window planned from the measured state
// starts where the robot is, not where the reference was: on position-servoed joints the two
// differ by the servos' lag, and switching straight to the window steps the reference by it (on
// the mock robot 0.02 rad of a knee in one 5 ms period tripped the servo layer's step-rate limit).
// With a switch blend the sampler carries, at each switch at t0, the difference between what it
// would have published from the old plan at t0 and the new plan's sample there (positions,
// velocities and feed-forward torques), and fades it out over switch_blend_s: the position offset
// follows the cubic Hermite curve h00(u) Δq + h10(u) T Δv, u = (t − t0) / T, whose value and slope
// at u = 0 are the offsets and which ends at 0 with zero slope, so the published positions and
// velocities are continuous across the switch; the torque offset fades with h00. Only the offset
// fades: the new plan's own motion is published from its first sample on. A switch during a fade
// starts a new fade from what was being published.
//
// Stream gaps. The sampler's cycle k belongs to servo period k of its own schedule (deadlines
// start + k * period). A cycle that wakes up after the following deadline skips the periods in
// between (rt::PeriodicTimer skips ahead): in those periods nothing was published, and each one
// counts as a stream gap of the sampler (Counters::skipped_periods). The run session adds the
// periods in which a reference was published but the bridge applied no fresh one (run_session.hpp).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/scenario.hpp"
#include "mcpc/rt/handoff.hpp"
#include "mcpc/rt/latency_histogram.hpp"

namespace mcpc::mpc {

// A plan ready to be sampled: the plan (owned), its PlanSampler workspace, an id (published with
// every reference sampled from it), the motion time of its t = 0, and where each robot joint
// (the bridge's order) is among the plan's coordinates. Configuration time: the constructor
// allocates and throws. Once handed to a sampler only the sampler's thread evaluates it, and it
// must stay alive as long as the sampler (the sampler keeps a pointer).
class ExecutablePlan {
 public:
  // Throws std::runtime_error when the plan does not fit the scenario (check_plan) or a robot
  // joint is not a coordinate of the plan (naming it). `scenario` must outlive this object.
  ExecutablePlan(planner::Plan plan, const planner::Scenario& scenario, std::uint64_t id,
                 double start_s, const std::vector<std::string>& robot_joints);
  ExecutablePlan(const ExecutablePlan&) = delete;
  ExecutablePlan& operator=(const ExecutablePlan&) = delete;

  std::uint64_t id() const { return id_; }
  double start_s() const { return start_s_; }
  double end_s() const { return start_s_ + sampler_.duration(); }
  const planner::Plan& plan() const { return plan_; }
  const planner::Scenario& scenario() const { return sampler_.scenario(); }
  // Per robot joint: its index in PlanSample::x (6 base coordinates first).
  const std::vector<int>& coordinate_of_joint() const { return coordinate_of_joint_; }
  // Per robot joint: its index in PlanSample::tau (model joint order).
  int torque_index(std::size_t joint) const { return coordinate_of_joint_[joint] - 6; }

  // The sample at motion time t (the plan's own time t − start_s, clamped to the plan);
  // allocation-free. The reference stays valid until the next call.
  const planner::PlanSample& sample_at(double t_motion_s) {
    return sampler_.sample(t_motion_s - start_s_);
  }

 private:
  planner::Plan plan_;
  planner::PlanSampler sampler_;
  std::uint64_t id_;
  double start_s_;
  std::vector<int> coordinate_of_joint_;
};

enum class Stage : std::uint8_t {
  waiting = 0,   // no plan yet: the hold posture, zero velocity and feed-forward
  blending = 1,  // before motion time 0: blending to the first plan's first sample
  plan = 2,      // inside the executing plan
  holding = 3,   // after the executing plan's end: its last sample
};
const char* to_string(Stage stage);

// What one cycle published. The spans and `planned` are valid during ReferencePort::publish only.
struct SamplerOutput {
  std::int64_t cycle = 0;  // servo period index of the sampler's schedule
  double t_s = 0.0;        // motion time (meaningless while waiting)
  Stage stage = Stage::waiting;
  std::uint64_t plan_id = 0;                     // 0 while waiting and blending
  const planner::PlanSample* planned = nullptr;  // the executing plan at t (clamped); null waiting
  // The contact bodies the plan has active at t (bit i: the scenario's contacts[i]); 0 waiting.
  std::uint32_t active_contacts = 0;
  std::span<const double> position_rad, velocity_rad_s, torque_ff_nm;  // robot joint order
};

// Where the sampler's references go. publish() runs on the sampler's thread once per cycle: it must
// not allocate, block or throw.
class ReferencePort {
 public:
  virtual ~ReferencePort() = default;
  virtual void publish(const SamplerOutput& output) noexcept = 0;
};

struct SamplerConfig {
  std::int64_t period_ns = 5'000'000;  // the servo period (HRP-2: 5 ms)
  std::vector<double> hold_rad;        // the posture before the first plan (robot joint order)
  double blend_s = 2.0;                // blend before motion time 0 (0: jump to the first sample)
  double switch_blend_s = 0.0;         // fade of the offset at a plan switch (0: switch exactly)
  int realtime_priority = 0;           // SCHED_FIFO priority of the thread; 0: default scheduler
  // When ≥ 0, the cycles run at deadlines ≡ phase_ns (mod period), CLOCK_MONOTONIC: the run
  // session puts them half a period away from the bridge's servo ticks.
  std::int64_t phase_ns = -1;
};

class ReferenceSampler {
 public:
  struct Counters {
    std::uint64_t cycles = 0;            // cycles run (one reference published each)
    std::uint64_t skipped_periods = 0;   // periods without a cycle: the sampler's stream gaps
    std::uint64_t missed_deadlines = 0;  // wake-ups after the following deadline
    std::uint64_t plan_switches = 0;     // switches to a plan handed over
    std::uint64_t faded_switches = 0;    // switches whose offset was faded (switch_blend_s > 0)
    // The most a faded switch added to a joint's position: max_j |Δq_j| + (4/27) T |Δv_j|.
    double largest_switch_offset_rad = 0.0;
    std::uint64_t executing_plan_id = 0;
    double motion_time_s = 0.0;  // of the last cycle
    Stage stage = Stage::waiting;
    bool realtime = false;  // SCHED_FIFO was granted
  };

  // Throws std::invalid_argument on a non-positive period, an empty hold posture or a negative
  // blend or switch blend.
  ReferenceSampler(SamplerConfig config, ReferencePort& port);
  ~ReferenceSampler();  // stops the thread
  ReferenceSampler(const ReferenceSampler&) = delete;
  ReferenceSampler& operator=(const ReferenceSampler&) = delete;

  // Producer side (any one thread): the plan takes over at the first sample boundary at or after
  // its start. Its robot joints must be the sampler's (hold_rad's size; checked here, false when
  // not); false as well when 16 plans wait to be taken from the ring. True when handed.
  [[nodiscard]] bool hand_over(ExecutablePlan& plan) noexcept;

  // Starts the thread (set-up: may throw std::system_error). The cycles then run until stop().
  void start();
  void stop();
  bool running() const { return thread_.joinable(); }
  bool realtime() const { return realtime_.load(std::memory_order_relaxed); }

  // One sample boundary: the cycle of servo period `period_index` (increasing from call to call).
  // The thread calls it after each wake-up; a test may call it directly instead of start().
  // Allocation-free; never throws.
  void cycle(std::int64_t period_index) noexcept;

  Counters counters() const;  // any thread
  // How long cycle() took (evaluation and publish), recorded by the thread.
  rt::LatencyHistogram::Summary cycle_time() const { return cycle_time_.summary(); }

 private:
  void run() noexcept;
  // What the executing plan publishes at motion time t, the switch fade included (not the first
  // plan's blend): into q, v, tau.
  void evaluate(const ExecutablePlan& plan, const planner::PlanSample& s, double t_s,
                std::vector<double>& q, std::vector<double>& v, std::vector<double>& tau) noexcept;

  SamplerConfig config_;
  ReferencePort& port_;
  rt::SpscRing<ExecutablePlan*, 16> incoming_;
  ExecutablePlan* executing_ = nullptr;
  // Handed over, waiting for motion time to reach their starts (in the order they arrived).
  std::array<ExecutablePlan*, 16> pending_{};
  std::size_t pending_count_ = 0;
  std::int64_t first_cycle_ = 0;  // cycle in which the first plan was taken
  double origin_s_ = 0.0;         // motion time of first_cycle_
  std::int64_t last_cycle_ = -1;
  std::vector<double> q_, v_, tau_;
  // The switch fade: the offsets at its start and the motion time it started; active while
  // t < fade_start_s_ + switch_blend_s. old_q_, old_v_, old_tau_: the old plan's output at a
  // switch.
  std::vector<double> fade_dq_, fade_dv_, fade_dtau_, old_q_, old_v_, old_tau_;
  double fade_start_s_ = 0.0;
  bool fading_ = false;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> realtime_{false};
  std::atomic<std::uint64_t> cycles_{0}, skipped_{0}, missed_{0}, switches_{0}, faded_{0},
      plan_id_{0};
  std::atomic<double> largest_offset_{0.0};
  std::atomic<double> motion_time_s_{0.0};
  std::atomic<Stage> stage_{Stage::waiting};
  rt::LatencyHistogram cycle_time_;
};

}  // namespace mcpc::mpc
