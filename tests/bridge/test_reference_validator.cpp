// The reference validator, in one process without DDS traffic.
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

#include "mcpc/bridge/reference_validator.hpp"

namespace mcpc::bridge {
namespace {

class Validator : public ::testing::Test {
 protected:
  static constexpr std::size_t kJoints = 6;
  ReferenceValidator validator{std::vector<hardware::JointLimits>(kJoints, {-1.0, 2.0, 3.0, 50.0})};

  dds::JointReference valid() const {
    dds::JointReference reference;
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
    std::function<void(dds::JointReference&)> spoil;
  };
  const std::vector<Case> cases = {
      {RejectReason::joint_count, [](dds::JointReference& r) { r.position_rad.pop_back(); }},
      {RejectReason::joint_count, [](dds::JointReference& r) { r.torque_ff_nm.push_back(0.0); }},
      {RejectReason::non_finite, [&](dds::JointReference& r) { r.velocity_rad_s[3] = nan; }},
      {RejectReason::non_finite, [](dds::JointReference& r) { r.position_rad[0] = INFINITY; }},
      {RejectReason::non_finite, [&](dds::JointReference& r) { r.gain_scale = nan; }},
      {RejectReason::position_limit, [](dds::JointReference& r) { r.position_rad[2] = 2.5; }},
      {RejectReason::position_limit, [](dds::JointReference& r) { r.position_rad[5] = -1.01; }},
      {RejectReason::velocity_limit, [](dds::JointReference& r) { r.velocity_rad_s[1] = -3.5; }},
      {RejectReason::torque_limit, [](dds::JointReference& r) { r.torque_ff_nm[4] = 51.0; }},
      {RejectReason::gain_scale, [](dds::JointReference& r) { r.gain_scale = 1.2; }},
  };
  for (const Case& c : cases) {
    dds::JointReference reference = valid();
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
    dds::JointReference reference = valid();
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

}  // namespace
}  // namespace mcpc::bridge
