// Partitioned quasi-Newton (Griewank and Toint) for the constraints' curvature: the Lagrangian's
// constraint part Σ_i λ_i g_i(z) is a sum of element functions, one per interval, each depending
// on the interval's few local variables only. Each element keeps a small dense symmetric matrix
// B_v ≈ ∇²(Σ_{i ∈ v} λ_i g_i) over its locals, updated from the step s_v (its locals' part of
// z_{k+1} − z_k) and the change of its gradient at the new multipliers,
//     y_v = (J_v(z_{k+1}) − J_v(z_k))ᵀ λ_{k+1},
// and the blocks are summed into the Hessian structure the problem already has (every pair of
// variables sharing an interval). The update is Powell's damped BFGS (positive definite blocks;
// SR1, which models indefinite curvature, sent IPOPT into inertia corrections of δ ≈ 1e4 on most
// iterations: partitioned_quasi_newton.cpp). The memory lives as long as this object (a
// warm-started solve of the same problem keeps it). Private to planner/nlp; docs/convergence.md.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace mcpc::planner::detail {

class PartitionedQuasiNewton {
 public:
  // An element: its locals (sorted global variables), its rows (from row_begin on, each with
  // the indices into locals of its Jacobian entries, which start at jac_begin and follow each
  // other row by row), and where its packed lower triangle (l(l+1)/2 + l', l ≥ l') goes in the
  // Hessian's values. The vectors must outlive this object.
  struct Element {
    const std::vector<int>* locals = nullptr;
    int row_begin = 0;
    const std::vector<std::vector<int>>* row_locals = nullptr;
    long jac_begin = 0;
    const std::vector<int>* hessian_index = nullptr;
  };
  struct Statistics {
    long updates = 0;  // element updates applied
    long skipped = 0;  // element updates skipped (no step, no curvature, |rᵀs| too small)
  };

  PartitionedQuasiNewton() = default;
  PartitionedQuasiNewton(std::vector<Element> elements, int variables, long jacobian_nonzeros);

  bool empty() const { return elements_.empty(); }
  // At z with the Jacobian's values and the multipliers (scaled rows, IPOPT's sign: the
  // Lagrangian is σ f + λᵀ g): updates every element from the last point it saw, then remembers
  // this one. The same z again only replaces the remembered Jacobian. Allocates nothing.
  void update(const double* z, const double* jacobian, const double* lambda);
  // Adds Σ_v B_v into the Hessian's values.
  void add(double* values) const;
  // Forgets the point and sets every B_v to zero (a new problem structure, a test).
  void reset();
  const Statistics& statistics() const { return statistics_; }

 private:
  std::vector<Element> elements_;
  std::vector<Eigen::MatrixXd> blocks_;
  Eigen::VectorXd z_last_;
  std::vector<double> jacobian_last_;
  bool has_last_ = false;
  long jacobian_nonzeros_ = 0;
  Eigen::VectorXd s_, y_, r_;  // workspaces, the largest element's size
  Statistics statistics_;
};

}  // namespace mcpc::planner::detail
