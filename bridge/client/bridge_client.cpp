#include "mcpc/bridge/bridge_client.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "mcpc/rt/clock.hpp"

namespace mcpc::bridge {
namespace {

dds_domainid_t domain_of(int domain) {
  return domain < 0 ? DDS_DOMAIN_DEFAULT : static_cast<dds_domainid_t>(domain);
}

}  // namespace

BridgeClient::BridgeClient(const BridgeClientOptions& options)
    : options_(options),
      joint_states_topic_(dds::topics::joint_states(options.topic_suffix)),
      participant_(domain_of(options.domain)),
      states_(participant_, joint_states_topic_, options.reliability, state_),
      bases_(participant_, dds::topics::base_state(options.topic_suffix), options.reliability,
             base_) {}

BridgeClient::~BridgeClient() = default;

void BridgeClient::connect(double timeout_s, bool need_base) {
  bool have_state = false, have_base = false;
  for (double waited = 0.0; waited < timeout_s && !(have_state && (have_base || !need_base));
       waited += 0.01) {
    have_state = take_state() || have_state;
    have_base = take_base() || have_base;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!have_state) {
    throw std::runtime_error("no joint states on " + joint_states_topic_ + " within " +
                             std::to_string(timeout_s) +
                             " s: is `mcpc bridge` running on the same domain?");
  }
  if (need_base && !have_base) {
    throw std::runtime_error("no base state on " + dds::topics::base_state(options_.topic_suffix) +
                             ": the bridge's backend must know the base (--backend mock)");
  }
  reference_.resize_joints(state_.name.size());
  references_ = std::make_unique<dds::Publisher<dds::JointReference>>(
      participant_, dds::topics::joint_reference(options_.topic_suffix), options_.reliability,
      reference_);
  if (!references_->wait_for_matched(1, timeout_s)) {
    throw std::runtime_error("the bridge did not subscribe to " +
                             dds::topics::joint_reference(options_.topic_suffix));
  }
}

void BridgeClient::send(std::span<const double> position_rad,
                        std::span<const double> velocity_rad_s,
                        std::span<const double> torque_ff_nm, std::uint64_t plan_id,
                        std::uint32_t active_contacts) noexcept {
  if (!references_) return;
  ++reference_.seq;
  reference_.plan_id = plan_id;
  reference_.active_contacts = active_contacts;
  reference_.stamp_ns = rt::system_ns();
  const auto copy = [](std::span<const double> from, std::vector<double>& to) {
    std::copy_n(from.begin(), std::min(from.size(), to.size()), to.begin());
  };
  copy(position_rad, reference_.position_rad);
  copy(velocity_rad_s, reference_.velocity_rad_s);
  copy(torque_ff_nm, reference_.torque_ff_nm);
  reference_.gain_scale = 1.0;
  references_->publish(reference_);
}

std::uint64_t BridgeClient::references_superseded() const {
  return references_ ? references_->superseded() : 0;
}

}  // namespace mcpc::bridge
