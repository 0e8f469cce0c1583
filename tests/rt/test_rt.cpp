// The real-time layer: hand-off primitives (latest-value slot, ring, event counter), the latency
// histogram, CPU lists, affinity and pinning.
#include <gtest/gtest.h>

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/handoff.hpp"
#include "mcpc/rt/latency_histogram.hpp"
#include "mcpc/rt/thread.hpp"

namespace mcpc::rt {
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
    const std::vector<int> allowed = allowed_cpus();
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

// A CPU id this process may not run on: one past the highest allowed one, if that is a valid
// cpu_set_t index, else -1.
int forbidden_cpu() {
  const std::vector<int> allowed = allowed_cpus();
  const int next = allowed.empty() ? 0 : allowed.back() + 1;
  return next < CPU_SETSIZE ? next : -1;
}

TEST(Pinning, PinsTheCallingThreadOnly) {
  const std::vector<int> before = allowed_cpus();
  ASSERT_FALSE(before.empty());
  const int target = before.back();
  std::string error = "not run";
  std::vector<int> inside;
  std::thread worker([&] {
    error = pin_thread_to_cpu(target);
    inside = allowed_cpus();
  });
  worker.join();
  EXPECT_EQ(error, "");
  EXPECT_EQ(inside, std::vector<int>{target});
  EXPECT_EQ(allowed_cpus(), before);  // the calling (test) thread is untouched
}

TEST(Pinning, NegativeCpuLeavesTheAffinityAlone) {
  const std::vector<int> before = allowed_cpus();
  EXPECT_EQ(pin_thread_to_cpu(-1), "");
  EXPECT_EQ(allowed_cpus(), before);
}

TEST(Pinning, UnavailableCpuIsAnErrorNamingIt) {
  const std::vector<int> before = allowed_cpus();
  const int bad = forbidden_cpu();
  if (bad >= 0) {
    const std::string error = pin_thread_to_cpu(bad);
    EXPECT_NE(error.find("CPU " + std::to_string(bad)), std::string::npos) << error;
    EXPECT_NE(error.find("allowed: "), std::string::npos) << error;
  }
  const std::string out_of_range = pin_thread_to_cpu(CPU_SETSIZE);
  EXPECT_NE(out_of_range.find("out of range"), std::string::npos) << out_of_range;
  EXPECT_EQ(allowed_cpus(), before);  // a refused pin changes nothing
}

TEST(Pinning, AnotherCpuIsAllowedAndNeverTheOneNamed) {
  const std::vector<int> allowed = allowed_cpus();
  ASSERT_FALSE(allowed.empty());
  EXPECT_EQ(another_cpu(-1), -1) << "nothing pinned: nothing to avoid";
  for (const int cpu : allowed) {
    const int other = another_cpu(cpu);
    if (allowed.size() == 1) {
      EXPECT_EQ(other, -1);
    } else {
      EXPECT_NE(other, cpu);
      EXPECT_NE(std::find(allowed.begin(), allowed.end(), other), allowed.end()) << other;
    }
  }
}

}  // namespace
}  // namespace mcpc::rt
