// One allocation counter for every test program that checks a path allocates nothing. It
// interposes the C allocator (malloc, calloc, realloc, aligned_alloc, memalign, posix_memalign),
// where operator new and Eigen's aligned allocator end too, and counts the calls made on threads
// that enabled counting. Link the target mcpc_test_alloc_counter. Under AddressSanitizer, which
// owns the allocator, nothing is interposed and available() is false: tests skip.
#pragma once

#include <cstdint>

namespace mcpc::testing {

bool allocation_counting_available();
void count_allocations_on_this_thread(bool enabled);
std::uint64_t counted_allocations();

// Counts on this thread for its lifetime; allocations() is the number counted so far.
class CountAllocations {
 public:
  CountAllocations() : start_(counted_allocations()) { count_allocations_on_this_thread(true); }
  ~CountAllocations() { count_allocations_on_this_thread(false); }
  CountAllocations(const CountAllocations&) = delete;
  CountAllocations& operator=(const CountAllocations&) = delete;
  std::uint64_t allocations() const { return counted_allocations() - start_; }

 private:
  std::uint64_t start_;
};

}  // namespace mcpc::testing

#define MCPC_SKIP_WITHOUT_ALLOCATION_COUNTING()                                            \
  do {                                                                                     \
    if (!::mcpc::testing::allocation_counting_available())                                 \
      GTEST_SKIP() << "allocation counting needs the ordinary allocator (not under ASan)"; \
  } while (false)
