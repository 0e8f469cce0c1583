// The bridge loop with the loopback stand-in backend in this process, a controller on its own
// DDS participant: watchdog (hold, controlled stop, resume), the resume guard, rejected references
// never reaching the hardware, and no allocation on the servo thread.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <thread>

#include "bridge_test_support.hpp"
#include "forwarding_loopback.hpp"
#include "mcpc/bridge/bridge.hpp"
#include "mcpc/bridge/loopback_backend.hpp"
#include "mcpc/dds/endpoint.hpp"

#include "alloc_counter.hpp"
#include "mcpc/rt/clock.hpp"

namespace mcpc::bridge {
namespace {

using testing::wait_for;

constexpr std::size_t kJoints = 12;
const LoopbackOptions kLoopback{kJoints, 0.005, {-2.0, 2.0, 5.0, 100.0}};

// The bridge drives every robot through a HardwareInterface: here a short servo-on ramp so the
// tests need not wait for it, and a step check as wide as the bridge's resume guard (0.05 rad in
// one period: 10 rad/s, twice these limits' 5 rad/s) so a resume the guard allows goes through.
hardware::SafetyConfig test_safety() {
  hardware::SafetyConfig safety;
  safety.servo_on_ramp_s = 0.05;
  safety.velocity_margin = 2.0;
  return safety;
}

// `backend` behind a configured HardwareInterface with test_safety() and uniform gains.
class Guarded {
 public:
  explicit Guarded(std::unique_ptr<hardware::HardwareBackend> backend)
      : hardware(std::move(backend), test_safety()) {
    hardware.configure();
    hardware.set_gains(std::vector<hardware::PdGains>(hardware.joint_count(), {100.0, 1.0}));
  }
  hardware::HardwareInterface hardware;
};

// The loopback stand-in robot, guarded, with its own counters at hand.
struct LoopbackRobot {
  LoopbackRobot() : LoopbackRobot(std::make_unique<LoopbackBackend>(kLoopback)) {}
  LoopbackBackend& loopback;
  Guarded guarded;

 private:
  explicit LoopbackRobot(std::unique_ptr<LoopbackBackend> owned)
      : loopback(*owned), guarded(std::move(owned)) {}
};

class InProcessBridge : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::use_loopback_profile();
    config.domain_id = testing::unique_domain(static_cast<int>(
        std::hash<std::string>{}(::testing::UnitTest::GetInstance()->current_test_info()->name()) %
        50));
    config.topic_suffix = testing::unique_suffix("inprocess");
    config.stop_after_s = 0.3;
    config.status_period_s = 0.05;
    bridge = std::make_unique<Bridge>(robot.guarded.hardware, config);
    servo = std::thread([this] {
      mcpc::testing::count_allocations_on_this_thread(true);
      bridge->run(stop);
      mcpc::testing::count_allocations_on_this_thread(false);
    });
    controller = std::make_unique<dds::Participant>(config.domain_id);
    dds::JointReference prototype;
    prototype.resize_joints(kJoints);
    references = std::make_unique<dds::Publisher<dds::JointReference>>(
        *controller, dds::topics::joint_reference(config.topic_suffix), config.reliability,
        prototype);
    dds::JointStateMessage state_prototype;
    state_prototype.resize_joints(kJoints);
    states = std::make_unique<dds::Subscriber<dds::JointStateMessage>>(
        *controller, dds::topics::joint_states(config.topic_suffix), config.reliability,
        state_prototype);
    ASSERT_TRUE(references->wait_for_matched(1, 10.0));
    ASSERT_TRUE(states->wait_for_matched(1, 10.0));
    // The bridge's reader must have matched too, or the first references may never arrive.
    ASSERT_TRUE(wait_for([&] { return bridge->status().controllers_matched == 1; }, 10.0));
    // The first references after matching can be dropped while the reliable protocol settles
    // (VOLATILE): send until the bridge has one, and count from there.
    ASSERT_TRUE(wait_for(
        [&] {
          references->publish(reference(++primed_seq, 0.0));
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
          return bridge->status().references_received > 0;
        },
        10.0));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    primed_received = bridge->status().references_received;
  }

  void TearDown() override {
    stop = true;
    if (servo.joinable()) servo.join();
    states.reset();
    references.reset();
    controller.reset();
    bridge.reset();
  }

  dds::JointReference reference(std::uint64_t seq, double position) const {
    dds::JointReference r;
    r.resize_joints(kJoints);
    r.seq = seq;
    r.plan_id = 7;
    r.stamp_ns = rt::system_ns();
    std::fill(r.position_rad.begin(), r.position_rad.end(), position);
    std::fill(r.torque_ff_nm.begin(), r.torque_ff_nm.end(), 5.0);
    r.gain_scale = 1.0;
    return r;
  }

  // Streams references at the servo rate for `seconds`.
  void stream(std::uint64_t& seq, double position, double seconds) {
    const auto period_ns = static_cast<std::int64_t>(backend.period_s() * 1e9);
    std::int64_t next = rt::monotonic_ns();
    const std::int64_t end = next + static_cast<std::int64_t>(seconds * 1e9);
    while (next < end) {
      references->publish(reference(++seq, position));
      next += period_ns;
      rt::sleep_until_ns(next);
    }
  }

  // The newest joint state the bridge published after this call.
  dds::JointStateMessage next_state() {
    dds::JointStateMessage state;
    state.resize_joints(kJoints);
    const std::uint32_t seen = states->arrivals().value();
    static_cast<void>(states->arrivals().wait_until(seen, rt::monotonic_ns() + 2'000'000'000));
    EXPECT_TRUE(states->take_latest(state));
    return state;
  }

  std::uint64_t primed_seq = 0;       // the last sequence number used for priming
  std::uint64_t primed_received = 0;  // references the bridge had received after priming
  BridgeConfig config;
  LoopbackRobot robot;
  LoopbackBackend& backend = robot.loopback;
  std::unique_ptr<Bridge> bridge;
  std::atomic<bool> stop{false};
  std::thread servo;
  std::unique_ptr<dds::Participant> controller;
  std::unique_ptr<dds::Publisher<dds::JointReference>> references;
  std::unique_ptr<dds::Subscriber<dds::JointStateMessage>> states;
};

TEST_F(InProcessBridge, WatchdogHoldsThenStopsThenResumesWithoutAllocating) {
  std::uint64_t seq = primed_seq;
  stream(seq, 0.01, 0.5);
  ASSERT_TRUE(wait_for([&] { return bridge->status().references_applied > 0; }, 2.0));
  const dds::BridgeStatusMessage before = bridge->status();  // priming may have held once already
  EXPECT_EQ(before.mode, dds::BridgeMode::streaming);
  const dds::JointStateMessage streaming = next_state();
  EXPECT_DOUBLE_EQ(streaming.position_rad[0], 0.01);
  EXPECT_DOUBLE_EQ(streaming.effort_nm[0], 5.0);  // the feed-forward is applied

  // The controller goes quiet: hold (last position, zero feed-forward), then a controlled stop.
  ASSERT_TRUE(wait_for([&] { return bridge->status().mode == dds::BridgeMode::holding; }, 1.0));
  const dds::JointStateMessage holding = next_state();
  EXPECT_DOUBLE_EQ(holding.position_rad[kJoints - 1], 0.01);
  EXPECT_DOUBLE_EQ(holding.effort_nm[0], 0.0);
  EXPECT_DOUBLE_EQ(holding.velocity_rad_s[0], 0.0);
  ASSERT_TRUE(wait_for([&] { return bridge->status().mode == dds::BridgeMode::stopped; }, 2.0));
  EXPECT_EQ(backend.controlled_stops(), 1u);
  EXPECT_FALSE(backend.servo_on());
  const std::uint64_t writes_when_stopped = backend.writes();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(backend.writes(), writes_when_stopped) << "nothing is written after the stop";

  // A fresh reference near the measured position restarts the servos.
  stream(seq, 0.04, 0.3);
  ASSERT_TRUE(wait_for([&] { return bridge->status().mode == dds::BridgeMode::streaming; }, 2.0));
  EXPECT_TRUE(backend.servo_on());
  EXPECT_GT(backend.writes(), writes_when_stopped);
  const dds::BridgeStatusMessage status = bridge->status();
  // One hold that ended in the stop, one stop, one resume from it; on a loaded machine a late
  // reference of this test's own stream can add a hold that a resume ends, never more stops.
  EXPECT_GE(status.watchdog_holds - before.watchdog_holds, 1u);
  EXPECT_EQ(status.watchdog_holds - before.watchdog_holds, status.resumes - before.resumes)
      << "every hold ends in a resume";
  EXPECT_EQ(status.watchdog_stops - before.watchdog_stops, 1u);
  EXPECT_EQ(status.hardware_errors, 0u);

  stop = true;
  servo.join();
  EXPECT_EQ(mcpc::testing::counted_allocations(), 0u) << "the servo thread allocated";

  // Every stage of the path inside the bridge was timed, in order of size.
  const Bridge::Latency latency = bridge->latency();
  for (const auto& stage :
       {latency.reference_to_tick, latency.tick_to_state, latency.state_handover}) {
    EXPECT_GT(stage.count, 0u);
    EXPECT_GT(stage.p50_us, 0.0);
    EXPECT_LE(stage.p50_us, stage.p99_us);
    EXPECT_LE(stage.p99_us, stage.max_us);
  }
  EXPECT_GE(latency.tick_to_state.count, latency.reference_to_tick.count);
}

class ReferenceTickedBridge : public InProcessBridge {
 protected:
  void SetUp() override {
    config.tick = TickSource::reference;
    InProcessBridge::SetUp();
  }
};

// tick: reference waits for a reference until half a period after it was due, so references a
// quarter period slower than the servo period tick the servo once each, with no empty tick
// between them (a deadline one period after the tick ran one before every reference).
TEST_F(ReferenceTickedBridge, TicksOnceForEachReferenceAQuarterPeriodLate) {
  const auto period_ns = static_cast<std::int64_t>(backend.period_s() * 1e9);
  constexpr std::uint64_t kCount = 60;
  std::uint64_t seq = primed_seq;
  const dds::BridgeStatusMessage before = bridge->status();
  std::int64_t next = rt::monotonic_ns();
  for (std::uint64_t i = 0; i < kCount; ++i) {
    references->publish(reference(++seq, 0.01));
    next += period_ns + period_ns / 4;
    rt::sleep_until_ns(next);
  }
  const dds::BridgeStatusMessage after = bridge->status();
  const std::uint64_t applied = after.references_applied - before.references_applied;
  const std::uint64_t ticks = after.servo_ticks - before.servo_ticks;
  EXPECT_GE(applied, kCount - 2);  // the last may still be on its way
  // A late reference on a loaded machine can still come after its fallback tick: a few, not one
  // a reference.
  EXPECT_LE(ticks - applied, kCount / 10) << ticks << " ticks for " << applied << " references";
  EXPECT_EQ(after.watchdog_holds, before.watchdog_holds);
}

// A direct publisher writes before publish() returns and has no thread; the subscriber takes into
// its own reused samples, so messages whose names and sequences change length between samples
// arrive intact, one after the other, in both receive modes.
TEST(Endpoints, DirectPublisherAndReusedSamplesCarryChangingShapes) {
  testing::use_loopback_profile();
  for (const dds::ReceiveMode mode : {dds::ReceiveMode::listener, dds::ReceiveMode::waitset}) {
    SCOPED_TRACE(to_string(mode));
    const dds_domainid_t domain = testing::unique_domain(60 + static_cast<int>(mode));
    const std::string topic = dds::topics::joint_states(testing::unique_suffix("direct"));
    dds::Participant participant(domain);
    dds::JointStateMessage prototype;
    prototype.resize_joints(2);
    dds::Publisher<dds::JointStateMessage> writer(participant, topic, dds::Reliability::reliable,
                                                  prototype, dds::SendMode::direct);
    dds::Subscriber<dds::JointStateMessage> reader(participant, topic, dds::Reliability::reliable,
                                                   prototype, {}, mode);
    ASSERT_TRUE(writer.wait_for_matched(1, 10.0));
    ASSERT_TRUE(reader.wait_for_matched(1, 10.0));
    EXPECT_FALSE(writer.set_thread_priority(1)) << "a direct publisher has no thread";
    dds::JointStateMessage received;
    for (std::size_t n = 0; n < 40; ++n) {
      const std::size_t joints = 1 + (n * 7) % 13;
      dds::JointStateMessage sent;
      sent.resize_joints(joints);
      sent.stamp_ns = static_cast<std::int64_t>(n);
      sent.frame_id = n % 2 == 0 ? "b" : "a_much_longer_frame_name_than_before";
      for (std::size_t j = 0; j < joints; ++j) {
        sent.name[j] = std::string(1 + (n + j) % 20, static_cast<char>('a' + j % 26));
        sent.position_rad[j] = static_cast<double>(n) + 0.01 * static_cast<double>(j);
      }
      const std::uint32_t seen = reader.arrivals().value();
      writer.publish(sent);
      EXPECT_EQ(writer.written(), n + 1) << "direct: written before publish() returns";
      reader.arrivals().wait_until(seen, rt::monotonic_ns() + 2'000'000'000);
      ASSERT_TRUE(reader.take_latest(received)) << "message " << n;
      EXPECT_EQ(received.stamp_ns, sent.stamp_ns);
      EXPECT_EQ(received.frame_id, sent.frame_id);
      EXPECT_EQ(received.name, sent.name);
      EXPECT_EQ(received.position_rad, sent.position_rad);
    }
    EXPECT_EQ(writer.write_errors(), 0u);
  }
}

// A bus-like robot: like the loopback stand-in, but it has state only once `periods_to_state`
// periods have passed since power-on (a CAN bus answers a SYNC; drives boot), and none at all
// with a negative count.
class LateStateBackend final : public testing::ForwardingLoopback {
 public:
  explicit LateStateBackend(int periods_to_state)
      : ForwardingLoopback(kLoopback), periods_to_state_(periods_to_state) {}
  std::string_view name() const override { return "late-state"; }
  hardware::Result power(bool on) override {
    periods_ = 0;
    return robot_.power(on);
  }
  hardware::Result read(hardware::JointState& state) override {
    if (periods_to_state_ < 0 || periods_ < periods_to_state_) {
      return hardware::Result::stale_state;
    }
    return robot_.read(state);
  }
  hardware::Result wait_for_period() override {
    ++periods_;
    return robot_.wait_for_period();
  }

 private:
  int periods_to_state_;
  int periods_ = 0;
};

TEST(BridgeStartup, WaitsPeriodsForTheFirstStateAndNamesTheBackendWhenNoneComes) {
  testing::use_loopback_profile();
  BridgeConfig config;
  config.domain_id = testing::unique_domain(70);
  config.topic_suffix = testing::unique_suffix("startup");
  {
    Guarded robot(std::make_unique<LateStateBackend>(3));
    Bridge bridge(robot.hardware, config);
    std::atomic<bool> stop{false};
    EXPECT_NO_THROW(bridge.run(stop, 0.05));
    EXPECT_GT(bridge.status().servo_ticks, 0u);
  }
  {
    Guarded robot(std::make_unique<LateStateBackend>(-1));
    Bridge bridge(robot.hardware, config);
    std::atomic<bool> stop{false};
    try {
      bridge.run(stop, 0.05);
      ADD_FAILURE() << "a robot without state must not start";
    } catch (const std::runtime_error& error) {
      EXPECT_NE(std::string(error.what()).find("late-state"), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find("stale"), std::string::npos) << error.what();
    }
  }
}

TEST(AllocationCounter, CountsThisThreadOnly) {
  mcpc::testing::count_allocations_on_this_thread(true);
  const std::uint64_t before = mcpc::testing::counted_allocations();
  auto allocated = std::make_unique<std::vector<double>>(100);
  EXPECT_GE(mcpc::testing::counted_allocations(), before + 2);
  mcpc::testing::count_allocations_on_this_thread(false);
}

TEST_F(InProcessBridge, StoppedRobotDoesNotJumpToAFarReference) {
  std::uint64_t seq = primed_seq;
  stream(seq, 0.0, 0.2);
  ASSERT_TRUE(wait_for([&] { return bridge->status().mode == dds::BridgeMode::stopped; }, 3.0));
  const dds::BridgeStatusMessage stopped = bridge->status();
  stream(seq, 1.0, 0.2);  // 1 rad from the measured position, the guard is 0.05 rad
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const dds::BridgeStatusMessage status = bridge->status();
  EXPECT_EQ(status.mode, dds::BridgeMode::stopped);
  EXPECT_EQ(status.resumes, stopped.resumes);
  EXPECT_NE(status.last_event.find("not starting or resuming"), std::string::npos)
      << status.last_event;
  EXPECT_FALSE(backend.servo_on());
}

TEST_F(InProcessBridge, RejectedReferencesNeverReachTheHardware) {
  std::uint64_t seq = primed_seq;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto period = std::chrono::milliseconds(15);
  int bad = 0;
  for (int i = 0; i < 140; ++i) {
    dds::JointReference r = reference(++seq, 0.02);
    switch (i % 7) {
      case 1:
        r.position_rad.resize(kJoints - 1);
        break;
      case 2:
        r.velocity_rad_s[3] = nan;
        break;
      case 3:
        r.position_rad[4] = 2.5;
        break;
      case 4:
        r.velocity_rad_s[0] = 6.0;
        break;
      case 5:
        r.torque_ff_nm[0] = -101.0;
        break;
      case 6:
        r.gain_scale = -0.1;
        break;
      default:
        break;
    }
    if (i % 7 != 0) ++bad;
    references->publish(r);
    // Give the receive thread time to take each one (KEEP_LAST(1) keeps only the newest), even
    // on a loaded machine: the counts below are exact.
    std::this_thread::sleep_for(period);
  }
  ASSERT_TRUE(
      wait_for([&] { return bridge->status().references_received >= primed_received + 140; }, 3.0))
      << bridge->status().references_received - primed_received;
  const dds::BridgeStatusMessage status = bridge->status();
  EXPECT_EQ(status.rejected_joint_count, 20u);
  EXPECT_EQ(status.rejected_non_finite, 20u);
  EXPECT_EQ(status.rejected_position_limit, 20u);
  EXPECT_EQ(status.rejected_velocity_limit, 20u);
  EXPECT_EQ(status.rejected_torque_limit, 20u);
  EXPECT_EQ(status.rejected_gain_scale, 20u);
  EXPECT_EQ(bad, 120);
  EXPECT_EQ(backend.invalid_writes(), 0u);
  EXPECT_GT(backend.writes(), 0u);
}

// The bridge streams through the HardwareInterface, its watchdog stop latches the interface's
// alarm, and a fresh reference clears it and activates the servos again.
TEST(GuardedBridge, StreamsStopsAndResumesThroughTheHardwareInterface) {
  testing::use_loopback_profile();
  LoopbackRobot loopback;
  LoopbackBackend& robot = loopback.loopback;
  hardware::HardwareInterface& hardware = loopback.guarded.hardware;

  BridgeConfig config;
  config.domain_id = testing::unique_domain(60);
  config.topic_suffix = testing::unique_suffix("guarded");
  config.stop_after_s = 0.2;
  config.status_period_s = 0.05;
  Bridge bridge(hardware, config);
  std::atomic<bool> stop{false};
  std::thread servo([&] { bridge.run(stop); });
  // Stops and joins the servo thread however the test ends (a failed ASSERT returns early).
  struct Joiner {
    std::atomic<bool>& stop;
    std::thread& servo;
    ~Joiner() {
      stop = true;
      if (servo.joinable()) servo.join();
    }
  } joiner{stop, servo};

  dds::Participant controller(config.domain_id);
  dds::JointReference reference;
  reference.resize_joints(kJoints);
  dds::Publisher<dds::JointReference> references(
      controller, dds::topics::joint_reference(config.topic_suffix), config.reliability, reference);
  ASSERT_TRUE(references.wait_for_matched(1, 10.0));
  ASSERT_TRUE(wait_for([&] { return bridge.status().controllers_matched == 1; }, 10.0));
  const auto stream = [&](std::uint64_t first, int count) {
    for (int i = 0; i < count; ++i) {
      reference.seq = first + static_cast<std::uint64_t>(i);
      references.publish(reference);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  };
  stream(1, 60);
  EXPECT_EQ(hardware.state(), hardware::LifecycleState::active);
  EXPECT_GT(robot.writes(), 0u);
  ASSERT_TRUE(wait_for([&] { return bridge.status().mode == dds::BridgeMode::stopped; }, 3.0));
  EXPECT_NE(hardware.alarms() & hardware::alarm_controlled_stop, 0u);
  EXPECT_NE(hardware.state(), hardware::LifecycleState::active);
  stream(61, 60);
  // A resume from the stop; on a loaded machine a late reference of this test can add a hold and
  // another resume, so at least one of each.
  ASSERT_TRUE(wait_for([&] { return bridge.status().resumes >= 1; }, 3.0));
  EXPECT_EQ(hardware.state(), hardware::LifecycleState::active);
  EXPECT_GE(bridge.status().watchdog_stops, 1u);
  stop = true;
  servo.join();
  EXPECT_EQ(robot.invalid_writes(), 0u);
}

}  // namespace
}  // namespace mcpc::bridge
