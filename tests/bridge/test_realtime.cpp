// The hand-over primitives and the reference validator, in one process without DDS traffic.
#include <gtest/gtest.h>

#include <sched.h>
#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "mcpc/bridge/realtime.hpp"
#include "mcpc/bridge/reference_validator.hpp"
#include "mcpc/hardware/realtime.hpp"

namespace mcpc::bridge {
namespace {

struct Pair {
  std::uint64_t a = 0;
  std::uint64_t b = 0;  // always equal to a when consistent
};

TEST(LatestSlot, TakesOnlyFreshValuesAndCountsSuperseded) {
  LatestSlot<int> slot(0);
  EXPECT_FALSE(slot.take());
  slot.back() = 1;
  EXPECT_FALSE(slot.publish());
  slot.back() = 2;
  EXPECT_TRUE(slot.publish());  // 1 was never taken
  ASSERT_TRUE(slot.take());
  EXPECT_EQ(slot.front(), 2);
  EXPECT_FALSE(slot.take());
  EXPECT_EQ(slot.front(), 2);
}

// A producer and a consumer hammer the slot; the consumer must never see a torn value and must
// see values in increasing order.
TEST(LatestSlot, NeverTearsAndKeepsOrderUnderConcurrency) {
  LatestSlot<Pair> slot(Pair{});
  constexpr std::uint64_t kCount = 200000;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kCount; ++i) {
      slot.back().a = i;
      slot.back().b = i;
      static_cast<void>(slot.publish());
    }
  });
  std::uint64_t last = 0;
  std::uint64_t taken = 0;
  while (last < kCount) {
    if (!slot.take()) continue;
    const Pair value = slot.front();
    ASSERT_EQ(value.a, value.b);
    ASSERT_GT(value.a, last);
    last = value.a;
    ++taken;
  }
  producer.join();
  EXPECT_GE(taken, 1u);
}

TEST(SpscRing, KeepsOrderAndCountsDrops) {
  SpscRing<int, 4> ring;
  for (int i = 0; i < 6; ++i) static_cast<void>(ring.push(i));
  EXPECT_EQ(ring.dropped(), 2u);
  for (int i = 0; i < 4; ++i) {
    const auto value = ring.pop();
    ASSERT_TRUE(value.has_value());
    EXPECT_EQ(*value, i);
  }
  EXPECT_FALSE(ring.pop().has_value());
}

TEST(LatencyHistogram, GivesPercentilesToABinAndTheExactMaximum) {
  LatencyHistogram histogram;
  EXPECT_EQ(histogram.summary().count, 0u);
  EXPECT_EQ(histogram.summary().p50_us, 0.0);
  // 1..100 µs, one sample each: the median is 50 µs, p99 99 µs, to the 0.25 µs bin above.
  for (int us = 1; us <= 100; ++us) histogram.record(us * 1000LL);
  LatencyHistogram::Summary s = histogram.summary();
  EXPECT_EQ(s.count, 100u);
  EXPECT_NEAR(s.p50_us, 50.0, 0.25);
  EXPECT_GE(s.p50_us, 50.0);
  EXPECT_NEAR(s.p99_us, 99.0, 0.25);
  EXPECT_DOUBLE_EQ(s.max_us, 100.0);
  // Beyond the 2 ms of bins: counted, and the maximum is still exact; a negative time counts as 0.
  histogram.record(7'654'321);
  histogram.record(-5);
  s = histogram.summary();
  EXPECT_EQ(s.count, 102u);
  EXPECT_DOUBLE_EQ(s.max_us, 7654.321);
  EXPECT_NEAR(s.p50_us, 50.0, 1.0);
  // When most samples are beyond the bins, percentiles fall back to the maximum.
  LatencyHistogram slow;
  for (int i = 0; i < 10; ++i) slow.record(3'000'000 + i);
  EXPECT_DOUBLE_EQ(slow.summary().p50_us, 3000.009);
  EXPECT_DOUBLE_EQ(slow.summary().p99_us, 3000.009);
}

TEST(EventCounter, WakesWaiterAndTimesOut) {
  EventCounter counter;
  const std::uint32_t seen = counter.value();
  const std::int64_t start = monotonic_ns();
  EXPECT_EQ(counter.wait_until(seen, start + 20'000'000), seen);  // times out
  EXPECT_GE(monotonic_ns() - start, 20'000'000);
  std::thread notifier([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    counter.notify();
  });
  EXPECT_NE(counter.wait_until(seen, monotonic_ns() + 5'000'000'000), seen);
  notifier.join();
}

class Validator : public ::testing::Test {
 protected:
  static constexpr std::size_t kJoints = 6;
  ReferenceValidator validator{std::vector<hardware::JointLimits>(kJoints, {-1.0, 2.0, 3.0, 50.0})};

  JointReference valid() const {
    JointReference reference;
    reference.resize_joints(kJoints);
    reference.gain_scale = 0.5;
    return reference;
  }
};

TEST_F(Validator, AcceptsValidReference) {
  EXPECT_FALSE(validator.check(valid()).has_value());
}

TEST_F(Validator, NamesEachProblem) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    RejectReason reason;
    std::function<void(JointReference&)> spoil;
  };
  const std::vector<Case> cases = {
      {RejectReason::joint_count, [](JointReference& r) { r.position_rad.pop_back(); }},
      {RejectReason::joint_count, [](JointReference& r) { r.torque_ff_nm.push_back(0.0); }},
      {RejectReason::non_finite, [&](JointReference& r) { r.velocity_rad_s[3] = nan; }},
      {RejectReason::non_finite, [](JointReference& r) { r.position_rad[0] = INFINITY; }},
      {RejectReason::non_finite, [&](JointReference& r) { r.gain_scale = nan; }},
      {RejectReason::position_limit, [](JointReference& r) { r.position_rad[2] = 2.5; }},
      {RejectReason::position_limit, [](JointReference& r) { r.position_rad[5] = -1.01; }},
      {RejectReason::velocity_limit, [](JointReference& r) { r.velocity_rad_s[1] = -3.5; }},
      {RejectReason::torque_limit, [](JointReference& r) { r.torque_ff_nm[4] = 51.0; }},
      {RejectReason::gain_scale, [](JointReference& r) { r.gain_scale = 1.2; }},
  };
  for (const Case& c : cases) {
    JointReference reference = valid();
    c.spoil(reference);
    const auto rejection = validator.check(reference);
    ASSERT_TRUE(rejection.has_value()) << to_string(c.reason);
    EXPECT_EQ(rejection->reason, c.reason) << describe(*rejection, reference);
  }
}

// Seeded random references: accepted exactly when every value is finite and within its limit.
TEST_F(Validator, AgreesWithTheLimitsOnRandomReferences) {
  std::mt19937_64 random(20261213);
  std::uniform_real_distribution<double> position(-1.5, 2.5), velocity(-4.0, 4.0),
      torque(-60.0, 60.0);
  for (int trial = 0; trial < 5000; ++trial) {
    JointReference reference = valid();
    bool expected_ok = true;
    for (std::size_t j = 0; j < kJoints; ++j) {
      reference.position_rad[j] = position(random) * (trial % 3 == 0 ? 0.3 : 1.0);
      reference.velocity_rad_s[j] = velocity(random) * (trial % 3 == 0 ? 0.3 : 1.0);
      reference.torque_ff_nm[j] = torque(random) * (trial % 3 == 0 ? 0.3 : 1.0);
      expected_ok = expected_ok && reference.position_rad[j] >= -1.0 &&
                    reference.position_rad[j] <= 2.0 &&
                    std::abs(reference.velocity_rad_s[j]) <= 3.0 &&
                    std::abs(reference.torque_ff_nm[j]) <= 50.0;
    }
    EXPECT_EQ(!validator.check(reference).has_value(), expected_ok) << "trial " << trial;
  }
}

TEST(CpuList, ParsesNumbersAndNamesWhatIsWrong) {
  EXPECT_EQ(parse_cpu_list("1"), (std::vector<int>{1}));
  EXPECT_EQ(parse_cpu_list("0,2"), (std::vector<int>{0, 2}));
  for (const char* bad : {"", "1,", ",1", "a", "-1", "1.5", "0 1", "99999"}) {
    try {
      parse_cpu_list(bad);
      ADD_FAILURE() << "'" << bad << "' was accepted";
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("CPU list"), std::string::npos) << error.what();
    }
  }
}

TEST(CpuAffinity, PinsTheThreadAndRefusesCpusItMayNotUse) {
  // On a thread of its own, so the test process keeps its affinity.
  std::thread([] {
    const std::vector<int> allowed = hardware::allowed_cpus();
    ASSERT_FALSE(allowed.empty());
    const int last = allowed.back();
    EXPECT_THROW(set_cpu_affinity({CPU_SETSIZE}), std::invalid_argument);
    EXPECT_THROW(set_cpu_affinity({last + 1}), std::invalid_argument);
    set_cpu_affinity({});  // nothing changes
    set_cpu_affinity({last});
    cpu_set_t now;
    CPU_ZERO(&now);
    ASSERT_EQ(sched_getaffinity(0, sizeof now, &now), 0);
    EXPECT_EQ(CPU_COUNT(&now), 1);
    EXPECT_TRUE(CPU_ISSET(last, &now));
    // A thread created now inherits it.
    std::thread([last] { EXPECT_EQ(sched_getcpu(), last); }).join();
  }).join();
}

}  // namespace
}  // namespace mcpc::bridge
