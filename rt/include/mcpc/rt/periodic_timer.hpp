// Absolute-deadline periodic timer (clock_nanosleep TIMER_ABSTIME on CLOCK_MONOTONIC): the
// servo loops' period. wait() allocates nothing and never throws.
#pragma once

#include <cstdint>

namespace mcpc::rt {

// The deadlines are start + k * period; a wake-up after the following deadline counts as a
// missed deadline and the schedule skips ahead (no burst of catch-up cycles).
class PeriodicTimer {
 public:
  explicit PeriodicTimer(std::int64_t period_ns = 5'000'000) : period_ns_(period_ns) {}
  void set_period(std::int64_t period_ns) { period_ns_ = period_ns; }
  // Sleeps to `spin_ns` before each deadline and polls the clock for the rest: trades CPU time
  // for wake-up jitter where the kernel's timer wake-up is slow (a loaded VM). 0: sleep only.
  void set_spin(std::int64_t spin_ns) { spin_ns_ = spin_ns; }
  std::int64_t period_ns() const { return period_ns_; }
  // Starts the schedule: the first deadline is one period from now.
  void start();
  // Sleeps until the next deadline. Returns false when the wake-up came after the deadline
  // following it (a missed deadline). Lazily starts the schedule on first use.
  bool wait();
  std::int64_t deadline_ns() const { return deadline_ns_; }  // the deadline last slept to
  std::int64_t wake_ns() const { return wake_ns_; }          // when the last wait() returned
  std::uint64_t missed() const { return missed_; }
  // Diagnostics of the last wait(): when the kernel's sleep returned (its target was
  // deadline_ns() - spin), and the longest gap between two consecutive clock reads while polling
  // (tens of ns when the thread keeps its CPU; an interrupt, a preemption or a virtual CPU the
  // host did not run shows as a gap).
  std::int64_t sleep_return_ns() const { return sleep_return_ns_; }
  std::int64_t spin_max_gap_ns() const { return spin_max_gap_ns_; }
  std::int64_t spin_max_gap_end_ns() const { return spin_max_gap_end_ns_; }  // clock read after it

 private:
  std::int64_t period_ns_;
  std::int64_t spin_ns_ = 0;
  std::int64_t deadline_ns_ = 0;
  std::int64_t wake_ns_ = 0;
  std::uint64_t missed_ = 0;
  std::int64_t sleep_return_ns_ = 0;
  std::int64_t spin_max_gap_ns_ = 0;
  std::int64_t spin_max_gap_end_ns_ = 0;
};

}  // namespace mcpc::rt
