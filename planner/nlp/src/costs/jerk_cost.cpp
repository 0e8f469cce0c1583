// The jerk term of eq. (6.1), b ∫ Σ_c (d³q_c/dt³)² dt over the free joints, integrated exactly:
// d³q/ds³ is constant on a cubic segment, Σ_m p_{i+m} d_m, the jerk that over h³, so the interval
// contributes h · jerk² = (Σ p d)² / h⁵. Its value and gradient per phase come from the layout;
// per interval its residuals √b (Σ_m p_{i+m} d_m) h^(−5/2) (∂r/∂T = −5r / (2T)) for the
// Gauss–Newton Hessian.
#include <cmath>

#include "cost_term.hpp"
#include "mcpc/planner/bspline.hpp"

namespace mcpc::planner::detail {
namespace {

class JerkCost final : public CostTerm {
 public:
  explicit JerkCost(double weight) : weight_(weight) {}
  const char* name() const override { return "jerk"; }

  int interval_residuals(const PhaseSetup&, const ProblemLayout& layout) const override {
    int count = 0;
    for (int c = 6; c < layout.coordinates(); ++c) count += !layout.locked(c);
    return count;
  }
  void interval_value(const IntervalCostContext& at, double* residual) const override {
    const ProblemLayout& layout = *at.layout;
    const Eigen::Matrix4d d3 = segment_basis(at.interval, 3, 1.0);
    const Eigen::MatrixXd& pts = layout.points(at.phase_index);
    const double scale = residual_scale(at);
    for (int c = 6; c < layout.coordinates(); ++c) {
      if (layout.locked(c)) continue;
      double sum = 0.0;
      for (int m = 0; m < 4; ++m) sum += pts(c, at.interval + m) * d3(m, 0);
      *residual++ = scale * sum;
    }
  }
  void interval_residual_jacobian(const IntervalCostContext& at, const double* residuals,
                                  Eigen::Ref<Eigen::MatrixXd> J) const override {
    const ProblemLayout& layout = *at.layout;
    const Eigen::Matrix4d d3 = segment_basis(at.interval, 3, 1.0);
    const double scale = residual_scale(at);
    int row = 0;
    for (int c = 6; c < layout.coordinates(); ++c) {
      if (layout.locked(c)) continue;
      for (int m = 0; m < 4; ++m) {
        const PointExpression e = layout.point(at.phase_index, c, at.interval + m);
        for (int t = 0; t < e.count; ++t)
          J(row, at.local_of(e.vars[t])) += scale * d3(m, 0) * e.grads[t];
      }
      ++row;
    }
    if (at.duration_local >= 0)
      for (int r = 0; r < row; ++r) J(r, at.duration_local) += -2.5 * residuals[r] / at.T;
  }

  void phase_value(const ProblemLayout& layout, int k, double& cost, double* grad) const override {
    if (weight_ == 0.0) return;
    const double T = layout.duration(k);
    const double h = T / kIntervalsPerPhase;
    const Eigen::MatrixXd& pts = layout.points(k);
    for (int i = 0; i < kIntervalsPerPhase; ++i) {
      const Eigen::Matrix4d d3 = segment_basis(i, 3, 1.0);
      const double h5 = std::pow(h, 5);
      for (int c = 6; c < layout.coordinates(); ++c) {
        if (layout.locked(c)) continue;
        double sum = 0.0;
        for (int m = 0; m < 4; ++m) sum += pts(c, i + m) * d3(m, 0);
        cost += weight_ * sum * sum / h5;
        const double d_sum = 2.0 * weight_ * sum / h5;
        for (int m = 0; m < 4; ++m) {
          const PointExpression e = layout.point(k, c, i + m);
          for (int t = 0; t < e.count; ++t) grad[e.vars[t]] += d_sum * d3(m, 0) * e.grads[t];
        }
        // ∂/∂T of (Σ p d)² h⁻⁵ at fixed points: −5 (Σ p d)² h⁻⁶ / 6.
        grad[layout.duration_var(k)] += -5.0 * weight_ * sum * sum / (h5 * h) / kIntervalsPerPhase;
      }
    }
  }

 private:
  // √b h^(−5/2); the final knot of a grid phase carries no cost.
  double residual_scale(const IntervalCostContext& at) const {
    return at.end_knot ? 0.0 : std::sqrt(weight_) * std::pow(at.h, -2.5);
  }
  double weight_;
};

}  // namespace

std::unique_ptr<CostTerm> make_jerk_cost(double weight) {
  return std::make_unique<JerkCost>(weight);
}

}  // namespace mcpc::planner::detail
