// The interval evaluation allocates nothing after its first call: every heap allocation of this
// test program is counted by interposing the C allocator (operator new and Eigen's allocator end
// there too). Not under AddressSanitizer, which owns the allocator.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>

#include "mcpc/planner/interval_jacobian.hpp"
#include "planner_test_support.hpp"

namespace {
std::atomic<long> heap_calls{0};
}

#ifndef __SANITIZE_ADDRESS__
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t bytes) {
  heap_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(bytes);
}
void* calloc(std::size_t n, std::size_t bytes) {
  heap_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, bytes);
}
void* realloc(void* p, std::size_t bytes) {
  heap_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, bytes);
}
void* aligned_alloc(std::size_t alignment, std::size_t bytes) {
  heap_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, bytes);
}
void* memalign(std::size_t alignment, std::size_t bytes) {
  heap_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, bytes);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t bytes) {
  heap_calls.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(alignment, bytes);
  return *out ? 0 : 12;  // ENOMEM
}
}
#endif

namespace mcpc::planner {
namespace {

TEST(PlannerAllocation, IntervalEvaluationAllocatesNothingAfterTheFirstCall) {
#ifdef __SANITIZE_ADDRESS__
  GTEST_SKIP() << "allocation counting needs the ordinary allocator";
#endif
  const test::Hrp2Fixture& hrp2 = test::hrp2();
  IntervalEvaluator<5> evaluator(hrp2.robot.model, hrp2.feet);
  const test::RandomInterval r = test::random_interval(hrp2, 3, 1.0);
  const IntervalParameters p{r.interval, r.phase_s, r.local, r.beta_start, r.beta_end};
  Eigen::MatrixXd a, rho, jacobian;
  Eigen::VectorXd margin;
  // First calls size the outputs.
  ASSERT_TRUE(evaluator.evaluate_with_jacobian(p, a, rho, jacobian));
  ASSERT_TRUE(evaluator.truncation_margin(p, a, margin));
  const long before = heap_calls.load();
  EXPECT_GT(before, 0) << "the counter must see the set-up's allocations";
  bool ok = evaluator.evaluate(p, a, rho);
  ok = evaluator.evaluate_with_jacobian(p, a, rho, jacobian) && ok;
  ok = evaluator.truncation_margin(p, a, margin) && ok;
  const long during = heap_calls.load() - before;
  EXPECT_TRUE(ok);
  EXPECT_EQ(during, 0)
      << "heap allocations in evaluate / evaluate_with_jacobian / truncation_margin";
}

}  // namespace
}  // namespace mcpc::planner
