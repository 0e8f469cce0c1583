// Hand-over between one real-time thread and one other thread without locks that can block and
// without allocation: a latest-value slot (triple buffer), an event counter threads can wait on,
// and a bounded event ring for things the servo thread wants logged.
#pragma once

#include <pthread.h>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mcpc::bridge {

// CLOCK_MONOTONIC and CLOCK_REALTIME in ns.
std::int64_t monotonic_ns() noexcept;
std::int64_t system_ns() noexcept;
// Sleeps to the absolute CLOCK_MONOTONIC time `deadline_ns`.
void sleep_until_ns(std::int64_t deadline_ns) noexcept;

// Gives `thread` the SCHED_FIFO policy at `priority` (1..99). Returns false, leaving the thread as
// it was, when the system refuses (no CAP_SYS_NICE / RT budget). Set-up time only.
bool set_fifo_priority(pthread_t thread, int priority) noexcept;

// Restricts the calling thread, and every thread it creates afterwards, to `cpus`
// (hardware::pin_thread_to_cpus). Throws std::invalid_argument naming a CPU that does not exist
// or that this process may not use. Set-up time only; an empty list changes nothing.
void set_cpu_affinity(const std::vector<int>& cpus);
// "1" or "0,2" -> {1} or {0, 2}; throws std::invalid_argument on anything else.
std::vector<int> parse_cpu_list(const std::string& text);

// A counter one thread bumps and other threads wait on (a futex). notify() never blocks and makes
// a system call only when someone waits.
class EventCounter {
 public:
  std::uint32_t value() const noexcept { return count_.load(std::memory_order_acquire); }
  void notify() noexcept;
  // Waits until the count differs from `seen` or CLOCK_MONOTONIC reaches `deadline_ns`; returns
  // the count then.
  std::uint32_t wait_until(std::uint32_t seen, std::int64_t deadline_ns) const noexcept;

 private:
  std::atomic<std::uint32_t> count_{0};
  mutable std::atomic<std::uint32_t> waiters_{0};
};

// Latency histogram that one thread records into and any thread summarizes: 0.25 µs bins up to
// 2 ms, one bin beyond, and the exact maximum. record() never allocates and never waits.
class LatencyHistogram {
 public:
  struct Summary {
    std::uint64_t count = 0;
    double p50_us = 0.0;  // upper edge of the bin holding the median (the maximum beyond 2 ms)
    double p99_us = 0.0;
    double max_us = 0.0;
  };

  void record(std::int64_t ns) noexcept;
  Summary summary() const;  // reads every bin: not for real-time threads

 private:
  static constexpr std::int64_t kBinNs = 250;
  static constexpr std::size_t kBins = 8192;  // the last one holds everything from 2.048 ms
  std::array<std::atomic<std::uint32_t>, kBins> bins_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::int64_t> max_ns_{0};
};

// Latest-value slot for one producer and one consumer (triple buffer). The producer fills
// back() and publish()es it; the consumer take()s the newest published value, if any arrived
// since its last take(), and reads it through front(). Neither side ever waits. The three values
// are copies of a prototype, so values of the same shape are copied without allocating.
template <class T>
class LatestSlot {
 public:
  explicit LatestSlot(const T& prototype) : buffers_{prototype, prototype, prototype} {}

  // Producer side.
  T& back() noexcept { return buffers_[back_]; }
  // Returns true when the previous value had not been taken yet (it is superseded).
  bool publish() noexcept {
    const std::uint8_t previous = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
    back_ = previous & kIndex;
    return (previous & kFresh) != 0;
  }

  // Consumer side.
  bool take() noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    return true;
  }
  const T& front() const noexcept { return buffers_[front_]; }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;
  std::array<T, 3> buffers_;
  std::uint8_t back_ = 0;
  std::uint8_t front_ = 1;
  std::atomic<std::uint8_t> middle_{2};
};

// Bounded single-producer single-consumer ring; push() drops and counts when full.
template <class T, std::size_t Capacity>
class SpscRing {
  static_assert((Capacity & (Capacity - 1)) == 0, "Capacity must be a power of two");

 public:
  bool push(const T& value) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) == Capacity) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    items_[head & (Capacity - 1)] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  std::optional<T> pop() noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return std::nullopt;
    T value = items_[tail & (Capacity - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return value;
  }
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  std::array<T, Capacity> items_{};
  std::atomic<std::size_t> head_{0};
  std::atomic<std::size_t> tail_{0};
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace mcpc::bridge
