// Small owners of Cyclone DDS C handles (participant, topic, writer, reader, waitset, conditions,
// QoS, listeners) that release them on scope exit, and the QoS profile of mcpc's control topics.
//
// Construction throws DdsError naming the operation and DDS's return code: it happens at set-up.
// Handles are move-only. Deleting a participant deletes its children; the owners of the children
// are declared after the participant's owner wherever they live, so they go first.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace mcpc::dds {

class DdsError : public std::runtime_error {
 public:
  DdsError(std::string_view operation, dds_return_t code);
  dds_return_t code() const { return code_; }

 private:
  dds_return_t code_;
};

// Returns `result` when it is a handle or success, throws DdsError when it is a DDS error code.
dds_return_t check(dds_return_t result, std::string_view operation);

// Owns one entity handle; dds_delete on destruction.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  ~Entity() { reset(); }
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }
  void reset() noexcept;

 private:
  dds_entity_t handle_ = 0;
};

// Owns a dds_qos_t.
class Qos {
 public:
  Qos();
  ~Qos();
  Qos(Qos&& other) noexcept : qos_(std::exchange(other.qos_, nullptr)) {}
  Qos& operator=(Qos&& other) noexcept {
    std::swap(qos_, other.qos_);
    return *this;
  }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

// Owns a dds_listener_t; callbacks receive `arg`. Callbacks run on Cyclone's threads: they may
// read statuses and update atomics, never create or delete entities (docs/architecture.md).
class Listener {
 public:
  explicit Listener(void* arg);
  ~Listener();
  Listener(Listener&& other) noexcept : listener_(std::exchange(other.listener_, nullptr)) {}
  Listener& operator=(Listener&& other) noexcept {
    std::swap(listener_, other.listener_);
    return *this;
  }
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;
  dds_listener_t* get() const { return listener_; }

 private:
  dds_listener_t* listener_;
};

enum class Reliability : std::uint8_t { reliable, best_effort };
std::string_view to_string(Reliability reliability);
Reliability parse_reliability(std::string_view text);  // "reliable" | "best_effort"; throws

// QoS of the control topics (docs/architecture.md, real-time rules): KEEP_LAST(1), VOLATILE, and
// the given reliability, which must be the same at both ends. Latency budget, deadline and
// liveliness stay at their defaults (0 / infinite / automatic): watchdogs in the application are
// the safety mechanism, and non-default values either make writers asynchronous or fail to match.
Qos control_qos(Reliability reliability);

// DDS QoS policy id (dds_qos_policy_id_t) as a name, for logs.
std::string_view qos_policy_name(std::int32_t policy_id);

class Participant : public Entity {
 public:
  // `domain_id` DDS_DOMAIN_DEFAULT takes the domain of the configuration (CYCLONEDDS_URI).
  explicit Participant(dds_domainid_t domain_id);
};

class Topic : public Entity {
 public:
  Topic(const Participant& participant, const dds_topic_descriptor_t& descriptor,
        const std::string& name, const Qos& qos);
};

class Writer : public Entity {
 public:
  Writer(const Participant& participant, const Topic& topic, const Qos& qos,
         const Listener* listener);
};

class Reader : public Entity {
 public:
  Reader(const Participant& participant, const Topic& topic, const Qos& qos,
         const Listener* listener);
};

// Triggers on any sample in the reader (any sample, view and instance state).
class ReadCondition : public Entity {
 public:
  explicit ReadCondition(const Reader& reader);
};

class GuardCondition : public Entity {
 public:
  explicit GuardCondition(const Participant& participant);
  void trigger();
};

class Waitset : public Entity {
 public:
  explicit Waitset(const Participant& participant);
  void attach(const Entity& condition, dds_attach_t tag);
  // Blocks until a condition triggers or `timeout` passes; returns the number of triggered
  // conditions (0 on timeout) and writes their tags into `triggered`.
  dds_return_t wait(dds_attach_t* triggered, std::size_t capacity, dds_duration_t timeout);
};

}  // namespace mcpc::dds
