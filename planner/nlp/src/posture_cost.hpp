// The regularisation terms outside eq. (6.1) (docs/scenarios.md, docs/convergence.md):
//   posture:        w_p Σ_k Σ_c Σ_m (p_{k,c,m} − q0_c)²   over the free joint control points,
//   final posture:  w_f Σ_c (p_{last,c,8} − q_final_c)²  (the motion's end: the last point),
// and the hard final posture (`final_posture` in a scenario) as bounds on the last phase's last
// control points. Each term is a square of one variable, so its residuals are √w (z_v − target),
// its Gauss–Newton Hessian is exact and diagonal (2 w per term) and lies inside the Hessian
// structure (every variable shares an interval with itself). Private to planner/nlp.
#pragma once

#include <vector>

#include "problem_layout.hpp"

namespace mcpc::planner::detail {

class PostureCost {
 public:
  struct Term {
    int var = -1;
    double weight = 0.0;
    double target = 0.0;
  };

  PostureCost(const Scenario& scenario, const ProblemLayout& layout);

  // The terms, in the order of their residuals (posture first, then final posture).
  const std::vector<Term>& terms() const { return terms_; }
  int residual_count() const { return static_cast<int>(terms_.size()); }
  // The cost at z; adds its gradient into grad and writes its residuals into residuals (each may
  // be null). Allocates nothing.
  double evaluate(const double* z, double* grad, double* residuals) const;
  // The posture term's and the final-posture term's parts of evaluate's cost.
  double posture_cost(const double* z) const;
  double final_posture_cost(const double* z) const;
  // Narrows the variable bounds to the imposed final posture (±kFinalPostureTolerance_rad).
  void narrow_bounds(double* lower, double* upper) const;

 private:
  std::vector<Term> terms_;
  int posture_terms_ = 0;
  struct Imposed {
    int var = -1;
    double value = 0.0;
  };
  std::vector<Imposed> imposed_;
};

}  // namespace mcpc::planner::detail
