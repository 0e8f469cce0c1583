// The reference sampler: its references are the plan's own samples (bit for bit against an
// independent planner::PlanSampler at the sample times), a plan handed over switches only at a
// sample boundary (also with a producer thread handing plans over while the thread runs), periods
// in which a stalled sampler published nothing are counted as stream gaps, and the cycle allocates
// nothing (called directly and on the sampler's own thread).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "mcpc/mpc/reference_sampler.hpp"
#include "mcpc/planner/sampler.hpp"
#include "plan_test_support.hpp"

namespace mcpc::mpc {
namespace {

using planner::Plan;
using planner::PlanSampler;
using planner::Scenario;

// The two-phase standing scenario with every joint's control points moved by a seeded random
// offset (up to ±0.05 rad), so positions, velocities and torques all vary along the plan.
Plan moving_plan(const Scenario& s, unsigned seed) {
  Plan plan = planner::test::static_plan(s, 0.6);
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> offset(-0.05, 0.05);
  for (auto& phase : plan.phases)
    for (Eigen::Index r = 6; r < phase.control_points.rows(); ++r)
      for (Eigen::Index c = 0; c < phase.control_points.cols(); ++c)
        phase.control_points(r, c) += offset(random);
  planner::test::apply_continuity(plan);
  return plan;
}

// The robot's joints in an order other than the model's (reversed), as a bridge may list them.
std::vector<std::string> robot_joints(const Scenario& s) {
  std::vector<std::string> names = s.robot.model.joint_names();
  std::reverse(names.begin(), names.end());
  return names;
}

// Records every published reference into buffers sized beforehand.
class RecordingPort final : public ReferencePort {
 public:
  RecordingPort(std::size_t joints, std::size_t capacity)
      : joints_(joints),
        capacity_(capacity),
        q_(joints * capacity),
        v_(q_.size()),
        tau_(q_.size()),
        t_(capacity),
        id_(capacity),
        stage_(capacity),
        cycle_(capacity) {}

  void publish(const SamplerOutput& out) noexcept override {
    if (count_alloc_) {
      if (!counting_) {
        testing::count_allocations_on_this_thread(true);
        counting_ = true;
        first_count_ = testing::counted_allocations();
      }
      last_count_ = testing::counted_allocations();
    }
    if (stall_at_ >= 0 && out.cycle == stall_at_)
      std::this_thread::sleep_for(std::chrono::milliseconds(stall_ms_));
    const std::size_t r = size_.load(std::memory_order_relaxed);
    if (r >= capacity_) return;
    std::copy(out.position_rad.begin(), out.position_rad.end(), q_.begin() + r * joints_);
    std::copy(out.velocity_rad_s.begin(), out.velocity_rad_s.end(), v_.begin() + r * joints_);
    std::copy(out.torque_ff_nm.begin(), out.torque_ff_nm.end(), tau_.begin() + r * joints_);
    t_[r] = out.t_s;
    id_[r] = out.plan_id;
    stage_[r] = out.stage;
    cycle_[r] = out.cycle;
    size_.store(r + 1, std::memory_order_release);
  }
  void stop_counting() {
    if (counting_) testing::count_allocations_on_this_thread(false);
  }

  std::size_t size() const { return size_.load(std::memory_order_acquire); }
  double q(std::size_t r, std::size_t j) const { return q_[r * joints_ + j]; }
  double v(std::size_t r, std::size_t j) const { return v_[r * joints_ + j]; }
  double tau(std::size_t r, std::size_t j) const { return tau_[r * joints_ + j]; }
  double t(std::size_t r) const { return t_[r]; }
  std::uint64_t id(std::size_t r) const { return id_[r]; }
  Stage stage(std::size_t r) const { return stage_[r]; }
  std::int64_t cycle(std::size_t r) const { return cycle_[r]; }

  bool count_alloc_ = false;  // count on the publishing thread from its first call
  std::int64_t stall_at_ = -1;
  int stall_ms_ = 0;
  std::uint64_t first_count_ = 0, last_count_ = 0;

 private:
  std::size_t joints_, capacity_;
  std::vector<double> q_, v_, tau_, t_;
  std::vector<std::uint64_t> id_;
  std::vector<Stage> stage_;
  std::vector<std::int64_t> cycle_;
  std::atomic<std::size_t> size_{0};
  bool counting_ = false;
};

class ReferenceSamplerTest : public ::testing::Test {
 protected:
  ReferenceSamplerTest()
      : scenario(planner::test::standing_scenario(true)),
        joints(robot_joints(scenario)),
        plan_a(moving_plan(scenario, 1)),
        plan_b(moving_plan(scenario, 2)),
        reference_a(plan_a, scenario),
        reference_b(plan_b, scenario) {}

  SamplerConfig config(double blend_s, std::int64_t period_ns = 5'000'000) const {
    SamplerConfig c;
    c.period_ns = period_ns;
    c.blend_s = blend_s;
    c.hold_rad.assign(joints.size(), 0.0);
    for (std::size_t j = 0; j < joints.size(); ++j)
      c.hold_rad[j] = scenario.robot.half_sitting(scenario.robot.model.joint_index(joints[j]));
    return c;
  }

  // Row `r` of `port` equals `reference` sampled at the row's time, bit for bit.
  void expect_exact(const RecordingPort& port, std::size_t r, PlanSampler& reference,
                    const ExecutablePlan& plan) {
    const planner::PlanSample& s = reference.sample(port.t(r) - plan.start_s());
    ASSERT_TRUE(s.forces_ok);
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const int x = plan.coordinate_of_joint()[j];
      ASSERT_EQ(port.q(r, j), s.x(x)) << "row " << r << " joint " << joints[j];
      ASSERT_EQ(port.v(r, j), s.dx(x)) << "row " << r << " joint " << joints[j];
      ASSERT_EQ(port.tau(r, j), s.tau(x - 6)) << "row " << r << " joint " << joints[j];
    }
  }

  Scenario scenario;
  std::vector<std::string> joints;
  Plan plan_a, plan_b;
  PlanSampler reference_a, reference_b;
};

TEST_F(ReferenceSamplerTest, PublishesThePlanExactlyAtTheSampleTimes) {
  ExecutablePlan plan(plan_a, scenario, 7, 0.0, joints);
  RecordingPort port(joints.size(), 400);
  ReferenceSampler sampler(config(0.0), port);
  ASSERT_TRUE(sampler.hand_over(plan));
  const std::int64_t cycles = static_cast<std::int64_t>(plan.end_s() / 0.005) + 20;
  for (std::int64_t k = 0; k < cycles; ++k) sampler.cycle(k);
  ASSERT_EQ(port.size(), static_cast<std::size_t>(cycles));
  for (std::size_t r = 0; r < port.size(); ++r) {
    EXPECT_DOUBLE_EQ(port.t(r), 0.005 * static_cast<double>(r));
    EXPECT_EQ(port.id(r), 7u);
    expect_exact(port, r, reference_a, plan);
    EXPECT_EQ(port.stage(r), port.t(r) >= plan.end_s() ? Stage::holding : Stage::plan);
  }
  // The plan really moves: its joints' velocities are not all zero.
  double speed = 0.0;
  for (std::size_t r = 0; r < port.size(); ++r) speed = std::max(speed, std::abs(port.v(r, 3)));
  EXPECT_GT(speed, 1e-3);
}

TEST_F(ReferenceSamplerTest, BlendsFromTheHoldPostureToTheFirstSample) {
  ExecutablePlan plan(plan_a, scenario, 1, 0.0, joints);
  RecordingPort port(joints.size(), 400);
  SamplerConfig c = config(0.5);
  for (double& q : c.hold_rad) q += 0.02;  // the robot settled a little away from the plan
  ReferenceSampler sampler(c, port);
  ASSERT_TRUE(sampler.hand_over(plan));
  for (std::int64_t k = 0; k <= 100; ++k) sampler.cycle(k);
  EXPECT_DOUBLE_EQ(port.t(0), -0.5);
  EXPECT_EQ(port.stage(0), Stage::blending);
  EXPECT_EQ(port.id(0), 0u);  // the blend is no plan's
  EXPECT_EQ(port.id(99), 0u);
  EXPECT_EQ(port.id(100), 1u);
  const planner::PlanSample& first = reference_a.sample(0.0);
  for (std::size_t j = 0; j < joints.size(); ++j) {
    EXPECT_EQ(port.q(0, j), c.hold_rad[j]);
    EXPECT_EQ(port.v(0, j), 0.0);
    EXPECT_EQ(port.tau(0, j), 0.0);
  }
  // Row 100 is motion time 0: the plan itself.
  EXPECT_NEAR(port.t(100), 0.0, 1e-12);
  EXPECT_EQ(port.stage(100), Stage::plan);
  expect_exact(port, 100, reference_a, plan);
  // Halfway, halfway there.
  const int x0 = plan.coordinate_of_joint()[0];
  EXPECT_NEAR(port.q(50, 0), 0.5 * (c.hold_rad[0] + first.x(x0)), 1e-12);
}

TEST_F(ReferenceSamplerTest, SwitchesPlansOnlyAtASampleBoundary) {
  ExecutablePlan a(plan_a, scenario, 1, 0.0, joints);
  ExecutablePlan b(plan_b, scenario, 2, 0.0, joints);
  RecordingPort port(joints.size(), 64);
  ReferenceSampler sampler(config(0.0), port);
  ASSERT_TRUE(sampler.hand_over(a));
  for (std::int64_t k = 0; k < 10; ++k) sampler.cycle(k);
  ASSERT_TRUE(sampler.hand_over(b));
  EXPECT_EQ(sampler.counters().executing_plan_id, 1u);  // not before the next boundary
  for (std::int64_t k = 10; k < 20; ++k) sampler.cycle(k);
  for (std::size_t r = 0; r < 20; ++r) {
    EXPECT_EQ(port.id(r), r < 10 ? 1u : 2u) << "row " << r;
    if (r < 10) {
      expect_exact(port, r, reference_a, a);
    } else {
      expect_exact(port, r, reference_b, b);
    }
  }
  EXPECT_EQ(sampler.counters().plan_switches, 2u);
}

// With a switch blend the reference is continuous across a switch: at the switch it is the old
// plan's, the offset to the new plan fades out along the Hermite curve, and after the blend the
// new plan is published exactly. Without it the same switch steps the reference.
TEST_F(ReferenceSamplerTest, ASwitchBlendFadesTheOffsetBetweenThePlans) {
  ExecutablePlan a(plan_a, scenario, 1, 0.0, joints);
  ExecutablePlan b(plan_b, scenario, 2, 0.0, joints);
  RecordingPort port(joints.size(), 64);
  SamplerConfig c = config(0.0);
  c.switch_blend_s = 0.05;  // 10 periods
  ReferenceSampler sampler(c, port);
  ASSERT_TRUE(sampler.hand_over(a));
  for (std::int64_t k = 0; k < 10; ++k) sampler.cycle(k);
  ASSERT_TRUE(sampler.hand_over(b));
  for (std::int64_t k = 10; k < 40; ++k) sampler.cycle(k);
  ASSERT_EQ(port.size(), 40u);
  EXPECT_EQ(sampler.counters().faded_switches, 1u);  // the first plan's take-over is no switch

  // The offsets at the switch (t0 = 0.05 s), from independent samplers of the two plans.
  const double t0 = port.t(10), T = c.switch_blend_s;
  std::vector<double> dq(joints.size()), dv(joints.size());
  double largest = 0.0, step_without = 0.0;
  {
    const planner::PlanSample& sa = reference_a.sample(t0);
    std::vector<double> qa(joints.size()), va(joints.size());
    for (std::size_t j = 0; j < joints.size(); ++j) {
      qa[j] = sa.x(a.coordinate_of_joint()[j]);
      va[j] = sa.dx(a.coordinate_of_joint()[j]);
    }
    const planner::PlanSample& sb = reference_b.sample(t0);
    for (std::size_t j = 0; j < joints.size(); ++j) {
      dq[j] = qa[j] - sb.x(b.coordinate_of_joint()[j]);
      dv[j] = va[j] - sb.dx(b.coordinate_of_joint()[j]);
      largest = std::max(largest, std::abs(dq[j]) + 4.0 / 27.0 * T * std::abs(dv[j]));
      step_without =
          std::max(step_without, std::abs(sb.x(b.coordinate_of_joint()[j]) - port.q(9, j)));
    }
  }
  ASSERT_GT(largest, 0.01);  // the two seeded plans differ: a switch without the blend steps
  EXPECT_DOUBLE_EQ(sampler.counters().largest_switch_offset_rad, largest);
  double step_with = 0.0;
  for (std::size_t r = 10; r < 40; ++r) {
    const double u = (port.t(r) - t0) / T;
    const planner::PlanSample& sb = reference_b.sample(port.t(r));
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const int x = b.coordinate_of_joint()[j];
      if (u >= 1.0) {  // after the blend: the new plan exactly
        ASSERT_EQ(port.q(r, j), sb.x(x)) << "row " << r;
        ASSERT_EQ(port.v(r, j), sb.dx(x)) << "row " << r;
        continue;
      }
      const double h00 = 2 * u * u * u - 3 * u * u + 1, h10 = u * u * u - 2 * u * u + u;
      const double dh00 = 6 * u * u - 6 * u, dh10 = 3 * u * u - 4 * u + 1;
      EXPECT_NEAR(port.q(r, j), sb.x(x) + h00 * dq[j] + h10 * T * dv[j], 1e-12) << "row " << r;
      EXPECT_NEAR(port.v(r, j), sb.dx(x) + dh00 * dq[j] / T + dh10 * dv[j], 1e-9) << "row " << r;
    }
    if (r == 10) {  // at the switch: the old plan's reference
      const planner::PlanSample& sa = reference_a.sample(t0);
      for (std::size_t j = 0; j < joints.size(); ++j)
        EXPECT_NEAR(port.q(r, j), sa.x(a.coordinate_of_joint()[j]), 1e-12) << "joint " << j;
    }
  }
  // Continuity: the largest change between consecutive periods stays of the order of the
  // motion's own (velocity × period), far below the switch's step without the blend.
  for (std::size_t r = 1; r < 40; ++r)
    for (std::size_t j = 0; j < joints.size(); ++j)
      step_with = std::max(step_with, std::abs(port.q(r, j) - port.q(r - 1, j)));
  EXPECT_LT(step_with, 0.5 * step_without) << "step " << step_with << " without " << step_without;
  EXPECT_THROW(
      [&] {
        SamplerConfig bad = config(0.0);
        bad.switch_blend_s = -1.0;
        ReferenceSampler refused(bad, port);
      }(),
      std::invalid_argument);
}

// A window that starts ahead of the state it was planned from (the preview controller's t + δ)
// is handed over early: it waits, the executing plan going on, until motion time reaches its
// start, and takes over at that sample boundary.
TEST_F(ReferenceSamplerTest, APlanHandedOverBeforeItsStartWaitsForIt) {
  ExecutablePlan a(plan_a, scenario, 1, 0.0, joints);
  ExecutablePlan b(plan_b, scenario, 2, 0.05, joints);  // starts at the 10th period (5 ms)
  RecordingPort port(joints.size(), 64);
  ReferenceSampler sampler(config(0.0), port);
  ASSERT_TRUE(sampler.hand_over(a));
  for (std::int64_t k = 0; k < 3; ++k) sampler.cycle(k);
  ASSERT_TRUE(sampler.hand_over(b));
  for (std::int64_t k = 3; k < 20; ++k) {
    sampler.cycle(k);
    EXPECT_EQ(sampler.counters().executing_plan_id, k < 10 ? 1u : 2u) << "cycle " << k;
  }
  for (std::size_t r = 0; r < 20; ++r) {
    ASSERT_EQ(port.id(r), r < 10 ? 1u : 2u) << "row " << r;
    if (r < 10) {
      expect_exact(port, r, reference_a, a);
    } else {
      expect_exact(port, r, reference_b, b);
    }
  }
  EXPECT_EQ(sampler.counters().plan_switches, 2u);
}

// The preview controller hands windows over ahead of their starts, each planned along the one
// before: every one takes over at its own start, in turn; a later plan that starts earlier than a
// waiting one supersedes it.
TEST_F(ReferenceSamplerTest, WaitingPlansTakeOverInTurnAndALaterOneSupersedesThoseAfterIt) {
  ExecutablePlan a(plan_a, scenario, 1, 0.0, joints);
  ExecutablePlan b(plan_b, scenario, 2, 0.05, joints);   // period 10
  ExecutablePlan c(plan_a, scenario, 3, 0.075, joints);  // period 15
  ExecutablePlan d(plan_b, scenario, 4, 0.1, joints);    // period 20, superseded by e
  ExecutablePlan e(plan_a, scenario, 5, 0.09, joints);   // period 18
  RecordingPort port(joints.size(), 64);
  ReferenceSampler sampler(config(0.0), port);
  ASSERT_TRUE(sampler.hand_over(a));
  sampler.cycle(0);
  ASSERT_TRUE(sampler.hand_over(b));
  ASSERT_TRUE(sampler.hand_over(c));
  ASSERT_TRUE(sampler.hand_over(d));
  for (std::int64_t k = 1; k < 5; ++k) sampler.cycle(k);
  ASSERT_TRUE(sampler.hand_over(e));
  for (std::int64_t k = 5; k < 25; ++k) sampler.cycle(k);
  for (std::size_t r = 0; r < 25; ++r) {
    const std::uint64_t expected = r < 10 ? 1u : r < 15 ? 2u : r < 18 ? 3u : 5u;
    ASSERT_EQ(port.id(r), expected) << "row " << r;
  }
  expect_exact(port, 12, reference_b, b);
  expect_exact(port, 16, reference_a, c);
  expect_exact(port, 20, reference_a, e);
  EXPECT_EQ(sampler.counters().plan_switches, 4u);
}

TEST_F(ReferenceSamplerTest, EveryReferenceComesFromOnePlanWhilePlansArriveConcurrently) {
  ExecutablePlan a(plan_a, scenario, 1, 0.0, joints);
  ExecutablePlan b(plan_b, scenario, 2, 0.0, joints);
  RecordingPort port(joints.size(), 2000);
  ReferenceSampler sampler(config(0.0, 1'000'000), port);  // 1 ms: many boundaries
  ASSERT_TRUE(sampler.hand_over(a));
  sampler.start();
  std::thread producer([&] {
    for (int i = 0; i < 300 && port.size() < 1500; ++i) {
      std::this_thread::sleep_for(std::chrono::microseconds(1700));
      static_cast<void>(sampler.hand_over(i % 2 == 0 ? b : a));
    }
  });
  producer.join();
  sampler.stop();
  ASSERT_GT(port.size(), 100u);
  std::size_t switches = 0;
  for (std::size_t r = 0; r < port.size(); ++r) {
    ASSERT_TRUE(port.id(r) == 1u || port.id(r) == 2u);
    if (r > 0 && port.id(r) != port.id(r - 1)) ++switches;
    if (port.id(r) == 1u) {
      expect_exact(port, r, reference_a, a);
    } else {
      expect_exact(port, r, reference_b, b);
    }
  }
  EXPECT_GT(switches, 10u);
}

TEST_F(ReferenceSamplerTest, CountsTheSkippedPeriodsOfAStalledSamplerAsStreamGaps) {
  ExecutablePlan plan(plan_a, scenario, 1, 0.0, joints);
  {
    RecordingPort port(joints.size(), 64);
    ReferenceSampler sampler(config(0.0), port);
    ASSERT_TRUE(sampler.hand_over(plan));
    for (const std::int64_t k : {0, 1, 2, 6, 7, 9}) sampler.cycle(k);
    EXPECT_EQ(sampler.counters().skipped_periods, 4u);  // periods 3, 4, 5 and 8
    EXPECT_EQ(sampler.counters().cycles, 6u);
    // Motion time follows the periods, not the cycles: row 3 is period 6.
    EXPECT_DOUBLE_EQ(port.t(3), 0.030);
  }
  // On the thread: one cycle that stalls 30 ms (6 periods of 5 ms) leaves at least 4 periods
  // without a reference.
  RecordingPort port(joints.size(), 400);
  port.stall_at_ = 20;
  port.stall_ms_ = 30;
  ReferenceSampler sampler(config(0.0), port);
  ASSERT_TRUE(sampler.hand_over(plan));
  sampler.start();
  while (port.size() < 40) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  sampler.stop();
  const ReferenceSampler::Counters c = sampler.counters();
  EXPECT_GE(c.skipped_periods, 4u);
  EXPECT_GE(c.missed_deadlines, 1u);
  std::uint64_t gaps = 0;
  for (std::size_t r = 1; r < port.size(); ++r)
    gaps += static_cast<std::uint64_t>(port.cycle(r) - port.cycle(r - 1) - 1);
  EXPECT_EQ(gaps, c.skipped_periods);
}

TEST_F(ReferenceSamplerTest, TheCycleAllocatesNothing) {
  MCPC_SKIP_WITHOUT_ALLOCATION_COUNTING();
  ExecutablePlan a(plan_a, scenario, 1, 0.0, joints);
  ExecutablePlan b(plan_b, scenario, 2, 0.0, joints);
  RecordingPort port(joints.size(), 1000);
  SamplerConfig faded = config(0.1);
  faded.switch_blend_s = 0.02;  // the switches' fade too
  ReferenceSampler sampler(faded, port);
  ASSERT_TRUE(sampler.hand_over(a));
  sampler.cycle(0);
  std::uint64_t allocations = 0;
  {
    testing::CountAllocations count;
    for (std::int64_t k = 1; k < 400; ++k) {
      if (k % 50 == 0) static_cast<void>(sampler.hand_over(k % 100 == 0 ? a : b));
      sampler.cycle(k);
    }
    allocations = count.allocations();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(sampler.counters().faded_switches, 0u);

  // The thread's own loop (timer, cycle, histogram) between its first and its last publish.
  RecordingPort threaded(joints.size(), 1000);
  threaded.count_alloc_ = true;
  ReferenceSampler on_thread(config(0.1, 1'000'000), threaded);
  ASSERT_TRUE(on_thread.hand_over(a));
  on_thread.start();
  while (threaded.size() < 200) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  on_thread.stop();
  EXPECT_EQ(threaded.last_count_ - threaded.first_count_, 0u);
}

TEST_F(ReferenceSamplerTest, RefusesAPlanWithoutTheRobotsJoints) {
  std::vector<std::string> wrong = joints;
  wrong.push_back("NO_SUCH_JOINT");
  EXPECT_THROW(
      {
        try {
          ExecutablePlan plan(plan_a, scenario, 1, 0.0, wrong);
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("NO_SUCH_JOINT"), std::string::npos) << e.what();
          throw;
        }
      },
      std::runtime_error);
  ExecutablePlan fewer(plan_a, scenario, 1, 0.0,
                       std::vector<std::string>(joints.begin(), joints.end() - 1));
  RecordingPort port(joints.size(), 4);
  ReferenceSampler sampler(config(0.0), port);
  EXPECT_FALSE(sampler.hand_over(fewer));  // 1 joint short of the sampler's
  EXPECT_THROW(ReferenceSampler(SamplerConfig{}, port), std::invalid_argument);
}

}  // namespace
}  // namespace mcpc::mpc
