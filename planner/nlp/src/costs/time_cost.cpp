// The time term of eq. (6.1), c Σ_k T_k: linear in the durations, so no residuals (the
// Gauss–Newton Hessian has no part of it).
#include "cost_term.hpp"

namespace mcpc::planner::detail {
namespace {

class TimeCost final : public CostTerm {
 public:
  explicit TimeCost(double weight) : weight_(weight) {}
  const char* name() const override { return "time"; }
  void phase_value(const ProblemLayout& layout, int k, double& cost, double* grad) const override {
    cost += weight_ * layout.duration(k);
    grad[layout.duration_var(k)] += weight_;
  }

 private:
  double weight_;
};

}  // namespace

std::unique_ptr<CostTerm> make_time_cost(double weight) {
  return std::make_unique<TimeCost>(weight);
}

}  // namespace mcpc::planner::detail
