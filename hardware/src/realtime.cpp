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

RealtimeSetup setup_realtime(int priority) {
  RealtimeSetup setup;
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    setup.memory_locked = true;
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
