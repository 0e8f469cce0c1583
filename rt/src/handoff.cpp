#include "mcpc/rt/handoff.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <climits>
#include <ctime>

#include "mcpc/rt/clock.hpp"

namespace mcpc::rt {
namespace {

// std::atomic<uint32_t> is lock-free and has the layout of a uint32_t on Linux, as the futex
// system call needs.
std::uint32_t* futex_word(const std::atomic<std::uint32_t>& atomic) {
  static_assert(std::atomic<std::uint32_t>::is_always_lock_free);
  static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));
  return reinterpret_cast<std::uint32_t*>(const_cast<std::atomic<std::uint32_t>*>(&atomic));
}

timespec to_timespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}

}  // namespace

void EventCounter::notify() noexcept {
  count_.fetch_add(1, std::memory_order_seq_cst);
  if (waiters_.load(std::memory_order_seq_cst) != 0) {
    syscall(SYS_futex, futex_word(count_), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr, nullptr, 0);
  }
}

std::uint32_t EventCounter::wait_until(std::uint32_t seen,
                                       std::int64_t deadline_ns) const noexcept {
  waiters_.fetch_add(1, std::memory_order_seq_cst);
  std::uint32_t now = count_.load(std::memory_order_seq_cst);
  // FUTEX_WAIT_BITSET takes an absolute CLOCK_MONOTONIC deadline; it returns at once when the
  // count already differs from `seen`, so a notify between the load and the wait is not lost.
  const timespec deadline = to_timespec(deadline_ns);
  while (now == seen && monotonic_ns() < deadline_ns) {
    syscall(SYS_futex, futex_word(count_), FUTEX_WAIT_BITSET_PRIVATE, seen, &deadline, nullptr,
            FUTEX_BITSET_MATCH_ANY);
    now = count_.load(std::memory_order_seq_cst);
  }
  waiters_.fetch_sub(1, std::memory_order_seq_cst);
  return now;
}

}  // namespace mcpc::rt
