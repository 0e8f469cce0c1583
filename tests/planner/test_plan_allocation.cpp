// PlanSampler::sample allocates nothing after construction (tests/support/alloc_counter.hpp).
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "mcpc/planner/sampler.hpp"
#include "plan_test_support.hpp"

namespace mcpc::planner {
namespace {

TEST(SamplerAllocation, SampleAllocatesNothing) {
  MCPC_SKIP_WITHOUT_ALLOCATION_COUNTING();
  const Scenario s = test::standing_scenario(true);  // two phases: both feet, then the left one
  const Plan plan = test::static_plan(s);
  PlanSampler sampler(plan, s);
  (void)sampler.sample(0.0);
  double sum = 0.0;
  std::uint64_t allocations = 0;
  {
    testing::CountAllocations count;
    for (int i = 0; i <= 200; ++i) sum += sampler.sample(i * 0.01).tau(0);
    allocations = count.allocations();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace
}  // namespace mcpc::planner
