// Checks an incoming joint reference against the robot before it may reach the hardware: joint
// count, finite values, position/velocity/torque limits, gain scale in [0, 1]. Runs on the
// bridge's receive thread; allocation-free.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mcpc/dds/messages.hpp"
#include "mcpc/hardware/hardware_interface.hpp"

namespace mcpc::bridge {

enum class RejectReason : std::uint8_t {
  stale,           // sequence number not newer than the last one from the same controller
  joint_count,     // an array does not have the robot's joint count
  non_finite,      // NaN or infinity anywhere
  position_limit,  // a position outside [position_min, position_max]
  velocity_limit,  // |velocity| above velocity_max
  torque_limit,    // |feed-forward torque| above effort_max
  gain_scale,      // outside [0, 1]
};
inline constexpr std::size_t kRejectReasonCount = 7;
std::string_view to_string(RejectReason reason);

struct Rejection {
  RejectReason reason;
  std::size_t joint = 0;  // the offending joint, where there is one
  double value = 0.0;     // the offending value (or the wrong count)
};
std::string describe(const Rejection& rejection, const dds::JointReference& reference);

class ReferenceValidator {
 public:
  explicit ReferenceValidator(std::vector<hardware::JointLimits> limits);

  // nullopt when the reference may be applied; otherwise the first problem found.
  [[nodiscard]] std::optional<Rejection> check(const dds::JointReference& reference) const noexcept;

  std::size_t joint_count() const { return limits_.size(); }

 private:
  std::vector<hardware::JointLimits> limits_;
};

}  // namespace mcpc::bridge
