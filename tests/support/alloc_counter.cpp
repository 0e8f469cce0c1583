#include "alloc_counter.hpp"

#include <atomic>
#include <cstddef>

namespace {
// Initial-exec TLS of the executable: reading it allocates nothing, even inside malloc.
thread_local bool counting = false;
std::atomic<std::uint64_t> count{0};

inline void note() {
  if (counting) count.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

namespace mcpc::testing {
#ifdef __SANITIZE_ADDRESS__
bool allocation_counting_available() {
  return false;
}
#else
bool allocation_counting_available() {
  return true;
}
#endif
void count_allocations_on_this_thread(bool enabled) {
  counting = enabled;
}
std::uint64_t counted_allocations() {
  return count.load(std::memory_order_relaxed);
}
}  // namespace mcpc::testing

#ifndef __SANITIZE_ADDRESS__
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t size) {
  note();
  return __libc_malloc(size);
}
void* calloc(std::size_t count_, std::size_t size) {
  note();
  return __libc_calloc(count_, size);
}
void* realloc(void* pointer, std::size_t size) {
  note();
  return __libc_realloc(pointer, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  note();
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  note();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  note();
  *out = __libc_memalign(alignment, size);
  return *out ? 0 : 12;  // ENOMEM
}
}
#endif
