#include "mcpc/bridge/reference_validator.hpp"

#include <cmath>
#include <sstream>

namespace mcpc::bridge {

std::string_view to_string(RejectReason reason) {
  switch (reason) {
    case RejectReason::stale:
      return "stale_sequence";
    case RejectReason::joint_count:
      return "joint_count";
    case RejectReason::non_finite:
      return "non_finite";
    case RejectReason::position_limit:
      return "position_limit";
    case RejectReason::velocity_limit:
      return "velocity_limit";
    case RejectReason::torque_limit:
      return "torque_limit";
    case RejectReason::gain_scale:
      return "gain_scale";
  }
  return "unknown";
}

std::string describe(const Rejection& rejection, const dds::JointReference& reference) {
  std::ostringstream text;
  text << "reference seq " << reference.seq << " (plan " << reference.plan_id
       << ") rejected: " << to_string(rejection.reason);
  switch (rejection.reason) {
    case RejectReason::joint_count:
      text << " (an array has " << rejection.value << " entries)";
      break;
    case RejectReason::stale:
    case RejectReason::gain_scale:
      text << " (" << rejection.value << ")";
      break;
    default:
      text << " at joint " << rejection.joint << " (" << rejection.value << ")";
      break;
  }
  return text.str();
}

ReferenceValidator::ReferenceValidator(std::vector<hardware::JointLimits> limits)
    : limits_(std::move(limits)) {}

std::optional<Rejection> ReferenceValidator::check(
    const dds::JointReference& reference) const noexcept {
  const std::size_t n = limits_.size();
  for (const auto* values :
       {&reference.position_rad, &reference.velocity_rad_s, &reference.torque_ff_nm}) {
    if (values->size() != n) {
      return Rejection{RejectReason::joint_count, 0, static_cast<double>(values->size())};
    }
  }
  if (!std::isfinite(reference.gain_scale)) {
    return Rejection{RejectReason::non_finite, 0, reference.gain_scale};
  }
  for (std::size_t j = 0; j < n; ++j) {
    for (const double value :
         {reference.position_rad[j], reference.velocity_rad_s[j], reference.torque_ff_nm[j]}) {
      if (!std::isfinite(value)) return Rejection{RejectReason::non_finite, j, value};
    }
  }
  for (std::size_t j = 0; j < n; ++j) {
    const hardware::JointLimits& limit = limits_[j];
    const double q = reference.position_rad[j];
    if (q < limit.position_min || q > limit.position_max) {
      return Rejection{RejectReason::position_limit, j, q};
    }
    if (std::abs(reference.velocity_rad_s[j]) > limit.velocity_max) {
      return Rejection{RejectReason::velocity_limit, j, reference.velocity_rad_s[j]};
    }
    if (std::abs(reference.torque_ff_nm[j]) > limit.effort_max) {
      return Rejection{RejectReason::torque_limit, j, reference.torque_ff_nm[j]};
    }
  }
  if (reference.gain_scale < 0.0 || reference.gain_scale > 1.0) {
    return Rejection{RejectReason::gain_scale, 0, reference.gain_scale};
  }
  return std::nullopt;
}

}  // namespace mcpc::bridge
