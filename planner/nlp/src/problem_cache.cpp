#include "mcpc/planner/problem_cache.hpp"

namespace mcpc::planner {

ProblemCache::Key ProblemCache::key_of(const Scenario& scenario) {
  if (!scenario.cut.active) return {-1, static_cast<int>(scenario.phases.size()), false};
  return {scenario.cut.first_phase, static_cast<int>(scenario.phases.size()),
          scenario.cut.elapsed_s > 0.0};
}

std::shared_ptr<MotionProblem> ProblemCache::acquire(const Scenario& scenario) {
  std::vector<std::shared_ptr<MotionProblem>>& kept = problems_[key_of(scenario)];
  for (const std::shared_ptr<MotionProblem>& problem : kept)
    if (problem.use_count() == 1 && problem->rebase(scenario, keep_margins_)) {
      ++counts_.rebased;
      return problem;
    }
  // A new problem of a kept shape shares its shape (built once, immutable).
  kept.push_back(kept.empty() ? MotionProblem::create(scenario, options_)
                              : MotionProblem::create(scenario, options_, kept.front()->shape()));
  ++counts_.built;
  return kept.back();
}

int ProblemCache::size() const {
  int count = 0;
  for (const auto& [key, kept] : problems_) count += static_cast<int>(kept.size());
  return count;
}

}  // namespace mcpc::planner
