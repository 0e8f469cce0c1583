// The taylor discretisation at order 4.
#include "motion_problem_impl.hpp"

namespace mcpc::planner::detail {
std::unique_ptr<MotionProblem> make_taylor_problem_4(const Scenario& scenario,
                                                     const ProblemOptions& options,
                                                     std::shared_ptr<const ProblemShape> shape) {
  return std::make_unique<MotionProblemImpl<4, false>>(scenario, options, std::move(shape));
}
}  // namespace mcpc::planner::detail
