#include "mcpc/rt/periodic_timer.hpp"

#include <algorithm>

#include "mcpc/rt/clock.hpp"

namespace mcpc::rt {

void PeriodicTimer::start() {
  deadline_ns_ = monotonic_ns();
  wake_ns_ = deadline_ns_;
}

bool PeriodicTimer::wait() {
  if (deadline_ns_ == 0) start();
  deadline_ns_ += period_ns_;
  sleep_until_ns(deadline_ns_ - std::min(spin_ns_, period_ns_ / 2));
  wake_ns_ = monotonic_ns();
  sleep_return_ns_ = wake_ns_;
  spin_max_gap_ns_ = 0;
  spin_max_gap_end_ns_ = 0;
  while (wake_ns_ < deadline_ns_) {
    const std::int64_t now = monotonic_ns();
    if (now - wake_ns_ > spin_max_gap_ns_) {
      spin_max_gap_ns_ = now - wake_ns_;
      spin_max_gap_end_ns_ = now;
    }
    wake_ns_ = now;
  }
  if (wake_ns_ >= deadline_ns_ + period_ns_) {
    ++missed_;
    // Skip the deadlines already passed so the loop does not run a burst of late cycles.
    const std::int64_t behind = (wake_ns_ - deadline_ns_) / period_ns_;
    deadline_ns_ += behind * period_ns_;
    return false;
  }
  return true;
}

}  // namespace mcpc::rt
