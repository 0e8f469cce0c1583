// The preview controller's status on DDS (mcpc_msgs ControllerStatus_, rt/mcpc/controller_status):
// the producer the idl's message had not had. Published from the controller's own thread after
// each cycle (a direct publisher: the dds_write on that thread, never on the sampler's).
#pragma once

#include <cstdint>
#include <string>

#include "mcpc/dds/endpoint.hpp"
#include "mcpc/dds/messages.hpp"
#include "mcpc/mpc/preview_controller.hpp"

namespace mcpc::mpc {

// ControllerStatus_.faults: what the last cycle's window was dropped for (one bit at most).
inline constexpr std::uint32_t kFaultSolveFailed = 1u << 0;  // no feasible point, or not built
inline constexpr std::uint32_t kFaultDeadline = 1u << 1;     // stopped infeasible, or late
inline constexpr std::uint32_t kFaultRefused = 1u << 2;      // the check (or the verifier) refused

// The message of a status: mode idle → CONTROLLER_IDLE, replanning → STREAMING, degraded (the
// executing plan goes on without a new window) and finished (it runs out at rest) → HOLDING;
// last_replan the system time the last cycle ended; faults the bits above; fault_text the last
// dropped window's reason.
dds::ControllerStatusMessage status_message(const ControllerStatus& status, std::int64_t stamp_ns);

class StatusPublisher {
 public:
  StatusPublisher(const dds::Participant& participant, dds::Reliability reliability,
                  const std::string& topic_suffix = {});
  void publish(const ControllerStatus& status) noexcept;
  const dds::Publisher<dds::ControllerStatusMessage>& publisher() const { return publisher_; }

 private:
  dds::Publisher<dds::ControllerStatusMessage> publisher_;
  dds::ControllerStatusMessage message_;
};

}  // namespace mcpc::mpc
