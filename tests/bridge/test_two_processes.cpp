// Two processes over the loopback profile: this test is the controller, the real `mcpc bridge`
// (loopback stand-in backend) is the robot side. Each test has its own domain and topic suffix.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "bridge_test_support.hpp"
#include "mcpc/dds/endpoint.hpp"
#include "mcpc/dds/messages.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/handoff.hpp"
#include "mcpc/rt/latency_histogram.hpp"
#include "mcpc/rt/thread.hpp"

namespace mcpc::bridge {
namespace {

using testing::ChildProcess;
using testing::wait_for;

constexpr std::size_t kJoints = 30;  // config/dds/bridge.yaml's loopback robot
constexpr double kPositionMax = 3.0;

class TwoProcesses : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::use_loopback_profile();
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    domain = testing::unique_domain(static_cast<int>(std::hash<std::string>{}(name) % 50));
    suffix = testing::unique_suffix(name);
    observer = std::make_unique<dds::Participant>(domain);
    status = std::make_unique<dds::Subscriber<dds::BridgeStatusMessage>>(
        *observer, dds::topics::bridge_status(suffix), dds::Reliability::reliable,
        dds::BridgeStatusMessage{});
  }

  void start_bridge(std::vector<std::string> extra = {}) {
    std::vector<std::string> arguments = {MCPC_BINARY_DIR "/bin/mcpc",
                                          "bridge",
                                          "--backend",
                                          "loopback",
                                          "--config",
                                          MCPC_CONFIG_DIR "/dds/bridge.yaml",
                                          "--domain",
                                          std::to_string(domain),
                                          "--topic-suffix",
                                          suffix};
    arguments.insert(arguments.end(), extra.begin(), extra.end());
    bridge = std::make_unique<ChildProcess>(arguments);
    ASSERT_TRUE(status->wait_for_matched(1, 20.0)) << "the bridge process did not show up";
  }

  // Stops the bridge and returns its final status (the JSON line it prints).
  nlohmann::json stop_bridge() {
    auto [code, output] = bridge->stop();
    EXPECT_EQ(code, 0) << output;
    try {
      return nlohmann::json::parse(output);
    } catch (const nlohmann::json::exception& error) {
      ADD_FAILURE() << "bridge output is not JSON: " << output;
      return {};
    }
  }

  // The newest bridge status seen so far (the bridge publishes it every 0.1 s and on events).
  dds::BridgeStatusMessage latest_status() {
    status->take_latest(last_status);
    return last_status;
  }

  // Both ends must have matched before the first reference: a VOLATILE reader that discovers a
  // writer after its first write never gets that sample. The writer's own match is not enough.
  void wait_until_bridge_sees(std::uint32_t controllers) {
    ASSERT_TRUE(wait_for([&] { return latest_status().controllers_matched == controllers; }, 20.0))
        << "the bridge matched " << last_status.controllers_matched << " controllers";
  }

  // The first references a VOLATILE writer sends right after matching can be dropped while the
  // reliable protocol settles on the reader's side, even once both ends report the match. So the
  // controller sends references until the bridge has one, and the tests count from there.
  struct Primed {
    std::uint64_t next_seq;  // first sequence number for the test's own references
    std::uint64_t received;  // the bridge's references_received after priming
  };
  Primed prime(dds::Publisher<dds::JointReference>& writer, std::uint64_t plan) {
    wait_until_bridge_sees(1);
    const std::uint64_t before = latest_status().references_received;
    std::uint64_t seq = 0;
    EXPECT_TRUE(wait_for(
        [&] {
          writer.publish(reference(++seq, plan, 0.0));
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
          return latest_status().references_received > before;
        },
        10.0));
    std::this_thread::sleep_for(std::chrono::milliseconds(250));  // the status catches up
    return {seq + 1, latest_status().references_received};
  }

  static dds::JointReference reference(std::uint64_t seq, std::uint64_t plan, double position) {
    dds::JointReference r;
    r.resize_joints(kJoints);
    r.seq = seq;
    r.plan_id = plan;
    r.stamp_ns = rt::system_ns();
    std::fill(r.position_rad.begin(), r.position_rad.end(), position);
    r.gain_scale = 1.0;
    return r;
  }

  static std::unique_ptr<dds::Publisher<dds::JointReference>> reference_writer(
      const dds::Participant& participant, const std::string& suffix,
      dds::Reliability reliability = dds::Reliability::reliable) {
    dds::JointReference prototype;
    prototype.resize_joints(kJoints);
    return std::make_unique<dds::Publisher<dds::JointReference>>(
        participant, dds::topics::joint_reference(suffix), reliability, prototype);
  }

  // Publishes `count` references at `rate_hz` with absolute-deadline sleeps; the position of
  // joint 0 encodes the sequence number so that the echoed states show the order. A reference is
  // handed to the writer only once the previous one was written: after a stall of this process
  // the schedule would otherwise burst, and the writer's slot (KEEP_LAST 1) would keep only the
  // newest of the burst, which is what a real sampler wants but not what this test counts.
  static void stream(dds::Publisher<dds::JointReference>& writer, std::uint64_t first_seq,
                     std::uint64_t count, std::uint64_t plan, double rate_hz) {
    const auto period_ns = static_cast<std::int64_t>(1e9 / rate_hz);
    std::int64_t next = rt::monotonic_ns();
    const std::uint64_t written_before = writer.written();
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::uint64_t seq = first_seq + i;
      dds::JointReference r = reference(seq, plan, 0.0);
      r.position_rad[0] = static_cast<double>(seq) * 1e-4;
      static_cast<void>(wait_for([&] { return writer.written() >= written_before + i; }, 1.0));
      writer.publish(r);
      next = std::max(next + period_ns, rt::monotonic_ns());
      rt::sleep_until_ns(next);
    }
  }

  // 2000 references at 200 Hz (10 s): every one reaches the bridge, in order, and the echoed
  // joint states come back in order.
  void check_in_order(const std::string& receive_mode) {
    start_bridge({"--receive", receive_mode});
    dds::Participant controller(domain);
    auto writer = reference_writer(controller, suffix);
    // Every echoed state is checked on the receive thread: joint 0 must never go backwards.
    std::atomic<std::uint64_t> states_seen{0};
    std::atomic<std::uint64_t> states_backwards{0};
    std::atomic<double> last_echo{-1.0};
    dds::JointStateMessage state_prototype;
    state_prototype.resize_joints(kJoints);
    dds::Subscriber<dds::JointStateMessage> states(
        controller, dds::topics::joint_states(suffix), dds::Reliability::reliable, state_prototype,
        [&](const dds::JointStateMessage& state, const dds::SampleMeta&) {
          states_seen.fetch_add(1);
          if (state.position_rad[0] < last_echo.load()) states_backwards.fetch_add(1);
          last_echo.store(state.position_rad[0]);
          return true;
        });
    ASSERT_TRUE(writer->wait_for_matched(1, 20.0));
    ASSERT_TRUE(states.wait_for_matched(1, 20.0));
    const Primed primed = prime(*writer, 1);

    constexpr std::uint64_t kCount = 2000;  // 10 s at 200 Hz
    const std::uint64_t last_seq = primed.next_seq + kCount - 1;
    stream(*writer, primed.next_seq, kCount, 1, 200.0);
    EXPECT_TRUE(wait_for(
        [&] { return latest_status().references_received >= primed.received + kCount; }, 5.0))
        << latest_status().references_received - primed.received;
    std::cerr << "controller: written " << writer->written() << ", superseded "
              << writer->superseded() << ", longest dds_write " << writer->max_write_ns() * 1e-3
              << " us\n";
    EXPECT_EQ(writer->written(), primed.next_seq - 1 + kCount);
    EXPECT_EQ(writer->superseded(), 0u);
    EXPECT_EQ(writer->write_errors(), 0u);

    const nlohmann::json final_status = stop_bridge();
    EXPECT_EQ(final_status["references_received"], primed.received + kCount);
    EXPECT_EQ(final_status["sequence_gaps"], 0);
    EXPECT_EQ(final_status["rejected"]["stale_sequence"], 0);
    EXPECT_EQ(final_status["last_reference_seq"], last_seq);
    EXPECT_EQ(final_status["incompatible_qos"], 0);
    EXPECT_GT(states_seen.load(), kCount / 2);
    EXPECT_EQ(states_backwards.load(), 0u);
    EXPECT_DOUBLE_EQ(last_echo.load(), static_cast<double>(last_seq) * 1e-4);
  }

  dds_domainid_t domain = 0;
  std::string suffix;
  std::unique_ptr<dds::Participant> observer;
  std::unique_ptr<dds::Subscriber<dds::BridgeStatusMessage>> status;
  dds::BridgeStatusMessage last_status;
  std::unique_ptr<ChildProcess> bridge;
};

// The bridge as configured (receive: listener): Cyclone's receive thread takes each reference in
// the data-available listener right after delivering it, so KEEP_LAST(1) never replaces one.
TEST_F(TwoProcesses, ReferencesArriveInOrderNoneLostAt200HzFor10s) {
  check_in_order("listener");
}

// The same with the references taken on the bridge's own waitset thread, whose reader keeps the
// last 8 samples. Disabled: under load it failed 1 run in 18 (5 of 6 lost references with the
// reader at KEEP_LAST(1)); see docs/bridge.md. Run it with --gtest_also_run_disabled_tests.
TEST_F(TwoProcesses, DISABLED_ReferencesArriveInOrderNoneLostAt200HzFor10sWaitset) {
  check_in_order("waitset");
}

TEST_F(TwoProcesses, ControllerThatStopsAndRestartsIsPickedUpAgain) {
  start_bridge({"--stop-after", "0.4"});
  std::uint64_t expected = 0;  // references the bridge must have received
  dds::BridgeStatusMessage
      streaming;  // counted from here: priming may already have held and resumed
  {
    dds::Participant first_controller(domain);
    auto writer = reference_writer(first_controller, suffix);
    ASSERT_TRUE(writer->wait_for_matched(1, 20.0));
    const Primed primed = prime(*writer, 1);
    streaming = latest_status();
    stream(*writer, primed.next_seq, 200, 1, 200.0);
    expected = primed.received + 200;
    ASSERT_TRUE(wait_for([&] { return latest_status().references_received >= expected; }, 5.0));
  }  // the controller's participant leaves the domain here

  bool saw_holding = false;
  ASSERT_TRUE(wait_for(
      [&] {
        const dds::BridgeMode mode = latest_status().mode;
        saw_holding = saw_holding || mode == dds::BridgeMode::holding;
        return mode == dds::BridgeMode::stopped;
      },
      5.0));
  EXPECT_TRUE(saw_holding) << "the bridge went to a stop without holding first";
  EXPECT_EQ(last_status.watchdog_holds - streaming.watchdog_holds, 1u);
  EXPECT_EQ(last_status.watchdog_stops - streaming.watchdog_stops, 1u);
  const dds::BridgeStatusMessage stopped = last_status;

  {
    // A new controller (new participant and writer) starts its sequence numbers again at 1.
    dds::Participant second_controller(domain);
    auto writer = reference_writer(second_controller, suffix);
    ASSERT_TRUE(writer->wait_for_matched(1, 20.0));
    const Primed primed = prime(*writer, 2);
    stream(*writer, primed.next_seq, 200, 2, 200.0);
    expected = primed.received + 200;
    ASSERT_TRUE(wait_for([&] { return latest_status().references_received >= expected; }, 5.0));
    // It restarted from the stop and streamed the new plan.
    EXPECT_GE(latest_status().resumes - stopped.resumes, 1u);
    EXPECT_EQ(last_status.plan_id, 2u);
    EXPECT_EQ(last_status.watchdog_stops, stopped.watchdog_stops);
  }
  const nlohmann::json final_status = stop_bridge();
  EXPECT_EQ(final_status["plan_id"], 2);
  EXPECT_EQ(final_status["references_received"], expected);
  EXPECT_EQ(final_status["rejected"]["stale_sequence"], 0);
  EXPECT_EQ(final_status["sequence_gaps"], 0);
}

TEST_F(TwoProcesses, WriterWithMismatchedQosIsReported) {
  start_bridge();  // reliable
  dds::Participant controller(domain);
  auto writer = reference_writer(controller, suffix, dds::Reliability::best_effort);
  // Both ends see it: the writer as offered-incompatible, the bridge as requested-incompatible.
  ASSERT_TRUE(wait_for([&] { return writer->status().incompatible_qos.load() >= 1; }, 20.0));
  EXPECT_EQ(writer->status().last_incompatible_policy.load(), DDS_RELIABILITY_QOS_POLICY_ID);
  ASSERT_TRUE(wait_for([&] { return latest_status().incompatible_qos >= 1; }, 5.0));
  EXPECT_EQ(last_status.last_incompatible_policy, DDS_RELIABILITY_QOS_POLICY_ID);
  EXPECT_EQ(last_status.controllers_matched, 0u);
  stream(*writer, 1, 20, 1, 200.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const nlohmann::json final_status = stop_bridge();
  EXPECT_EQ(final_status["references_received"], 0);
  EXPECT_GE(final_status["incompatible_qos"], 1);
}

TEST_F(TwoProcesses, MalformedReferencesAreRejectedWithCountedReasons) {
  start_bridge();
  dds::Participant controller(domain);
  auto writer = reference_writer(controller, suffix);
  // Every state the bridge publishes must be finite and within the limits.
  std::atomic<std::uint64_t> bad_states{0};
  dds::JointStateMessage state_prototype;
  state_prototype.resize_joints(kJoints);
  dds::Subscriber<dds::JointStateMessage> states(
      controller, dds::topics::joint_states(suffix), dds::Reliability::reliable, state_prototype,
      [&](const dds::JointStateMessage& state, const dds::SampleMeta&) {
        for (std::size_t j = 0; j < state.position_rad.size(); ++j) {
          const bool ok = std::isfinite(state.position_rad[j]) &&
                          std::abs(state.position_rad[j]) <= kPositionMax &&
                          std::isfinite(state.velocity_rad_s[j]) &&
                          std::isfinite(state.effort_nm[j]);
          if (!ok) bad_states.fetch_add(1);
        }
        return true;
      });
  ASSERT_TRUE(writer->wait_for_matched(1, 20.0));
  ASSERT_TRUE(states.wait_for_matched(1, 20.0));
  const Primed primed = prime(*writer, 1);

  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t seq = primed.next_seq - 1;
  for (int round = 0; round < 10; ++round) {
    for (int kind = 0; kind < 8; ++kind) {
      dds::JointReference r = reference(++seq, 1, 0.01);
      switch (kind) {
        case 1:
          r.position_rad.resize(kJoints + 1, 0.0);
          break;  // wrong joint count
        case 2:
          r.torque_ff_nm.clear();
          break;  // wrong joint count
        case 3:
          r.position_rad[7] = nan;
          break;  // NaN
        case 4:
          r.velocity_rad_s[2] = -std::numeric_limits<double>::infinity();
          break;
        case 5:
          r.position_rad[29] = kPositionMax + 0.5;
          break;  // outside the limits
        case 6:
          r.velocity_rad_s[0] = 50.0;
          break;  // above velocity_max
        case 7:
          r.gain_scale = 2.0;
          break;
        default:
          break;  // valid
      }
      writer->publish(r);
      // Slower than the servo rate: these counts are exact only if the receive thread takes
      // every sample before the next arrives (KEEP_LAST 1), and the machine may be loaded.
      std::this_thread::sleep_for(std::chrono::milliseconds(15));
    }
  }
  const std::uint64_t expected = primed.received + (seq - primed.next_seq + 1);
  ASSERT_TRUE(wait_for([&] { return latest_status().references_received >= expected; }, 5.0));
  const nlohmann::json final_status = stop_bridge();
  EXPECT_EQ(final_status["references_received"], expected);
  EXPECT_EQ(final_status["rejected"]["joint_count"], 20);
  EXPECT_EQ(final_status["rejected"]["non_finite"], 20);
  EXPECT_EQ(final_status["rejected"]["position_limit"], 10);
  EXPECT_EQ(final_status["rejected"]["velocity_limit"], 10);
  EXPECT_EQ(final_status["rejected"]["gain_scale"], 10);
  EXPECT_EQ(final_status["hardware_errors"], 0);
  EXPECT_EQ(bad_states.load(), 0u);
}

}  // namespace
}  // namespace mcpc::bridge
