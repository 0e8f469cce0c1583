// Real-time hygiene for the servo thread: locked memory, a real-time priority when permitted,
// and absolute-deadline periodic sleeps (clock_nanosleep TIMER_ABSTIME on CLOCK_MONOTONIC).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mcpc::hardware {

struct RealtimeSetup {
  bool memory_locked = false;  // mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  bool priority_set = false;   // SCHED_FIFO at the requested priority succeeded
  std::string warning;         // empty when both succeeded; otherwise why not (not an error)
};

// Locks memory, touches `stack_prefault_bytes` of the calling thread's stack (so the cycle never
// takes a page fault growing it) and sets SCHED_FIFO `priority` on the calling thread when
// permitted. Never throws: without the privilege (CAP_SYS_NICE / RLIMIT_RTPRIO /
// RLIMIT_MEMLOCK) the thread runs as it is and `warning` says what could not be done.
// Configuration time only (allocates).
RealtimeSetup setup_realtime(int priority, std::size_t stack_prefault_bytes = 256 * 1024);

// Pins the calling thread to CPU `cpu` (sched_setaffinity): on the robot, the core isolated for
// the servo thread (isolcpus). Returns an empty string on success, otherwise why not (no such
// CPU, or not in this process's cpuset), naming the CPU and the CPUs that are allowed.
// `cpu` < 0 leaves the affinity as it is. Configuration time only (allocates on error).
std::string pin_thread_to_cpu(int cpu);
// The same for a set of CPUs (empty: leaves the affinity as it is). Threads the calling thread
// creates afterwards inherit the set.
std::string pin_thread_to_cpus(const std::vector<int>& cpus);

// CPUs the calling thread may run on (its affinity mask), in increasing order.
std::vector<int> allowed_cpus();

// The first CPU of allowed_cpus() other than `cpu`, for work that must not share the servo
// thread's CPU (the drives of a simulated bus); -1 when `cpu` < 0 (nothing is pinned) or there is
// no other.
int another_cpu(int cpu);

// Absolute-deadline periodic timer. The deadlines are start + k * period; a wake-up after the
// following deadline counts as a missed deadline and the schedule skips ahead (no burst of
// catch-up cycles).
class PeriodicTimer {
 public:
  explicit PeriodicTimer(std::uint64_t period_ns = 5'000'000) : period_ns_(period_ns) {}
  void set_period(std::uint64_t period_ns) { period_ns_ = period_ns; }
  // Sleeps to `spin_ns` before each deadline and polls the clock for the rest: trades CPU time
  // for wake-up jitter where the kernel's timer wake-up is slow (a loaded VM). 0: sleep only.
  void set_spin(std::uint64_t spin_ns) { spin_ns_ = spin_ns; }
  std::uint64_t period_ns() const { return period_ns_; }
  // Starts the schedule: the first deadline is one period from now.
  void start();
  // Sleeps until the next deadline. Returns false when the wake-up came after the deadline
  // following it (a missed deadline). Lazily starts the schedule on first use.
  bool wait();
  std::uint64_t deadline_ns() const { return deadline_ns_; }  // the deadline last slept to
  std::uint64_t wake_ns() const { return wake_ns_; }          // when the last wait() returned
  std::uint64_t missed() const { return missed_; }
  // Diagnostics of the last wait(): when the kernel's sleep returned (its target was
  // deadline_ns() - spin), and the longest gap between two consecutive clock reads while polling
  // (tens of ns when the thread keeps its CPU; an interrupt, a preemption or a virtual CPU the
  // host did not run shows as a gap).
  std::uint64_t sleep_return_ns() const { return sleep_return_ns_; }
  std::uint64_t spin_max_gap_ns() const { return spin_max_gap_ns_; }
  std::uint64_t spin_max_gap_end_ns() const { return spin_max_gap_end_ns_; }  // clock read after it

 private:
  std::uint64_t period_ns_;
  std::uint64_t spin_ns_ = 0;
  std::uint64_t deadline_ns_ = 0;
  std::uint64_t wake_ns_ = 0;
  std::uint64_t missed_ = 0;
  std::uint64_t sleep_return_ns_ = 0;
  std::uint64_t spin_max_gap_ns_ = 0;
  std::uint64_t spin_max_gap_end_ns_ = 0;
};

}  // namespace mcpc::hardware
