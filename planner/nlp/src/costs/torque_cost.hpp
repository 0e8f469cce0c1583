// The torque term of eq. (6.1), a ∫ Σ_j τ_j² dt, for the Taylor order N: per interval
//   taylor: a h ∫₀¹ Σ_j P_j(s)² ds = a h Σ_j ρ_jᵀ G ρ_j, G the order-N Bernstein Gram matrix;
//   grid:   a h Σ_j τ_j(0)² (the value at the interval's start).
// Its residuals are √(a h) Lᵀρ_j (G = L Lᵀ) per joint (taylor) or √(a h) τ_j(0) (grid); through
// √h they also depend on T: ∂r/∂T = r / (2T). Private to planner/nlp.
#pragma once

#include <cmath>

#include <Eigen/Cholesky>

#include "cost_term.hpp"
#include "mcpc/planner/bspline.hpp"
#include "mcpc/taylor/bernstein.hpp"

namespace mcpc::planner::detail {

// ∫₀¹ b_i b_j ds for the order-N Bernstein basis: C(N,i) C(N,j) / ((2N+1) C(2N, i+j)).
template <int N>
Eigen::Matrix<double, N + 1, N + 1> bernstein_gram() {
  Eigen::Matrix<double, N + 1, N + 1> G;
  for (int i = 0; i <= N; ++i)
    for (int j = 0; j <= N; ++j)
      G(i, j) = taylor::detail::binomial(N, i) * taylor::detail::binomial(N, j) /
                ((2 * N + 1) * taylor::detail::binomial(2 * N, i + j));
  return G;
}

template <int N, bool Grid>
class TorqueCost final : public CostTerm {
 public:
  static constexpr int M = N + 1;

  explicit TorqueCost(double weight)
      : weight_(weight),
        gram_(bernstein_gram<N>()),
        gram_root_(gram_.llt().matrixL().transpose()) {}

  const char* name() const override { return "torque"; }
  int interval_residuals(const PhaseSetup& phase, const ProblemLayout&) const override {
    return phase.torque_outputs * (Grid ? 1 : M);
  }
  void interval_value(const IntervalCostContext& at, double* residual) const override {
    const PhaseSetup& ph = *at.phase;
    const Eigen::MatrixXd& rho = *at.rho[source_index(IntervalSource::dynamics)];
    const double a = weight_of(at);
    double torque_sq = 0.0;
    for (int j = 0; j < ph.torque_outputs; ++j) {
      if (Grid) {
        torque_sq += rho(j, 0) * rho(j, 0);
      } else {
        const Eigen::Matrix<double, M, 1> r = rho.row(j).transpose();
        torque_sq += r.dot(gram_ * r);
      }
    }
    at.share->cost += a * at.h * torque_sq;
    at.share->torque_sq = torque_sq;
    const double root_a = std::sqrt(a * at.h);
    for (int j = 0; j < ph.torque_outputs; ++j) {
      if (Grid) {
        *residual++ = root_a * rho(j, 0);
      } else {
        const Eigen::Matrix<double, M, 1> r = gram_root_ * rho.row(j).transpose();
        for (int m = 0; m < M; ++m) *residual++ = root_a * r(m);
      }
    }
  }
  void interval_gradient(const IntervalCostContext& at) const override {
    const PhaseSetup& ph = *at.phase;
    const Eigen::MatrixXd& rho = *at.rho[source_index(IntervalSource::dynamics)];
    const LocalJacobian& jl = *at.jl[source_index(IntervalSource::dynamics)];
    const double a = weight_of(at);
    Eigen::VectorXd& grad = at.share->gradient;
    const int nl = static_cast<int>(at.locals->size());
    for (int j = 0; j < ph.torque_outputs; ++j) {
      if (Grid) {
        for (int l = 0; l < nl; ++l) grad(l) += 2.0 * a * at.h * rho(j, 0) * jl(j * M, l);
      } else {
        const Eigen::Matrix<double, M, 1> gr = 2.0 * a * at.h * (gram_ * rho.row(j).transpose());
        for (int l = 0; l < nl; ++l) grad(l) += gr.dot(jl.template block<M, 1>(j * M, l));
      }
    }
    at.share->duration += a / kIntervalsPerPhase * at.share->torque_sq;
  }
  void interval_residual_jacobian(const IntervalCostContext& at, const double* residuals,
                                  Eigen::Ref<Eigen::MatrixXd> J) const override {
    const PhaseSetup& ph = *at.phase;
    const LocalJacobian& jl = *at.jl[source_index(IntervalSource::dynamics)];
    const double root_a = std::sqrt(weight_of(at) * at.h);
    int row = 0;
    for (int j = 0; j < ph.torque_outputs; ++j) {
      if (Grid) {
        J.row(row++) = root_a * jl.row(j * M);
      } else {
        J.middleRows(row, M).noalias() = root_a * gram_root_ * jl.middleRows(j * M, M);
        row += M;
      }
    }
    if (at.duration_local >= 0)
      for (int r = 0; r < row; ++r) J(r, at.duration_local) += residuals[r] / (2.0 * at.T);
  }

 private:
  // The final knot of a grid phase only carries constraints: the cost sums over interval starts.
  double weight_of(const IntervalCostContext& at) const { return at.end_knot ? 0.0 : weight_; }

  double weight_;
  Eigen::Matrix<double, M, M> gram_;
  Eigen::Matrix<double, M, M> gram_root_;  // Lᵀ with gram_ = L Lᵀ: ρᵀGρ = |Lᵀρ|²
};

}  // namespace mcpc::planner::detail
