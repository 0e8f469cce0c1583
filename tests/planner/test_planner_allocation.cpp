// The interval evaluation allocates nothing after its first call (tests/support/alloc_counter.hpp
// counts every heap allocation of this thread, operator new and Eigen's allocator included).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>

#include "alloc_counter.hpp"
#include "mcpc/planner/interval_jacobian.hpp"
#include "planner_test_support.hpp"

namespace mcpc::planner {
namespace {

TEST(PlannerAllocation, IntervalEvaluationAllocatesNothingAfterTheFirstCall) {
  MCPC_SKIP_WITHOUT_ALLOCATION_COUNTING();
  mcpc::testing::CountAllocations counter;
  const test::Hrp2Fixture& hrp2 = test::hrp2();
  IntervalEvaluator<5> evaluator(hrp2.robot.model, hrp2.feet);
  const test::RandomInterval r = test::random_interval(hrp2, 3, 1.0);
  const IntervalParameters p{r.interval, r.phase_s, r.local, r.beta_start, r.beta_end};
  Eigen::MatrixXd a, rho, jacobian;
  Eigen::VectorXd margin;
  // First calls size the outputs.
  ASSERT_TRUE(evaluator.evaluate_with_jacobian(p, a, rho, jacobian));
  ASSERT_TRUE(evaluator.truncation_margin(p, a, margin));
  const std::uint64_t before = counter.allocations();
  EXPECT_GT(before, 0u) << "the counter must see the set-up's allocations";
  bool ok = evaluator.evaluate(p, a, rho);
  ok = evaluator.evaluate_with_jacobian(p, a, rho, jacobian) && ok;
  ok = evaluator.truncation_margin(p, a, margin) && ok;
  const std::uint64_t during = counter.allocations() - before;
  EXPECT_TRUE(ok);
  EXPECT_EQ(during, 0u)
      << "heap allocations in evaluate / evaluate_with_jacobian / truncation_margin";
}

}  // namespace
}  // namespace mcpc::planner
