#include "posture_cost.hpp"

#include <algorithm>
#include <cmath>

namespace mcpc::planner::detail {

PostureCost::PostureCost(const Scenario& scenario, const ProblemLayout& layout) {
  const int phases = layout.phases();
  const int nc = layout.coordinates();
  if (scenario.cost.posture > 0.0)
    for (int k = 0; k < phases; ++k)
      for (int c = 6; c < nc; ++c)
        for (int m = 0; m < 9; ++m) {
          const int var = layout.point_var(k, c, m);
          if (var >= 0)
            terms_.push_back({var, scenario.cost.posture, scenario.initial_joints(c - 6)});
        }
  posture_terms_ = static_cast<int>(terms_.size());
  const int last = phases - 1;
  for (int c = 6; c < nc; ++c) {
    const int var = last >= 0 ? layout.point_var(last, c, 8) : -1;
    if (var < 0) continue;  // a locked joint
    // A scenario built in code may leave the final posture empty: the initial one, not imposed.
    const int j = c - 6;
    const double target =
        j < scenario.final_joints.size() ? scenario.final_joints(j) : scenario.initial_joints(j);
    if (scenario.cost.final_posture > 0.0)
      terms_.push_back({var, scenario.cost.final_posture, target});
    if (static_cast<std::size_t>(j) < scenario.final_imposed.size() &&
        scenario.final_imposed[static_cast<std::size_t>(j)])
      imposed_.push_back({var, target});
  }
}

double PostureCost::evaluate(const double* z, double* grad, double* residuals) const {
  double cost = 0.0;
  for (const Term& t : terms_) {
    const double d = z[t.var] - t.target;
    cost += t.weight * d * d;
    if (grad) grad[t.var] += 2.0 * t.weight * d;
    if (residuals) *residuals++ = std::sqrt(t.weight) * d;
  }
  return cost;
}

double PostureCost::posture_cost(const double* z) const {
  double cost = 0.0;
  for (int i = 0; i < posture_terms_; ++i) {
    const Term& t = terms_[static_cast<std::size_t>(i)];
    cost += t.weight * (z[t.var] - t.target) * (z[t.var] - t.target);
  }
  return cost;
}

double PostureCost::final_posture_cost(const double* z) const {
  double cost = 0.0;
  for (std::size_t i = static_cast<std::size_t>(posture_terms_); i < terms_.size(); ++i) {
    const Term& t = terms_[i];
    cost += t.weight * (z[t.var] - t.target) * (z[t.var] - t.target);
  }
  return cost;
}

void PostureCost::narrow_bounds(double* lower, double* upper) const {
  for (const Imposed& i : imposed_) {
    lower[i.var] = std::max(lower[i.var], i.value - kFinalPostureTolerance_rad);
    upper[i.var] = std::min(upper[i.var], i.value + kFinalPostureTolerance_rad);
  }
}

}  // namespace mcpc::planner::detail
