// Hand-off between one real-time thread and one other thread without locks that can block and
// without allocation: a latest-value slot (triple buffer), a bounded ring for events the
// real-time thread wants logged, and an event counter threads can wait on (a futex).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace mcpc::rt {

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

}  // namespace mcpc::rt
