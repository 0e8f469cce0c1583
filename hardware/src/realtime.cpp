#include "mcpc/hardware/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>

#include "mcpc/hardware/hardware_interface.hpp"

namespace mcpc::hardware {

namespace {

// Touches `bytes` below the current stack frame so those pages are mapped (and, after mlockall,
// locked) before the first cycle.
[[gnu::noinline]] void prefault_stack(std::size_t bytes) {
  auto* stack = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096) stack[i] = 0;
}

}  // namespace

RealtimeSetup setup_realtime(int priority, std::size_t stack_prefault_bytes) {
  RealtimeSetup setup;
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    setup.memory_locked = true;
    prefault_stack(stack_prefault_bytes);
  } else {
    setup.warning += std::string("mlockall failed (") + std::strerror(errno) +
                     "): memory may page; raise RLIMIT_MEMLOCK (LimitMEMLOCK=infinity). ";
  }
  sched_param param{};
  param.sched_priority = priority;
  const int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param);
  if (rc == 0) {
    setup.priority_set = true;
  } else {
    setup.warning += std::string("SCHED_FIFO priority ") + std::to_string(priority) + " refused (" +
                     std::strerror(rc) +
                     "): running at normal priority; grant CAP_SYS_NICE or RLIMIT_RTPRIO.";
  }
  return setup;
}

std::vector<int> allowed_cpus() {
  std::vector<int> cpus;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof(set), &set) != 0) return cpus;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (CPU_ISSET(cpu, &set)) cpus.push_back(cpu);
  }
  return cpus;
}

std::string pin_thread_to_cpu(int cpu) {
  if (cpu < 0) return {};
  return pin_thread_to_cpus({cpu});
}

namespace {

std::string cpu_list(const std::vector<int>& cpus) {
  std::string list;
  for (const int cpu : cpus) {
    if (!list.empty()) list += ',';
    list += std::to_string(cpu);
  }
  return list;
}

}  // namespace

std::string pin_thread_to_cpus(const std::vector<int>& cpus) {
  if (cpus.empty()) return {};
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int cpu : cpus) {
    if (cpu < 0 || cpu >= CPU_SETSIZE) {
      return "CPU " + std::to_string(cpu) +
             " is out of range (allowed: " + cpu_list(allowed_cpus()) + ")";
    }
    CPU_SET(cpu, &set);
  }
  // pthread_setaffinity_np on the calling thread only; sched_setaffinity(0) would be the same
  // thread, but the pthread form says so.
  const int rc = ::pthread_setaffinity_np(::pthread_self(), sizeof(set), &set);
  if (rc != 0) {
    return "cannot pin to CPU " + cpu_list(cpus) + " (" + std::strerror(rc) +
           "): not online or not in this process's cpuset (allowed: " + cpu_list(allowed_cpus()) +
           ")";
  }
  return {};
}

int another_cpu(int cpu) {
  if (cpu < 0) return -1;
  for (const int other : allowed_cpus()) {
    if (other != cpu) return other;
  }
  return -1;
}

void PeriodicTimer::start() {
  deadline_ns_ = monotonic_ns();
  wake_ns_ = deadline_ns_;
}

bool PeriodicTimer::wait() {
  if (deadline_ns_ == 0) start();
  deadline_ns_ += period_ns_;
  const std::uint64_t sleep_until = deadline_ns_ - std::min(spin_ns_, period_ns_ / 2);
  timespec deadline{};
  deadline.tv_sec = static_cast<time_t>(sleep_until / 1'000'000'000ull);
  deadline.tv_nsec = static_cast<long>(sleep_until % 1'000'000'000ull);
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
  wake_ns_ = monotonic_ns();
  sleep_return_ns_ = wake_ns_;
  spin_max_gap_ns_ = 0;
  spin_max_gap_end_ns_ = 0;
  while (wake_ns_ < deadline_ns_) {
    const std::uint64_t now = monotonic_ns();
    if (now - wake_ns_ > spin_max_gap_ns_) {
      spin_max_gap_ns_ = now - wake_ns_;
      spin_max_gap_end_ns_ = now;
    }
    wake_ns_ = now;
  }
  if (wake_ns_ >= deadline_ns_ + period_ns_) {
    ++missed_;
    // Skip the deadlines already passed so the loop does not run a burst of late cycles.
    const std::uint64_t behind = (wake_ns_ - deadline_ns_) / period_ns_;
    deadline_ns_ += behind * period_ns_;
    return false;
  }
  return true;
}

}  // namespace mcpc::hardware
