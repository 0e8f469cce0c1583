// The one clock of every real-time path: CLOCK_MONOTONIC in signed nanoseconds, so that
// differences and deadlines in the past need no care (2^63 ns is 292 years of uptime).
#pragma once

#include <cstdint>

namespace mcpc::rt {

// CLOCK_MONOTONIC in ns.
std::int64_t monotonic_ns() noexcept;
// CLOCK_REALTIME in ns (message stamps that other machines read).
std::int64_t system_ns() noexcept;
// Sleeps to the absolute CLOCK_MONOTONIC time `deadline_ns` (returns at once when it has passed).
void sleep_until_ns(std::int64_t deadline_ns) noexcept;

}  // namespace mcpc::rt
