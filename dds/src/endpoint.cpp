#include "mcpc/dds/endpoint.hpp"

#include <array>
#include <stdexcept>
#include <string>
#include <thread>

#include "mcpc/dds/log.hpp"
#include "mcpc/rt/clock.hpp"
#include "message_traits.hpp"

namespace mcpc::dds {
namespace {

constexpr std::int64_t kSenderPollNs = 100'000'000;  // the sender re-checks for shutdown this often

// Status counters of one endpoint with the name logs use. Its listener callbacks run on Cyclone's
// threads and only update atomics and log.
struct Monitor {
  std::string topic;
  EndpointStatus status;
  void (*data_available)(void* owner) = nullptr;  // set for subscribers in listener mode
  void* owner = nullptr;
};

void count_matched(Monitor& monitor, std::uint32_t current, std::int32_t change, const char* peer) {
  monitor.status.matched.store(current, std::memory_order_relaxed);
  if (change > 0) monitor.status.matched_total.fetch_add(1, std::memory_order_relaxed);
  if (change != 0) {
    log_line(monitor.topic + ": " + peer + (change > 0 ? " matched" : " gone") + ", " +
             std::to_string(current) + " now");
  }
}

void count_incompatible(Monitor& monitor, std::uint32_t total, std::uint32_t policy,
                        const char* side) {
  monitor.status.incompatible_qos.store(total, std::memory_order_relaxed);
  monitor.status.last_incompatible_policy.store(static_cast<std::int32_t>(policy),
                                                std::memory_order_relaxed);
  log_line(monitor.topic + ": " + side + " incompatible QoS (policy " +
           std::string(qos_policy_name(static_cast<std::int32_t>(policy))) + "), " +
           std::to_string(total) + " so far");
}

void on_publication_matched(dds_entity_t /*writer*/, const dds_publication_matched_status_t status,
                            void* arg) {
  count_matched(*static_cast<Monitor*>(arg), status.current_count, status.current_count_change,
                "reader");
}

void on_offered_incompatible_qos(dds_entity_t /*writer*/,
                                 const dds_offered_incompatible_qos_status_t status, void* arg) {
  count_incompatible(*static_cast<Monitor*>(arg), status.total_count, status.last_policy_id,
                     "reader refused: offered");
}

void on_subscription_matched(dds_entity_t /*reader*/,
                             const dds_subscription_matched_status_t status, void* arg) {
  count_matched(*static_cast<Monitor*>(arg), status.current_count, status.current_count_change,
                "writer");
}

void on_requested_incompatible_qos(dds_entity_t /*reader*/,
                                   const dds_requested_incompatible_qos_status_t status,
                                   void* arg) {
  count_incompatible(*static_cast<Monitor*>(arg), status.total_count, status.last_policy_id,
                     "writer refused: requested");
}

Listener writer_listener(Monitor& monitor) {
  Listener listener(&monitor);
  dds_lset_publication_matched(listener.get(), on_publication_matched);
  dds_lset_offered_incompatible_qos(listener.get(), on_offered_incompatible_qos);
  return listener;
}

void on_data_available(dds_entity_t /*reader*/, void* arg) {
  auto& monitor = *static_cast<Monitor*>(arg);
  monitor.data_available(monitor.owner);
}

Listener reader_listener(Monitor& monitor) {
  Listener listener(&monitor);
  dds_lset_subscription_matched(listener.get(), on_subscription_matched);
  dds_lset_requested_incompatible_qos(listener.get(), on_requested_incompatible_qos);
  if (monitor.data_available != nullptr) dds_lset_data_available(listener.get(), on_data_available);
  return listener;
}

bool wait_matched(const EndpointStatus& status, std::uint32_t count, double timeout_s) {
  const std::int64_t deadline = rt::monotonic_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  while (status.matched.load(std::memory_order_relaxed) < count) {
    if (rt::monotonic_ns() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

}  // namespace

ReceiveMode parse_receive_mode(const std::string& text) {
  if (text == "waitset") return ReceiveMode::waitset;
  if (text == "listener") return ReceiveMode::listener;
  throw std::invalid_argument("receive must be 'waitset' or 'listener', not '" + text + "'");
}

const char* to_string(ReceiveMode mode) {
  return mode == ReceiveMode::waitset ? "waitset" : "listener";
}

// ---------------------------------------------------------------------------------------------
// Publisher

template <class Message>
struct Publisher<Message>::Impl {
  using Traits = detail::Traits<Message>;

  Impl(const Participant& participant, const std::string& topic_name, Reliability reliability,
       const Message& prototype, SendMode send_mode)
      : monitor{topic_name, {}},
        listener(writer_listener(monitor)),
        qos(control_qos(reliability)),
        topic(participant, Traits::descriptor(), topic_name, qos),
        writer(participant, topic, qos, &listener),
        slot(prototype),
        scratch(prototype) {
    if (send_mode == SendMode::decoupled) sender = std::thread([this] { run(); });
  }

  ~Impl() {
    stopping.store(true, std::memory_order_release);
    wake.notify();
    if (sender.joinable()) sender.join();
  }

  // The sender thread: waits for a published message and writes the newest one.
  void run() {
    std::uint32_t seen = wake.value();
    while (!stopping.load(std::memory_order_acquire)) {
      seen = wake.wait_until(seen, rt::monotonic_ns() + kSenderPollNs);
      if (slot.take()) {
        handover.record(rt::monotonic_ns() - published_ns.load(std::memory_order_acquire));
        write(slot.front());
      }
    }
  }

  // Converts and writes one message; the sender thread's, or the caller's in direct mode.
  void write(const Message& message) noexcept {
    Traits::to_sample(message, sample, scratch);
    const std::int64_t start = rt::monotonic_ns();
    const dds_return_t result = dds_write(writer.get(), &sample);
    const std::int64_t duration = rt::monotonic_ns() - start;
    if (duration > max_write_ns.load(std::memory_order_relaxed)) {
      max_write_ns.store(duration, std::memory_order_relaxed);
    }
    if (result == DDS_RETCODE_OK) {
      written.fetch_add(1, std::memory_order_relaxed);
    } else if (write_errors.fetch_add(1, std::memory_order_relaxed) < 10) {
      log_line(monitor.topic + ": dds_write failed: " + dds_strretcode(result));
    }
  }

  Monitor monitor;
  Listener listener;
  Qos qos;
  Topic topic;
  Writer writer;
  rt::LatestSlot<Message> slot;
  typename Traits::Scratch scratch;
  typename Traits::Sample sample{};  // points into the message being written
  rt::EventCounter wake;
  std::atomic<bool> stopping{false};
  std::atomic<std::int64_t> published_ns{0};  // when the newest message was published
  rt::LatencyHistogram handover;
  std::atomic<std::uint64_t> written{0};
  std::atomic<std::uint64_t> write_errors{0};
  std::atomic<std::uint64_t> superseded{0};
  std::atomic<std::int64_t> max_write_ns{0};
  std::thread sender;  // decoupled mode only; last: starts once everything it uses exists
};

template <class Message>
Publisher<Message>::Publisher(const Participant& participant, const std::string& topic_name,
                              Reliability reliability, const Message& prototype, SendMode send_mode)
    : impl_(std::make_unique<Impl>(participant, topic_name, reliability, prototype, send_mode)) {}

template <class Message>
Publisher<Message>::~Publisher() = default;

template <class Message>
void Publisher<Message>::publish(const Message& message) noexcept {
  if (!impl_->sender.joinable()) {
    impl_->write(message);
    return;
  }
  impl_->slot.back() = message;
  impl_->published_ns.store(rt::monotonic_ns(), std::memory_order_release);
  if (impl_->slot.publish()) impl_->superseded.fetch_add(1, std::memory_order_relaxed);
  impl_->wake.notify();
}

template <class Message>
bool Publisher<Message>::wait_for_matched(std::uint32_t count, double timeout_s) const {
  return wait_matched(impl_->monitor.status, count, timeout_s);
}

template <class Message>
bool Publisher<Message>::set_thread_priority(int priority) {
  if (!impl_->sender.joinable()) return false;
  return rt::set_fifo_priority(impl_->sender.native_handle(), priority);
}

template <class Message>
const EndpointStatus& Publisher<Message>::status() const {
  return impl_->monitor.status;
}
template <class Message>
std::uint64_t Publisher<Message>::written() const {
  return impl_->written.load(std::memory_order_relaxed);
}
template <class Message>
std::uint64_t Publisher<Message>::write_errors() const {
  return impl_->write_errors.load(std::memory_order_relaxed);
}
template <class Message>
std::uint64_t Publisher<Message>::superseded() const {
  return impl_->superseded.load(std::memory_order_relaxed);
}
template <class Message>
std::int64_t Publisher<Message>::max_write_ns() const {
  return impl_->max_write_ns.load(std::memory_order_relaxed);
}
template <class Message>
const rt::LatencyHistogram& Publisher<Message>::handover_latency() const {
  return impl_->handover;
}
template <class Message>
dds_entity_t Publisher<Message>::writer_handle() const {
  return impl_->writer.get();
}

// ---------------------------------------------------------------------------------------------
// Subscriber

template <class Message>
struct Subscriber<Message>::Impl {
  using Traits = detail::Traits<Message>;
  static constexpr dds_attach_t kDataTag = 1;
  static constexpr dds_attach_t kStopTag = 2;
  static constexpr std::int32_t kBatch = 16;
  static constexpr std::int32_t kWaitsetDepth = 8;  // at most kBatch

  Impl(const Participant& participant, const std::string& topic_name, Reliability reliability,
       const Message& prototype, Filter accept, ReceiveMode receive_mode)
      : monitor{topic_name,
                {},
                receive_mode == ReceiveMode::listener ? &drain_from_listener : nullptr,
                this},
        staging(prototype),
        slot(prototype),
        filter(std::move(accept)),
        listener(reader_listener(monitor)),
        qos(control_qos(reliability)),
        reader_qos(reader_qos_for(reliability, receive_mode)),
        topic(participant, Traits::descriptor(), topic_name, qos),
        reader(participant, topic, reader_qos, &listener),
        data_condition(reader),
        stop_condition(participant),
        waitset(make_waitset(participant, data_condition, stop_condition)) {
    if (receive_mode == ReceiveMode::waitset) receiver = std::thread([this] { run(); });
  }

  ~Impl() {
    stopping.store(true, std::memory_order_release);
    stop_condition.trigger();
    if (receiver.joinable()) receiver.join();
    // In listener mode, deleting the reader waits for a callback in progress; it goes first.
    reader.reset();
  }

  static void drain_from_listener(void* owner) { static_cast<Impl*>(owner)->drain(); }

  // The control profile, except that a waitset reader keeps the last kWaitsetDepth samples: its
  // thread may run only after Cyclone has delivered two references, and with KEEP_LAST(1) the
  // second would replace the first before the thread takes it. drain() takes them all, in order.
  // History is not a requested/offered policy, so writers match as before.
  static Qos reader_qos_for(Reliability reliability, ReceiveMode mode) {
    Qos made = control_qos(reliability);
    if (mode == ReceiveMode::waitset)
      dds_qset_history(made.get(), DDS_HISTORY_KEEP_LAST, kWaitsetDepth);
    return made;
  }

  static Waitset make_waitset(const Participant& participant, const ReadCondition& data,
                              const GuardCondition& stop) {
    Waitset created(participant);
    created.attach(data, kDataTag);
    created.attach(stop, kStopTag);
    return created;
  }

  void run() {
    while (!stopping.load(std::memory_order_acquire)) {
      dds_attach_t triggered[2];
      const dds_return_t count = waitset.wait(triggered, 2, DDS_SECS(1));
      if (count < 0) {
        log_line(monitor.topic + ": dds_waitset_wait failed: " + dds_strretcode(count));
        break;
      }
      drain();
    }
  }

  // Takes every sample into `samples` (our own memory: after the first samples Cyclone reuses
  // their sequence and string buffers instead of allocating, which a loan cannot), converts and
  // filters it, and hands the accepted ones over.
  void drain() {
    for (;;) {
      void* buffers[kBatch];
      for (std::int32_t i = 0; i < kBatch; ++i) buffers[i] = &samples[static_cast<std::size_t>(i)];
      dds_sample_info_t infos[kBatch];
      const dds_return_t count = dds_take(reader.get(), buffers, infos, kBatch, kBatch);
      if (count <= 0) return;
      for (dds_return_t i = 0; i < count; ++i) {
        if (!infos[i].valid_data) continue;  // disposal or unregistration of the writer
        received.fetch_add(1, std::memory_order_relaxed);
        const auto& sample = samples[static_cast<std::size_t>(i)];
        if (!Traits::from_sample(sample, staging)) {
          if (oversized++ < 10)
            log_line(monitor.topic + ": sample with oversized sequences dropped");
          continue;
        }
        const SampleMeta meta{infos[i].publication_handle, infos[i].source_timestamp};
        if (filter && !filter(staging, meta)) continue;
        accepted.fetch_add(1, std::memory_order_relaxed);
        slot.back() = staging;
        if (slot.publish()) superseded.fetch_add(1, std::memory_order_relaxed);
        arrivals.notify();
      }
      if (count < kBatch) return;
    }
  }

  // Frees what Cyclone allocated inside the samples (the samples themselves are ours).
  struct SampleBuffers : std::array<typename Traits::Sample, kBatch> {
    SampleBuffers() : std::array<typename Traits::Sample, kBatch>{} {}
    ~SampleBuffers() {
      for (auto& sample : *this) dds_sample_free(&sample, &Traits::descriptor(), DDS_FREE_CONTENTS);
    }
    SampleBuffers(const SampleBuffers&) = delete;
    SampleBuffers& operator=(const SampleBuffers&) = delete;
  };

  // Everything drain() uses comes before the reader, whose listener may call it.
  Monitor monitor;
  SampleBuffers samples;
  Message staging;
  rt::LatestSlot<Message> slot;
  Filter filter;
  rt::EventCounter arrivals;
  std::atomic<bool> stopping{false};
  std::atomic<std::uint64_t> received{0};
  std::atomic<std::uint64_t> accepted{0};
  std::atomic<std::uint64_t> superseded{0};
  std::uint64_t oversized = 0;  // receiving thread only
  Listener listener;
  Qos qos;
  Qos reader_qos;
  Topic topic;
  Reader reader;
  ReadCondition data_condition;
  GuardCondition stop_condition;
  Waitset waitset;
  std::thread receiver;  // waitset mode only, started once everything it uses exists
};

template <class Message>
Subscriber<Message>::Subscriber(const Participant& participant, const std::string& topic_name,
                                Reliability reliability, const Message& prototype, Filter filter,
                                ReceiveMode receive_mode)
    : impl_(std::make_unique<Impl>(participant, topic_name, reliability, prototype,
                                   std::move(filter), receive_mode)) {}

template <class Message>
Subscriber<Message>::~Subscriber() = default;

template <class Message>
bool Subscriber<Message>::take_latest(Message& out) noexcept {
  if (!impl_->slot.take()) return false;
  out = impl_->slot.front();
  return true;
}

template <class Message>
const rt::EventCounter& Subscriber<Message>::arrivals() const {
  return impl_->arrivals;
}
template <class Message>
bool Subscriber<Message>::wait_for_matched(std::uint32_t count, double timeout_s) const {
  return wait_matched(impl_->monitor.status, count, timeout_s);
}
template <class Message>
bool Subscriber<Message>::set_thread_priority(int priority) {
  if (!impl_->receiver.joinable()) return false;  // listener mode: Cyclone's thread
  return rt::set_fifo_priority(impl_->receiver.native_handle(), priority);
}

template <class Message>
const EndpointStatus& Subscriber<Message>::status() const {
  return impl_->monitor.status;
}
template <class Message>
std::uint64_t Subscriber<Message>::received() const {
  return impl_->received.load(std::memory_order_relaxed);
}
template <class Message>
std::uint64_t Subscriber<Message>::accepted() const {
  return impl_->accepted.load(std::memory_order_relaxed);
}
template <class Message>
std::uint64_t Subscriber<Message>::superseded() const {
  return impl_->superseded.load(std::memory_order_relaxed);
}
template <class Message>
dds_entity_t Subscriber<Message>::reader_handle() const {
  return impl_->reader.get();
}

template class Publisher<JointReference>;
template class Publisher<JointStateMessage>;
template class Publisher<BaseStateMessage>;
template class Publisher<ControllerStatusMessage>;
template class Publisher<BridgeStatusMessage>;
template class Subscriber<JointReference>;
template class Subscriber<JointStateMessage>;
template class Subscriber<BaseStateMessage>;
template class Subscriber<ControllerStatusMessage>;
template class Subscriber<BridgeStatusMessage>;

}  // namespace mcpc::dds
