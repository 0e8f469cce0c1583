// Counts operator new calls made on threads that asked for it (alloc_counter.cpp replaces the
// global operator new; it lives in its own file so the compiler cannot see through it).
#pragma once

#include <cstdint>

namespace mcpc::testing {
void count_allocations_on_this_thread(bool enabled);
std::uint64_t counted_allocations();
}  // namespace mcpc::testing
