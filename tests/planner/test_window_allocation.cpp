// A window's NLP evaluation allocates nothing in mcpc's code after its first calls: the value,
// gradient, rows, Jacobian, cost residuals, Gauss–Newton and Lagrangian Hessians of a window
// problem built once (taylor and grid), evaluated at a new point (a new state's start, a shifted
// iterate) as the preview controller does every cycle. One evaluation thread, so that every
// allocation is this thread's (tests/support/alloc_counter.hpp counts the calling thread's).
#include <gtest/gtest.h>

#include <random>

#include "alloc_counter.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "nlp_test_support.hpp"

namespace mcpc::planner {
namespace {

class WindowAllocation : public ::testing::TestWithParam<Discretisation> {};

TEST_P(WindowAllocation, AWindowsEvaluationAllocatesNothingAfterItsFirstCalls) {
  MCPC_SKIP_WITHOUT_ALLOCATION_COUNTING();
  mcpc::testing::CountAllocations counter;
  // A three-phase window cut 0.3 s into its first phase, from a moving state.
  const Scenario window = test::moving_window(MCPC_CONFIG_DIR, 0.3, 5);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ProblemOptions options;
  options.threads = 1;
  options.discretisation = GetParam();
  const auto problem = MotionProblem::create(window, options);
  const Eigen::VectorXd z0 = problem->variables(test::standing_guess(window, window.cut.x));
  const int m = problem->constraint_count(), nz = problem->variable_count();
  Eigen::VectorXd grad(nz), g(m), jac(problem->jacobian_nonzeros()),
      r(problem->cost_residual_count()), hess(problem->hessian_nonzeros());
  const Eigen::VectorXd lambda = Eigen::VectorXd::Constant(m, 0.01);
  double f = 0.0;
  const auto evaluate = [&](const Eigen::VectorXd& z) {
    bool ok = problem->objective(z.data(), f);
    ok = problem->gradient(z.data(), grad.data()) && ok;
    ok = problem->constraints(z.data(), g.data()) && ok;
    ok = problem->jacobian(z.data(), jac.data()) && ok;
    ok = problem->cost_residuals(z.data(), r.data()) && ok;
    ok = problem->hessian(z.data(), hess.data()) && ok;
    ok = problem->lagrangian_hessian(z.data(), 1.0, lambda.data(), hess.data()) && ok;
    return ok;
  };
  ASSERT_TRUE(evaluate(z0));  // the first calls size the workspaces
  Eigen::VectorXd z = z0;
  for (Eigen::Index j = 0; j < z.size(); ++j) z(j) += 1e-4 * u(rng);
  const std::uint64_t before = counter.allocations();
  EXPECT_GT(before, 0u) << "the counter must see the set-up's allocations";
  bool ok = true;
  std::uint64_t mark = counter.allocations();
  const auto count = [&](const char* what, bool result) {
    const std::uint64_t now = counter.allocations();
    EXPECT_EQ(now - mark, 0u) << "heap allocations in " << what;
    mark = now;
    ok = ok && result;
  };
  count("objective", problem->objective(z.data(), f));
  count("gradient", problem->gradient(z.data(), grad.data()));
  count("constraints", problem->constraints(z.data(), g.data()));
  count("jacobian", problem->jacobian(z.data(), jac.data()));
  count("cost_residuals", problem->cost_residuals(z.data(), r.data()));
  count("hessian", problem->hessian(z.data(), hess.data()));
  count("lagrangian_hessian",
        problem->lagrangian_hessian(z.data(), 1.0, lambda.data(), hess.data()));
  const std::uint64_t during = counter.allocations() - before;
  EXPECT_TRUE(ok);
  EXPECT_EQ(during, 0u) << "heap allocations in a window's evaluation at a new point";
}

INSTANTIATE_TEST_SUITE_P(Discretisations, WindowAllocation,
                         ::testing::Values(Discretisation::taylor, Discretisation::grid),
                         [](const ::testing::TestParamInfo<Discretisation>& param) {
                           return std::string(param.param == Discretisation::taylor ? "taylor"
                                                                                    : "grid");
                         });

}  // namespace
}  // namespace mcpc::planner
