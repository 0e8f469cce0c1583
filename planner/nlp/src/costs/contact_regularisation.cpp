// The contact regularisation (outside eq. 6.1; docs/planner.md): weight · h · e² per control point
// of every row whose family is regularised (the contact position and orientation errors, e the
// scaled row, |e| ≤ 1), weight = ProblemOptions::contact_regularisation / (N + 1) on the taylor
// rows (the N + 1 control points of an error share it), the whole weight per knot on the grid. It
// keeps the errors inside their bounds instead of on them, where the rows of a static contact are
// degenerate. Residuals √(weight h) e, ∂r/∂T = r / (2T) through √h.
#include <cmath>

#include "cost_term.hpp"
#include "mcpc/planner/bspline.hpp"

namespace mcpc::planner::detail {
namespace {

class ContactRegularisation final : public CostTerm {
 public:
  explicit ContactRegularisation(double weight) : weight_(weight) {}
  const char* name() const override { return "contact regularisation"; }
  int interval_residuals(const PhaseSetup& phase, const ProblemLayout&) const override {
    return phase.regularised_rows;
  }
  void interval_value(const IntervalCostContext& at, double* residual) const override {
    const double weight = weight_of(at);
    const double root_c = std::sqrt(weight * at.h);
    double contact_sq = 0.0;
    const std::vector<RowSpec>& rows = at.phase->rows;
    for (std::size_t r = 0; r < rows.size(); ++r) {
      if (!(*at.regularised)[static_cast<std::size_t>(rows[r].family)]) continue;
      const double e = at.g[r];
      at.share->cost += weight * at.h * e * e;
      contact_sq += weight * e * e;
      *residual++ = root_c * e;
    }
    at.share->contact_sq = contact_sq;
    at.share->contact = at.h * contact_sq;
  }
  void interval_gradient(const IntervalCostContext& at) const override {
    at.share->duration += at.share->contact_sq / kIntervalsPerPhase;
  }
  bool has_row_gradient() const override { return true; }
  void row_gradient(const IntervalCostContext& at, std::size_t r,
                    const double* unscaled_entries) const override {
    const RowSpec& spec = at.phase->rows[r];
    if (!(*at.regularised)[static_cast<std::size_t>(spec.family)]) return;
    const double weight = weight_of(at);
    const std::vector<int>& locals = (*at.row_locals)[r];
    Eigen::VectorXd& grad = at.share->gradient;
    for (std::size_t i = 0; i < locals.size(); ++i)
      grad(locals[i]) += 2.0 * weight * at.h * at.g[r] * unscaled_entries[i] * spec.scale;
  }
  void interval_residual_jacobian(const IntervalCostContext& at, const double* residuals,
                                  Eigen::Ref<Eigen::MatrixXd> J) const override {
    const double root_c = std::sqrt(weight_of(at) * at.h);
    const std::vector<RowSpec>& rows = at.phase->rows;
    const double* values = at.entries;
    int row = 0;
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const std::vector<int>& locals = (*at.row_locals)[r];
      if ((*at.regularised)[static_cast<std::size_t>(rows[r].family)]) {
        for (std::size_t t = 0; t < locals.size(); ++t) J(row, locals[t]) += root_c * values[t];
        ++row;
      }
      values += locals.size();
    }
    if (at.duration_local >= 0)
      for (int r = 0; r < row; ++r) J(r, at.duration_local) += residuals[r] / (2.0 * at.T);
  }

 private:
  // The final knot of a grid phase only carries constraints.
  double weight_of(const IntervalCostContext& at) const { return at.end_knot ? 0.0 : weight_; }
  double weight_;
};

}  // namespace

std::unique_ptr<CostTerm> make_contact_regularisation(double weight, bool grid, int points) {
  return std::make_unique<ContactRegularisation>(grid ? weight : weight / points);
}

}  // namespace mcpc::planner::detail
