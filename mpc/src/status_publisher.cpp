#include "mcpc/mpc/status_publisher.hpp"

#include "mcpc/rt/clock.hpp"

namespace mcpc::mpc {

dds::ControllerStatusMessage status_message(const ControllerStatus& status, std::int64_t stamp_ns) {
  dds::ControllerStatusMessage m;
  m.stamp_ns = stamp_ns;
  switch (status.mode) {
    case ControllerMode::idle:
      m.mode = dds::ControllerMode::idle;
      break;
    case ControllerMode::replanning:
      m.mode = dds::ControllerMode::streaming;
      break;
    case ControllerMode::degraded:
    case ControllerMode::finished:
      m.mode = dds::ControllerMode::holding;
      break;
  }
  m.plan_id = status.plan_id;
  m.last_replan_ns = status.last_replan_end_ns;
  m.last_replan_iterations = static_cast<std::uint32_t>(std::max(0, status.last_iterations));
  m.last_replan_duration_s = 1e-3 * status.last_duration_ms;
  m.worst_constraint_margin = status.last_worst_margin;
  switch (status.last_outcome) {
    case CycleOutcome::failed:
      m.faults = kFaultSolveFailed;
      break;
    case CycleOutcome::deadline:
      m.faults = kFaultDeadline;
      break;
    case CycleOutcome::refused:
      m.faults = kFaultRefused;
      break;
    default:
      m.faults = 0;
      break;
  }
  m.fault_text = status.last_fault;
  return m;
}

StatusPublisher::StatusPublisher(const dds::Participant& participant, dds::Reliability reliability,
                                 const std::string& topic_suffix)
    : publisher_(participant, dds::topics::controller_status(topic_suffix), reliability,
                 dds::ControllerStatusMessage{}, dds::SendMode::direct) {}

void StatusPublisher::publish(const ControllerStatus& status) noexcept {
  // The controller's thread (not real time): building the message may allocate its text.
  try {
    message_ = status_message(status, rt::system_ns());
  } catch (...) {
    return;
  }
  publisher_.publish(message_);
}

}  // namespace mcpc::mpc
