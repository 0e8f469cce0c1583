#include "mcpc/mpc/reference_sampler.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/periodic_timer.hpp"
#include "mcpc/rt/thread.hpp"

namespace mcpc::mpc {

ExecutablePlan::ExecutablePlan(planner::Plan plan, const planner::Scenario& scenario,
                               std::uint64_t id, double start_s,
                               const std::vector<std::string>& robot_joints)
    : plan_(std::move(plan)), sampler_(plan_, scenario), id_(id), start_s_(start_s) {
  if (id == 0) throw std::runtime_error("plan id 0 is reserved for 'no plan'");
  const std::vector<std::string>& names = plan_.coordinate_names;
  for (const std::string& joint : robot_joints) {
    const auto found = std::find(names.begin() + 6, names.end(), joint);
    if (found == names.end()) {
      throw std::runtime_error("plan of scenario '" + plan_.scenario_name +
                               "' has no coordinate for the robot's joint " + joint +
                               " (the plan's robot is " + plan_.robot + ")");
    }
    coordinate_of_joint_.push_back(static_cast<int>(found - names.begin()));
  }
}

const char* to_string(Stage stage) {
  switch (stage) {
    case Stage::waiting:
      return "waiting";
    case Stage::blending:
      return "blending";
    case Stage::plan:
      return "plan";
    case Stage::holding:
      return "holding";
  }
  return "unknown";
}

ReferenceSampler::ReferenceSampler(SamplerConfig config, ReferencePort& port)
    : config_(std::move(config)), port_(port) {
  if (config_.period_ns <= 0) throw std::invalid_argument("sampler: the period must be positive");
  if (config_.hold_rad.empty()) throw std::invalid_argument("sampler: no hold posture (0 joints)");
  if (!(config_.blend_s >= 0.0)) throw std::invalid_argument("sampler: blend_s must be >= 0");
  if (!(config_.switch_blend_s >= 0.0))
    throw std::invalid_argument("sampler: switch_blend_s must be >= 0");
  q_ = config_.hold_rad;
  v_.assign(q_.size(), 0.0);
  tau_.assign(q_.size(), 0.0);
  for (std::vector<double>* buffer :
       {&fade_dq_, &fade_dv_, &fade_dtau_, &old_q_, &old_v_, &old_tau_})
    buffer->assign(q_.size(), 0.0);
}

ReferenceSampler::~ReferenceSampler() {
  stop();
}

bool ReferenceSampler::hand_over(ExecutablePlan& plan) noexcept {
  if (plan.coordinate_of_joint().size() != q_.size()) return false;
  return incoming_.push(&plan);
}

void ReferenceSampler::cycle(std::int64_t period_index) noexcept {
  if (last_cycle_ >= 0 && period_index > last_cycle_ + 1) {
    skipped_.fetch_add(static_cast<std::uint64_t>(period_index - last_cycle_ - 1),
                       std::memory_order_relaxed);
  }
  last_cycle_ = period_index;
  const double dt_s = static_cast<double>(config_.period_ns) * 1e-9;

  // The sample boundary: the only place where the executing plan changes. A plan handed over
  // before its start (a window that starts ahead of the state it was planned from) waits until
  // motion time reaches its start; the executing plan goes on until then. A plan supersedes the
  // waiting ones that start at or after its own start (planned later, it covers their time); the
  // earlier ones still take over in turn (it was planned along them).
  while (const std::optional<ExecutablePlan*> arrived = incoming_.pop()) {
    ExecutablePlan* plan = *arrived;
    if (plan == nullptr) continue;
    while (pending_count_ > 0 && pending_[pending_count_ - 1]->start_s() >= plan->start_s())
      --pending_count_;
    if (pending_count_ < pending_.size()) pending_[pending_count_++] = plan;
  }
  if (pending_count_ > 0) {
    std::size_t taken = 0;
    if (executing_ == nullptr) {
      first_cycle_ = period_index;
      origin_s_ = pending_[0]->start_s() - config_.blend_s;
      taken = 1;
    }
    const double t_now = origin_s_ + static_cast<double>(period_index - first_cycle_) * dt_s;
    while (taken < pending_count_ && t_now >= pending_[taken]->start_s() - 1e-9) ++taken;
    if (taken > 0) {
      ExecutablePlan* const previous = executing_;
      executing_ = pending_[taken - 1];
      if (previous != nullptr && config_.switch_blend_s > 0.0 &&
          t_now >= origin_s_ + config_.blend_s) {
        // The offset between what the old plan (its fade included) would publish now and the
        // new plan's sample, faded out from here on.
        evaluate(*previous, previous->sample_at(t_now), t_now, old_q_, old_v_, old_tau_);
        const planner::PlanSample& s = executing_->sample_at(t_now);
        const std::vector<int>& coordinate = executing_->coordinate_of_joint();
        double largest = 0.0;
        for (std::size_t j = 0; j < q_.size(); ++j) {
          fade_dq_[j] = old_q_[j] - s.x(coordinate[j]);
          fade_dv_[j] = old_v_[j] - s.dx(coordinate[j]);
          fade_dtau_[j] = old_tau_[j] - (s.forces_ok ? s.tau(coordinate[j] - 6) : 0.0);
          // The most the fade adds to the position: |Δq| + max h10 · T |Δv| (max h10 = 4/27).
          largest = std::max(largest, std::abs(fade_dq_[j]) + 4.0 / 27.0 * config_.switch_blend_s *
                                                                  std::abs(fade_dv_[j]));
        }
        fade_start_s_ = t_now;
        fading_ = true;
        faded_.fetch_add(1, std::memory_order_relaxed);
        if (largest > largest_offset_.load(std::memory_order_relaxed))
          largest_offset_.store(largest, std::memory_order_relaxed);
      } else {
        fading_ = false;
      }
      std::copy(pending_.begin() + static_cast<std::ptrdiff_t>(taken),
                pending_.begin() + static_cast<std::ptrdiff_t>(pending_count_), pending_.begin());
      pending_count_ -= taken;
      switches_.fetch_add(1, std::memory_order_relaxed);
      plan_id_.store(executing_->id(), std::memory_order_relaxed);
    }
  }

  SamplerOutput out;
  out.cycle = period_index;
  if (executing_ == nullptr) {
    std::fill(v_.begin(), v_.end(), 0.0);
    std::fill(tau_.begin(), tau_.end(), 0.0);
    out.stage = Stage::waiting;
  } else {
    const double t_s = origin_s_ + static_cast<double>(period_index - first_cycle_) * dt_s;
    const planner::PlanSample& s = executing_->sample_at(t_s);
    const std::vector<int>& coordinate = executing_->coordinate_of_joint();
    out.t_s = t_s;
    out.plan_id = executing_->id();
    out.planned = &s;
    for (std::size_t c = 0; c < s.contacts.size() && c < 32; ++c)
      if (s.contacts[c].active) out.active_contacts |= std::uint32_t{1} << c;
    const double first_start_s = origin_s_ + config_.blend_s;
    if (t_s < first_start_s && config_.blend_s > 0.0) {
      // Cosine blend from the hold posture to the plan's first sample: s(u) = (1 − cos πu) / 2,
      // u = (t − t_0 + blend) / blend, so the velocity starts and ends at 0.
      const double u =
          std::clamp((t_s - first_start_s + config_.blend_s) / config_.blend_s, 0.0, 1.0);
      const double blend = 0.5 - 0.5 * std::cos(std::numbers::pi * u);
      const double blend_rate =
          0.5 * std::numbers::pi * std::sin(std::numbers::pi * u) / config_.blend_s;
      for (std::size_t j = 0; j < q_.size(); ++j) {
        const double target = s.x(coordinate[j]);
        q_[j] = config_.hold_rad[j] + blend * (target - config_.hold_rad[j]);
        v_[j] = blend_rate * (target - config_.hold_rad[j]);
        tau_[j] = s.forces_ok ? blend * s.tau(coordinate[j] - 6) : 0.0;
      }
      out.stage = Stage::blending;
      // The blend is no plan's: plan id 0, so that the robot side's motion time (docs/bridge.md:
      // from the first reference of a plan) starts with the plan's own t = 0, as pushes expect.
      out.plan_id = 0;
    } else {
      evaluate(*executing_, s, t_s, q_, v_, tau_);
      out.stage = t_s >= executing_->end_s() ? Stage::holding : Stage::plan;
    }
  }
  out.position_rad = q_;
  out.velocity_rad_s = v_;
  out.torque_ff_nm = tau_;
  port_.publish(out);
  cycles_.fetch_add(1, std::memory_order_relaxed);
  motion_time_s_.store(out.t_s, std::memory_order_relaxed);
  stage_.store(out.stage, std::memory_order_relaxed);
}

void ReferenceSampler::evaluate(const ExecutablePlan& plan, const planner::PlanSample& s,
                                double t_s, std::vector<double>& q, std::vector<double>& v,
                                std::vector<double>& tau) noexcept {
  const std::vector<int>& coordinate = plan.coordinate_of_joint();
  for (std::size_t j = 0; j < q.size(); ++j) {
    q[j] = s.x(coordinate[j]);
    v[j] = s.dx(coordinate[j]);
    tau[j] = s.forces_ok ? s.tau(coordinate[j] - 6) : 0.0;
  }
  if (!fading_) return;
  const double T = config_.switch_blend_s;
  const double u = (t_s - fade_start_s_) / T;
  if (u >= 1.0) {
    fading_ = false;
    return;
  }
  // Cubic Hermite: h00 = 2u³ − 3u² + 1, h10 = u³ − 2u² + u, and their derivatives in u.
  const double u2 = u * u, u3 = u2 * u;
  const double h00 = 2.0 * u3 - 3.0 * u2 + 1.0, h10 = u3 - 2.0 * u2 + u;
  const double dh00 = 6.0 * u2 - 6.0 * u, dh10 = 3.0 * u2 - 4.0 * u + 1.0;
  for (std::size_t j = 0; j < q.size(); ++j) {
    q[j] += h00 * fade_dq_[j] + h10 * T * fade_dv_[j];
    v[j] += dh00 * fade_dq_[j] / T + dh10 * fade_dv_[j];
    tau[j] += h00 * fade_dtau_[j];
  }
}

void ReferenceSampler::start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  thread_ = std::thread([this] { run(); });
}

void ReferenceSampler::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void ReferenceSampler::run() noexcept {
  if (config_.realtime_priority > 0) {
    realtime_.store(rt::set_fifo_priority(pthread_self(), config_.realtime_priority));
  }
  rt::PeriodicTimer timer(config_.period_ns);
  if (config_.phase_ns >= 0) {
    // The first deadline (one period after start()) at the next time ≡ phase (mod period).
    const std::int64_t now = rt::monotonic_ns();
    const std::int64_t p = config_.period_ns;
    const std::int64_t offset = ((config_.phase_ns - now) % p + p) % p;
    rt::sleep_until_ns(now + offset);
  }
  // start() puts the schedule's origin at now: cycle k runs at the deadline origin + k * period.
  timer.start();
  const std::int64_t origin_ns = timer.deadline_ns();
  while (!stop_.load(std::memory_order_relaxed)) {
    if (!timer.wait()) missed_.fetch_add(1, std::memory_order_relaxed);
    const std::int64_t begin_ns = rt::monotonic_ns();
    const std::int64_t index = (timer.deadline_ns() - origin_ns) / config_.period_ns;
    cycle(index);
    cycle_time_.record(rt::monotonic_ns() - begin_ns);
  }
}

ReferenceSampler::Counters ReferenceSampler::counters() const {
  Counters c;
  c.cycles = cycles_.load(std::memory_order_relaxed);
  c.skipped_periods = skipped_.load(std::memory_order_relaxed);
  c.missed_deadlines = missed_.load(std::memory_order_relaxed);
  c.plan_switches = switches_.load(std::memory_order_relaxed);
  c.faded_switches = faded_.load(std::memory_order_relaxed);
  c.largest_switch_offset_rad = largest_offset_.load(std::memory_order_relaxed);
  c.executing_plan_id = plan_id_.load(std::memory_order_relaxed);
  c.motion_time_s = motion_time_s_.load(std::memory_order_relaxed);
  c.stage = stage_.load(std::memory_order_relaxed);
  c.realtime = realtime_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace mcpc::mpc
