// The controller's end of a running bridge (`mcpc bridge`, bridge.hpp): subscribes to the joint
// states and the base state it publishes and publishes joint references to it, on one DDS
// participant of its own. `mcpc replay` streams motions through it (remote_replay.hpp); the
// preview controller's sessions will stream their references through it too. It is its own
// target (mcpc_bridge_client: dds, rt), so that a controller links it without the robot-side loop.
//
// connect() sizes every message from the bridge's first joint state; after it, take_state(),
// take_base() and send() copy values of the same shape and allocate nothing (endpoint.hpp).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "mcpc/dds/endpoint.hpp"
#include "mcpc/dds/entities.hpp"
#include "mcpc/dds/messages.hpp"

namespace mcpc::bridge {

struct BridgeClientOptions {
  int domain = -1;  // −1: the domain of CYCLONEDDS_URI
  std::string topic_suffix;
  dds::Reliability reliability = dds::Reliability::reliable;
};

class BridgeClient {
 public:
  explicit BridgeClient(const BridgeClientOptions& options);
  ~BridgeClient();
  BridgeClient(const BridgeClient&) = delete;
  BridgeClient& operator=(const BridgeClient&) = delete;

  // Waits up to `timeout_s` (polling every 10 ms) for the bridge's first joint state and, with
  // `need_base`, its first base state; then until the bridge subscribes to the references. Throws
  // std::runtime_error naming the topic that stayed silent and the likely cause.
  void connect(double timeout_s, bool need_base = true);
  bool connected() const { return references_ != nullptr; }

  // The bridge's joint names, in the order of every state and reference (after connect()).
  const std::vector<std::string>& joint_names() const { return state_.name; }

  // Takes the newest joint (base) state into state() (base()); false when none arrived since the
  // last take, leaving the previous one in place. Real-time safe.
  bool take_state() noexcept { return states_.take_latest(state_); }
  bool take_base() noexcept { return bases_.take_latest(base_); }
  const dds::JointStateMessage& state() const { return state_; }
  const dds::BaseStateMessage& base() const { return base_; }

  // Publishes one reference: the next sequence number (from 1), plan id 1, full gains, stamped
  // with the system time. Each span holds joint_names().size() values. Real-time safe after
  // connect().
  void send(std::span<const double> position_rad, std::span<const double> velocity_rad_s,
            std::span<const double> torque_ff_nm) noexcept {
    send(position_rad, velocity_rad_s, torque_ff_nm, 1);
  }
  // The same with the id of the plan the reference was sampled from (the reference sampler's)
  // and the contact bodies active at its instant (bit i: the scenario's contacts[i]; 0: not
  // known, the robot side then checks no contact body against the phase).
  void send(std::span<const double> position_rad, std::span<const double> velocity_rad_s,
            std::span<const double> torque_ff_nm, std::uint64_t plan_id,
            std::uint32_t active_contacts = 0) noexcept;

  // The client's DDS participant, for a controller's further endpoints (e.g. the bridge status).
  const dds::Participant& participant() const { return participant_; }
  const BridgeClientOptions& options() const { return options_; }

  const std::string& joint_states_topic() const { return joint_states_topic_; }
  std::uint64_t references_sent() const { return reference_.seq; }
  // References replaced in the publisher's slot before its thread wrote them.
  std::uint64_t references_superseded() const;

 private:
  BridgeClientOptions options_;
  std::string joint_states_topic_;
  dds::Participant participant_;
  dds::JointStateMessage state_;
  dds::BaseStateMessage base_;
  dds::Subscriber<dds::JointStateMessage> states_;
  dds::Subscriber<dds::BaseStateMessage> bases_;
  dds::JointReference reference_;
  std::unique_ptr<dds::Publisher<dds::JointReference>> references_;  // created by connect()
};

}  // namespace mcpc::bridge
