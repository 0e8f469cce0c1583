// The Hessian of the Lagrangian by finite differences of its analytic gradient: a reference and
// a measurement tool (what an exact Hessian would buy IPOPT), not a production Hessian: each
// evaluation costs one analytic Jacobian evaluation per colour (below), tens to hundreds.
//
//     L(z) = σ f(z) + Σ_i λ_i g_i(z),   ∇L(z) = σ ∇f(z) + J(z)ᵀ λ,
//     H e_j ≈ (∇L(z + h_j e_j) − ∇L(z)) / h_j,   h_j = √ε max(1, |z_j|)   (forward differences).
//
// Every pair of variables whose entry is in the problem's Hessian structure (every pair sharing an
// interval) may be nonzero; no other may. The columns are compressed by a colouring of that
// structure (Curtis, Powell and Reid; with the symmetry, Powell and Toint): the columns of one
// colour are perturbed together, and a single gradient difference gives every entry of them
// that it determines. The variables that are adjacent to very many (a phase's duration and
// contact shares enter every interval of the phase) would force every column of a phase into a
// colour of its own; they are set apart as "dense": a dense column's colour has no two dense
// columns with a common neighbour (its entries in every row are read off), a sparse column's
// colour no two sparse columns with a common sparse neighbour (its entries in sparse rows are read
// off), and the entries between a dense and a sparse variable come from the dense column
// (symmetry). Entries determined twice (from both columns) are averaged: the result is symmetric.
// The dense threshold is the one, of a few tried, that gives the fewest colours.
//
// Error: O(√ε) relative (forward differences of an exact gradient); the entries outside the
// structure, which the colouring assumes are zero, are tested to be (test_finite_difference_
// hessian.cpp). Configuration-time code: the constructor colours once; evaluate() allocates
// nothing after the first call. docs/convergence.md.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "mcpc/planner/motion_problem.hpp"

namespace mcpc::planner {

class FiniteDifferenceHessian {
 public:
  // Colours the problem's Hessian structure (hessian_structure(): the lower triangle). The
  // problem must outlive this object and keep its structure. With gauss_newton_cost, the cost's
  // part is its Gauss–Newton Hessian (MotionProblem::hessian) and only the constraints' part
  // Σ λ_i ∇²g_i comes from differences (of J(z)ᵀλ): what the constraints' curvature alone buys.
  explicit FiniteDifferenceHessian(MotionProblem& problem, bool gauss_newton_cost = false);

  // σ ∇²f + Σ_i λ_i ∇²g_i at z, in the problem's Hessian structure (hessian_nonzeros() values).
  // lambda: one multiplier per row (IPOPT's, for the scaled rows the problem returns). false
  // when the problem cannot be evaluated at z or at a perturbed point (a singular contact-force
  // distribution). Leaves the problem's cached evaluation at a perturbed point.
  [[nodiscard]] bool evaluate(const double* z, double obj_factor, const double* lambda,
                              double* values);

  // ∇L(z) = σ ∇f(z) + J(z)ᵀ λ (n values); false when the problem cannot be evaluated at z.
  [[nodiscard]] bool lagrangian_gradient(const double* z, double obj_factor, const double* lambda,
                                         double* out);

  // Gradient evaluations per Hessian (one per colour; plus the one at z, usually cached).
  int colours() const { return static_cast<int>(groups_.size()); }
  // The variables coloured as dense, and how many colours they take.
  int dense_variables() const { return dense_count_; }
  int dense_colours() const { return dense_colours_; }
  // Evaluations so far and the seconds they took (the whole evaluate()).
  long evaluations() const { return evaluations_; }
  double seconds() const { return seconds_; }

 private:
  // One value read off a colour's gradient difference: values[entry] += weight d[row] / h[column].
  struct Pick {
    int entry, row, column;
    double weight;
  };
  struct Group {
    std::vector<int> columns;
    std::vector<Pick> picks;
  };

  MotionProblem& problem_;
  bool gauss_newton_cost_ = false;
  int n_ = 0;
  std::vector<int> jac_rows_, jac_cols_;
  std::vector<Group> groups_;
  int dense_count_ = 0, dense_colours_ = 0;
  Eigen::VectorXd jac_values_, base_, perturbed_, point_, step_, cost_hessian_;
  long evaluations_ = 0;
  double seconds_ = 0.0;
};

}  // namespace mcpc::planner
