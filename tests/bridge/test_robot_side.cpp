// The bridge on the mock robot, in one process over DDS loopback: rt/mcpc/base_state carries the
// estimator's output, rt/mcpc/base_truth MuJoCo's ground truth; the motion's own time, the push
// and the robot's readiness in the bridge status.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <thread>

#include "bridge_test_support.hpp"
#include "mcpc/bridge/bridge.hpp"
#include "mcpc/hardware/mock/mujoco_robot.hpp"

namespace mcpc::bridge {
namespace {

hardware::mock::MockOptions mock_options() {
  hardware::mock::MockOptions o =
      hardware::mock::load_mock_options(std::string(MCPC_CONFIG_DIR) + "/hardware/mock.yaml");
  o.realtime = true;  // the bridge's servo period is the robot's
  o.crane_release_after_s = 0.6;
  o.crane_lower_s = 0.3;
  return o;
}

struct MockBridge {
  explicit MockBridge(const std::string& test, int offset) {
    testing::use_loopback_profile();
    const hardware::mock::MockOptions options = mock_options();
    auto backend = std::make_unique<hardware::mock::MockBackend>(options);
    hardware::SafetyConfig safety = backend->robot().servo_map().safety;
    safety.servo_on_ramp_s = 0.5;
    const auto gains = backend->robot().gains();
    half_sitting = backend->robot().half_sitting();
    robot = std::make_unique<hardware::HardwareInterface>(std::move(backend), safety);
    robot->set_gains(gains);
    robot->configure();
    config.domain_id = testing::unique_domain(offset);
    config.topic_suffix = testing::unique_suffix(test);
    config.stop_after_s = 5.0;
    config.robot_yaml = options.robot_yaml;
    bridge = std::make_unique<Bridge>(*robot, config);
  }
  void start() {
    thread = std::thread([this] { bridge->run(stop); });
  }
  ~MockBridge() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  std::unique_ptr<hardware::HardwareInterface> robot;
  BridgeConfig config;
  std::unique_ptr<Bridge> bridge;
  std::vector<double> half_sitting;
  std::atomic<bool> stop{false};
  std::thread thread;
};

TEST(RobotSide, PublishesTheEstimateOnBaseStateAndTheTruthOnBaseTruth) {
  MockBridge rig("robot_side_topics", 71);
  ASSERT_TRUE(rig.bridge->publishes_estimate());
  dds::Participant participant(rig.config.domain_id);
  dds::BaseStateMessage prototype;
  prototype.contacts.resize(4);
  dds::Subscriber<dds::BaseStateMessage> estimate(participant,
                                                  dds::topics::base_state(rig.config.topic_suffix),
                                                  rig.config.reliability, prototype);
  dds::Subscriber<dds::BaseStateMessage> truth(participant,
                                               dds::topics::base_truth(rig.config.topic_suffix),
                                               rig.config.reliability, prototype);
  rig.start();
  ASSERT_TRUE(estimate.wait_for_matched(1, 5.0));
  ASSERT_TRUE(truth.wait_for_matched(1, 5.0));
  // 2 s: the ramp, the crane lowered, standing.
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  dds::BaseStateMessage e, t;
  ASSERT_TRUE(testing::wait_for([&] { return estimate.take_latest(e); }, 2.0));
  ASSERT_TRUE(testing::wait_for([&] { return truth.take_latest(t); }, 2.0));
  EXPECT_GT(estimate.received(), 100u);
  EXPECT_GT(truth.received(), 100u);
  // The estimate names the four force sensors, the truth the mock's contact bodies (the feet).
  ASSERT_EQ(e.contacts.size(), 4u);
  EXPECT_EQ(e.contacts[0].frame_id, "right_foot");
  EXPECT_EQ(e.contacts[3].frame_id, "left_hand");
  ASSERT_EQ(t.contacts.size(), 2u);
  EXPECT_TRUE(e.contacts[0].in_contact && e.contacts[1].in_contact);
  EXPECT_FALSE(e.contacts[2].in_contact || e.contacts[3].in_contact);
  EXPECT_TRUE(t.contacts[0].in_contact && t.contacts[1].in_contact);
  // Standing: the estimate within 1 cm of the truth (the bound of test_estimator's squat, 7 mm,
  // plus the two messages being up to a period apart at a few mm/s of sway).
  double d = 0.0;
  for (std::size_t i = 0; i < 3; ++i) d += std::pow(e.position_m[i] - t.position_m[i], 2);
  EXPECT_LT(std::sqrt(d), 0.01);
  // Stamped with CLOCK_MONOTONIC (the robot side's clock), within the last second.
  const std::int64_t now = rt::monotonic_ns();
  EXPECT_LT(now - e.stamp_ns, 1'000'000'000);
  EXPECT_GE(now, e.stamp_ns);
  const dds::BridgeStatusMessage status = rig.bridge->status();
  EXPECT_TRUE(status.robot_ready);
  EXPECT_FALSE(status.fallen);
  EXPECT_EQ(status.motion_time_s, -1.0) << "no plan streamed yet";
}

TEST(RobotSide, MotionTimeStartsWithThePlanAfterTheCraneAndThePushComesAtItsTime) {
  MockBridge rig("robot_side_push", 72);
  rig.bridge->schedule_push(parse_push("40@0.5:-y"));
  dds::Participant participant(rig.config.domain_id);
  dds::JointReference reference;
  reference.resize_joints(rig.half_sitting.size());
  reference.position_rad = rig.half_sitting;
  dds::Publisher<dds::JointReference> references(
      participant, dds::topics::joint_reference(rig.config.topic_suffix), rig.config.reliability,
      reference, dds::SendMode::direct);
  rig.start();
  ASSERT_TRUE(references.wait_for_matched(1, 5.0));
  // Hold half-sitting with plan_id 0 until the robot is ready, then stream "plan 1".
  std::uint64_t seq = 0;
  bool plan_started = false;
  double motion_time_at_push = -1.0;
  const std::int64_t end = rt::monotonic_ns() + 5'000'000'000;
  while (rt::monotonic_ns() < end) {
    const dds::BridgeStatusMessage status = rig.bridge->status();
    if (!plan_started && status.robot_ready) plan_started = true;
    if (!plan_started) {
      EXPECT_EQ(status.motion_time_s, -1.0);
    }
    if (status.pushes_applied == 1 && motion_time_at_push < 0.0) {
      motion_time_at_push = status.motion_time_s;
    }
    if (status.motion_time_s > 1.0) break;
    reference.seq = ++seq;
    reference.plan_id = plan_started ? 1 : 0;
    reference.active_contacts = 0b11;
    reference.stamp_ns = rt::system_ns();
    references.publish(reference);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const dds::BridgeStatusMessage status = rig.bridge->status();
  ASSERT_TRUE(plan_started);
  EXPECT_GT(status.motion_time_s, 1.0);
  EXPECT_EQ(status.pushes_applied, 1u);
  // Seen within a status poll (5 ms) of the push's time.
  EXPECT_GE(motion_time_at_push, 0.5);
  EXPECT_LT(motion_time_at_push, 0.6);
  EXPECT_FALSE(status.fallen) << "40 N for 0.1 s does not topple a standing robot";
}

TEST(RobotSide, ParsesPushesAndNamesWhatIsWrong) {
  const Push p = parse_push("60@2.5");
  EXPECT_EQ(p.force_n, 60.0);
  EXPECT_EQ(p.at_s, 2.5);
  EXPECT_EQ(p.direction, (std::array<double, 2>{1.0, 0.0}));
  EXPECT_EQ(p.duration_s, 0.1);
  EXPECT_EQ(parse_push("10@0:-y").direction, (std::array<double, 2>{0.0, -1.0}));
  for (const char* bad : {"60", "x@1", "60@", "-5@1", "60@-1", "60@1:+z", "60@1s"}) {
    EXPECT_THROW(parse_push(bad), std::invalid_argument) << bad;
  }
  try {
    parse_push("60@1:up");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'up'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(parse_base_source("truth"), BaseSource::truth);
  EXPECT_THROW(parse_base_source("guess"), std::invalid_argument);
}

}  // namespace
}  // namespace mcpc::bridge
