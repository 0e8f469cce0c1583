// Typed, decoupled DDS endpoints for the messages of messages.hpp.
//
// Publisher<M>::publish() and Subscriber<M>::take_latest() are what real-time threads call: they
// copy into or out of an rt::LatestSlot (mcpc/rt/handoff.hpp) and never wait on DDS. A sender
// thread owned by the publisher does the dds_write; a receive thread owned by the subscriber waits
// on a waitset, takes every sample (on loan), converts it, runs the optional filter and hands the
// newest accepted value over. Matching and incompatible-QoS statuses are counted and logged by
// listeners.
//
// M is one of JointReference, JointStateMessage, BaseStateMessage, ControllerStatusMessage,
// BridgeStatusMessage (explicitly instantiated in endpoint.cpp).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "mcpc/dds/entities.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/handoff.hpp"
#include "mcpc/rt/latency_histogram.hpp"
#include "mcpc/rt/thread.hpp"

namespace mcpc::dds {

// What DDS said about an endpoint; written by listener threads, read by anyone.
struct EndpointStatus {
  std::atomic<std::uint32_t> matched{0};           // currently matched remote endpoints
  std::atomic<std::uint32_t> matched_total{0};     // ever matched
  std::atomic<std::uint32_t> incompatible_qos{0};  // remote endpoints refused for their QoS
  std::atomic<std::int32_t> last_incompatible_policy{-1};
};

// Per-sample information the filter of a Subscriber sees.
struct SampleMeta {
  dds_instance_handle_t publication_handle = 0;  // identifies the remote writer
  std::int64_t source_timestamp_ns = 0;
};

// Who calls dds_write for a Publisher. `decoupled` (the default, and what real-time threads
// use): publish() fills a slot and the publisher's own sender thread writes. `direct`: publish()
// converts and writes on the caller's thread, one thread hand-over less; for threads that may
// block for the duration of a dds_write (a controller's planning loop, a benchmark's pinger),
// never for the servo thread.
enum class SendMode : std::uint8_t { decoupled, direct };

template <class Message>
class Publisher {
 public:
  // `prototype` gives the shape (vector sizes) of every message published.
  Publisher(const Participant& participant, const std::string& topic_name, Reliability reliability,
            const Message& prototype, SendMode send_mode = SendMode::decoupled);
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  // Decoupled: real-time safe; copies `message` into the slot and wakes the sender thread. A
  // message not yet sent when the next arrives is superseded (KEEP_LAST 1 semantics) and counted.
  // Direct: writes `message` before returning (allocation-free; takes Cyclone's locks).
  void publish(const Message& message) noexcept;

  // Gives the sender thread SCHED_FIFO at `priority`; false when the system refuses or the
  // publisher is direct (it has no thread).
  bool set_thread_priority(int priority);

  // Set-up helper (blocks): waits until `count` readers are matched or `timeout_s` passes.
  bool wait_for_matched(std::uint32_t count, double timeout_s) const;

  const EndpointStatus& status() const;
  std::uint64_t written() const;       // successful dds_write calls
  std::uint64_t write_errors() const;  // failed dds_write calls
  std::uint64_t superseded() const;
  std::int64_t max_write_ns() const;  // longest dds_write so far
  // Decoupled: from publish() to the sender thread's dds_write of that message (the hand-over's
  // wake-up); empty for direct publishers.
  const rt::LatencyHistogram& handover_latency() const;
  dds_entity_t writer_handle() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Where a Subscriber takes its samples. `waitset` (the default): its own thread waits on a
// waitset and takes them; its reader keeps the last 8 samples (not 1), so that two deliveries
// before the thread runs do not replace one another. `listener`: Cyclone's receive thread takes
// each sample in the data-available listener right after delivering it, so a KEEP_LAST(1) sample
// can never be replaced before it is taken, and one thread hand-over less; the filter then runs
// on Cyclone's thread (it must not create or delete entities).
enum class ReceiveMode : std::uint8_t { waitset, listener };
ReceiveMode parse_receive_mode(const std::string& text);  // "waitset" | "listener"; throws
const char* to_string(ReceiveMode mode);

template <class Message>
class Subscriber {
 public:
  // Runs on the receive thread for every valid sample; returning false drops it.
  using Filter = std::function<bool(const Message&, const SampleMeta&)>;

  Subscriber(const Participant& participant, const std::string& topic_name, Reliability reliability,
             const Message& prototype, Filter filter = {},
             ReceiveMode receive_mode = ReceiveMode::waitset);
  ~Subscriber();
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;

  // Real-time safe: copies the newest accepted message into `out` when one arrived since the
  // last call and returns true. `out` shaped like the prototype makes the copy allocation-free.
  bool take_latest(Message& out) noexcept;

  // Counts accepted messages; other threads wait on it (EventCounter::wait_until).
  const rt::EventCounter& arrivals() const;

  bool wait_for_matched(std::uint32_t count, double timeout_s) const;

  // Gives the receive thread SCHED_FIFO at `priority`; false when the system refuses.
  bool set_thread_priority(int priority);

  const EndpointStatus& status() const;
  std::uint64_t received() const;    // valid samples taken from DDS
  std::uint64_t accepted() const;    // of which the filter accepted
  std::uint64_t superseded() const;  // accepted but replaced before take_latest() saw them
  dds_entity_t reader_handle() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mcpc::dds
