// MotionProblem::create: the discretisation and Taylor order pick a compiled implementation.
#include <stdexcept>
#include <string>
#include <utility>

#include "mcpc/planner/motion_problem.hpp"

namespace mcpc::planner {
namespace detail {
using Shape = std::shared_ptr<const ProblemShape>;
std::unique_ptr<MotionProblem> make_grid_problem(const Scenario&, const ProblemOptions&, Shape);
std::unique_ptr<MotionProblem> make_taylor_problem_4(const Scenario&, const ProblemOptions&, Shape);
std::unique_ptr<MotionProblem> make_taylor_problem_5(const Scenario&, const ProblemOptions&, Shape);
std::unique_ptr<MotionProblem> make_taylor_problem_6(const Scenario&, const ProblemOptions&, Shape);
}  // namespace detail

std::unique_ptr<MotionProblem> MotionProblem::create(const Scenario& scenario,
                                                     const ProblemOptions& options) {
  return create(scenario, options, nullptr);
}

std::unique_ptr<MotionProblem> MotionProblem::create(const Scenario& scenario,
                                                     const ProblemOptions& options,
                                                     std::shared_ptr<const ProblemShape> shape) {
  if (scenario.phases.empty()) throw std::invalid_argument("the scenario has no phase");
  if (options.discretisation == Discretisation::grid)
    return detail::make_grid_problem(scenario, options, std::move(shape));
  switch (options.taylor_order) {
    case 4:
      return detail::make_taylor_problem_4(scenario, options, std::move(shape));
    case 5:
      return detail::make_taylor_problem_5(scenario, options, std::move(shape));
    case 6:
      return detail::make_taylor_problem_6(scenario, options, std::move(shape));
    default:
      throw std::invalid_argument("Taylor order " + std::to_string(options.taylor_order) +
                                  " is not compiled into this build (available: 4, 5, 6)");
  }
}

}  // namespace mcpc::planner
