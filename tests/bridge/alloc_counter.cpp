#include "alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
thread_local bool counting = false;
std::atomic<std::uint64_t> count{0};
}  // namespace

namespace mcpc::testing {
void count_allocations_on_this_thread(bool enabled) {
  counting = enabled;
}
std::uint64_t counted_allocations() {
  return count.load();
}
}  // namespace mcpc::testing

void* operator new(std::size_t size) {
  if (counting) count.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t /*size*/) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t /*size*/) noexcept {
  std::free(p);
}
