// The grid discretisation: every dynamic and contact constraint at each interval's start only,
// where the order-3 series expanded there is exact (its first coefficient is the plain double
// model's value), so the rows are the classical collocation at knots.
#include "motion_problem_impl.hpp"

namespace mcpc::planner::detail {
std::unique_ptr<MotionProblem> make_grid_problem(const Scenario& scenario,
                                                 const ProblemOptions& options,
                                                 std::shared_ptr<const ProblemShape> shape) {
  return std::make_unique<MotionProblemImpl<3, true>>(scenario, options, std::move(shape));
}
}  // namespace mcpc::planner::detail
