// The servo_cpu key of hrp2.yaml, and the drive simulator's own CPU (pinning itself: tests/rt).
#include <gtest/gtest.h>

#include <sched.h>
#include <algorithm>

#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "can_rig.hpp"
#include "mcpc/rt/thread.hpp"

namespace mcpc::hardware {
namespace {

std::vector<int> affinity_of(pid_t tid) {
  std::vector<int> cpus;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(tid, sizeof(set), &set) != 0) return cpus;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (CPU_ISSET(cpu, &set)) cpus.push_back(cpu);
  }
  return cpus;
}

// A CPU id this process may not run on: one past the highest allowed one, if that is a valid
// cpu_set_t index, else -1.
int forbidden_cpu() {
  const std::vector<int> allowed = rt::allowed_cpus();
  const int next = allowed.empty() ? 0 : allowed.back() + 1;
  return next < CPU_SETSIZE ? next : -1;
}

TEST(Realtime, ServoCpuFromTheConfiguration) {
  EXPECT_EQ(testing::test_config().servo_cpu, 1);  // config/hardware/hrp2.yaml
  const std::string path = std::string(MCPC_BINARY_DIR) + "/bad_servo_cpu.yaml";
  for (const std::string value : {"-2", "100000", "two"}) {
    {
      std::ofstream out(path);
      out << "rate_hz: 200\nservo_cpu: " << value
          << "\nbuses:\n  - {name: a, interface: can0}\njoints:\n"
             "  - {name: J, bus: a, node: 1}\n";
    }
    try {
      (void)can::load_can_config(path);
      FAIL() << "servo_cpu: " << value << " must be refused";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path), std::string::npos) << what;
      EXPECT_NE(what.find("servo_cpu"), std::string::npos) << what;
    }
  }
  std::remove(path.c_str());
}

TEST(Realtime, DriveSimulatorRunsOnItsOwnCpu) {
  const std::vector<int> allowed = rt::allowed_cpus();
  ASSERT_FALSE(allowed.empty());
  testing::CanRig rig(testing::test_config());
  EXPECT_EQ(rig.simulator->start(0, allowed.front()), "");
  rig.threaded_ = true;
  EXPECT_EQ(affinity_of(rig.simulator->thread_id()), std::vector<int>{allowed.front()});
  rig.bring_up();  // and the drives still answer every SYNC from there
  EXPECT_EQ(rig.cycle_write(), Result::ok);
}

TEST(Realtime, DriveSimulatorOnAnUnavailableCpuSaysSoAndStillRuns) {
  const int bad = forbidden_cpu();
  if (bad < 0) GTEST_SKIP() << "every cpu_set_t index is allowed here";
  testing::CanRig rig(testing::test_config());
  const std::string error = rig.simulator->start(0, bad);
  EXPECT_NE(error.find("CPU " + std::to_string(bad)), std::string::npos) << error;
  rig.threaded_ = true;
  rig.bring_up();
  EXPECT_GT(rig.simulator->syncs_seen(), 0u);
}

}  // namespace
}  // namespace mcpc::hardware
