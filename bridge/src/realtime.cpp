#include "mcpc/bridge/realtime.hpp"

#include "mcpc/hardware/realtime.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <sched.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <string>

namespace mcpc::bridge {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;

timespec to_timespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(ns % kNsPerS);
  return ts;
}

std::int64_t clock_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

// std::atomic<uint32_t> is lock-free and has the layout of a uint32_t on Linux, as the futex
// system call needs.
std::uint32_t* futex_word(const std::atomic<std::uint32_t>& atomic) {
  static_assert(std::atomic<std::uint32_t>::is_always_lock_free);
  static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));
  return reinterpret_cast<std::uint32_t*>(const_cast<std::atomic<std::uint32_t>*>(&atomic));
}

}  // namespace

void LatencyHistogram::record(std::int64_t ns) noexcept {
  const std::int64_t clamped = std::max<std::int64_t>(ns, 0);
  const auto bin = std::min(static_cast<std::size_t>(clamped / kBinNs), kBins - 1);
  bins_[bin].fetch_add(1, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
  if (clamped > max_ns_.load(std::memory_order_relaxed)) {
    max_ns_.store(clamped, std::memory_order_relaxed);
  }
}

LatencyHistogram::Summary LatencyHistogram::summary() const {
  Summary s;
  s.count = count_.load(std::memory_order_relaxed);
  s.max_us = static_cast<double>(max_ns_.load(std::memory_order_relaxed)) * 1e-3;
  if (s.count == 0) return s;
  // The smallest bin whose cumulative count reaches fraction * count.
  const auto at = [&](double fraction) {
    const auto target =
        static_cast<std::uint64_t>(std::ceil(fraction * static_cast<double>(s.count)));
    std::uint64_t cumulative = 0;
    for (std::size_t bin = 0; bin + 1 < kBins; ++bin) {
      cumulative += bins_[bin].load(std::memory_order_relaxed);
      if (cumulative >= target) {
        return std::min(static_cast<double>((bin + 1) * kBinNs) * 1e-3, s.max_us);
      }
    }
    return s.max_us;
  };
  s.p50_us = at(0.5);
  s.p99_us = at(0.99);
  return s;
}

std::int64_t monotonic_ns() noexcept {
  return clock_ns(CLOCK_MONOTONIC);
}
std::int64_t system_ns() noexcept {
  return clock_ns(CLOCK_REALTIME);
}

void sleep_until_ns(std::int64_t deadline_ns) noexcept {
  const timespec deadline = to_timespec(deadline_ns);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
}

bool set_fifo_priority(pthread_t thread, int priority) noexcept {
  sched_param parameters{};
  parameters.sched_priority = priority;
  return pthread_setschedparam(thread, SCHED_FIFO, &parameters) == 0;
}

void set_cpu_affinity(const std::vector<int>& cpus) {
  if (const std::string error = hardware::pin_thread_to_cpus(cpus); !error.empty()) {
    throw std::invalid_argument(error);
  }
}

std::vector<int> parse_cpu_list(const std::string& text) {
  std::vector<int> cpus;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    if (item.empty() || item.find_first_not_of("0123456789") != std::string::npos ||
        item.size() > 4) {
      throw std::invalid_argument("CPU list '" + text + "': '" + item +
                                  "' is not a CPU number (expected e.g. 1 or 0,2)");
    }
    cpus.push_back(std::stoi(item));
    start = comma + 1;
  }
  return cpus;
}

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

}  // namespace mcpc::bridge
