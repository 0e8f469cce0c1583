// The cost's terms behind one interface (docs/planner.md): eq. (6.1)'s torque, jerk and time
// terms and the contact regularisation (the posture terms are posture_cost.hpp's). A term may
// have a part per interval, evaluated by the interval loop of motion_problem_impl.hpp with the
// interval's sources and rows (its value into the interval's share, its residuals for the
// Gauss–Newton Hessian, its gradient over the interval's locals, its residuals' Jacobian rows),
// and a part per phase evaluated from the layout alone (value and gradient). Terms are called in
// the order they are registered (registered_cost_terms), so that every sum is taken in one fixed
// order. Private to planner/nlp.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "../constraints/constraint_family.hpp"

namespace mcpc::planner::detail {

// An interval's share of the cost and of its gradient (summed in interval order after the
// parallel loop: the same sums on any number of threads).
struct IntervalCost {
  double cost = 0.0;
  double duration = 0.0;     // ∂(share)/∂T of the phase's duration
  double contact = 0.0;      // the contact regularisation's part of cost
  double torque_sq = 0.0;    // Σ_j ρ_jᵀ G ρ_j (the torque term's, from value to gradient)
  double contact_sq = 0.0;   // Σ weight · e² of the regularised rows (likewise)
  Eigen::VectorXd gradient;  // over the interval's locals
};

// ∂ρ/∂(locals) of one interval source: a view of the first locals' columns of a buffer sized
// once for the phase's largest interval (column-major, so the view is contiguous).
using LocalJacobian = Eigen::Map<Eigen::MatrixXd>;

// What an interval gives its cost terms.
struct IntervalCostContext {
  const ProblemLayout* layout = nullptr;
  const PhaseSetup* phase = nullptr;
  const std::vector<int>* locals = nullptr;  // sorted global variables
  const std::vector<std::vector<int>>* row_locals = nullptr;
  const std::vector<bool>* regularised = nullptr;  // per family
  int phase_index = 0, interval = 0;
  bool end_knot = false;    // grid: the phase's final knot (constraints only, no cost)
  double h = 0.0;           // the interval's duration T / 6
  double T = 0.0;           // the phase's duration
  int duration_local = -1;  // the phase duration's index in locals (−1: none)
  std::array<const Eigen::MatrixXd*, kIntervalSources> rho{};
  std::array<const LocalJacobian*, kIntervalSources> jl{};
  const double* g = nullptr;        // the interval's rows' scaled values
  const double* entries = nullptr;  // the interval's rows' scaled Jacobian entries, row by row
  IntervalCost* share = nullptr;
  int local_of(int var) const {
    const auto it = std::lower_bound(locals->begin(), locals->end(), var);
    return it != locals->end() && *it == var ? static_cast<int>(it - locals->begin()) : -1;
  }
};

class CostTerm {
 public:
  virtual ~CostTerm() = default;
  virtual const char* name() const = 0;

  // Per interval: its residuals for an interval of the phase; the value (added into the share)
  // and the residuals written from `residuals` on; with the Jacobian, the gradient over the
  // locals (added into share->gradient, zeroed before the first term) and, per row, what a
  // row's unscaled entries add (rows in order, after each row's entries); for the Gauss–Newton
  // Hessian, its residuals' rows of J (over the locals) from row `first` on.
  virtual int interval_residuals(const PhaseSetup& phase, const ProblemLayout& layout) const {
    (void)phase;
    (void)layout;
    return 0;
  }
  virtual void interval_value(const IntervalCostContext& at, double* residuals) const {
    (void)at;
    (void)residuals;
  }
  virtual void interval_gradient(const IntervalCostContext& at) const { (void)at; }
  virtual bool has_row_gradient() const { return false; }
  virtual void row_gradient(const IntervalCostContext& at, std::size_t row,
                            const double* unscaled_entries) const {
    (void)at;
    (void)row;
    (void)unscaled_entries;
  }
  virtual void interval_residual_jacobian(const IntervalCostContext& at, const double* residuals,
                                          Eigen::Ref<Eigen::MatrixXd> J) const {
    (void)at;
    (void)residuals;
    (void)J;
  }

  // Per phase, from the loaded layout: the value (added into cost) and gradient (into grad).
  virtual void phase_value(const ProblemLayout& layout, int phase, double& cost,
                           double* grad) const {
    (void)layout;
    (void)phase;
    (void)cost;
    (void)grad;
  }
};

// The order-independent terms (one file each): contact regularisation, jerk, time. The torque
// term depends on the Taylor order (torque_cost.hpp).
std::unique_ptr<CostTerm> make_contact_regularisation(double weight, bool grid, int points);
std::unique_ptr<CostTerm> make_jerk_cost(double weight);
std::unique_ptr<CostTerm> make_time_cost(double weight);

}  // namespace mcpc::planner::detail
