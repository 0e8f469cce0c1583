// The contact-orientation family: per active placement, the orientation error of its contact
// frame R against the placement's R_t = Rz(ψ) Ry(θ) Rx(φ), e = ½ vee(R_tᵀ R − Rᵀ R_t), |e_i| ≤ ε:
//   e_x = ½ Σ_c (R_t(c,2) R(c,1) − R_t(c,1) R(c,2)),  e_y = ½ Σ_c (R_t(c,0) R(c,2) − R_t(c,2)
//   R(c,0)), e_z = ½ Σ_c (R_t(c,1) R(c,0) − R_t(c,0) R(c,1)),
// each a row of nine terms over R's entries whose coefficients depend on the placement's angles
// (free components are variables: the coefficients' derivatives give their Jacobian entries).
#include <cmath>

#include "contact_rows.hpp"
#include "families.hpp"

namespace mcpc::planner::detail {
namespace {

class ContactOrientationRows final : public ContactRows {
 public:
  const char* name() const override { return "contact orientation"; }
  void add_rows(PhaseRows& rows, const RowScopeSite& site) override {
    const double tolerance = rows.scenario().orientation_tolerance_rad;
    const int R0 = site.frame_output + 3;  // R(c, col) is output R0 + 3c + col
    std::vector<Term> terms;
    for (int c = 0; c < 3; ++c)
      for (int col = 0; col < 3; ++col)
        terms.push_back({IntervalSource::kinematics, R0 + 3 * c + col, 0.0});
    for (int e = 0; e < 3; ++e) rows.add(contact_spec(rows, site, tolerance, 3 + e), terms);
  }
  void extra_variables(const RowSpec& spec, const ProblemLayout& layout,
                       std::vector<int>& vars) const override {
    for (int e = 3; e < 6; ++e)
      if (layout.free_var(spec.placement, e) >= 0)
        vars.push_back(layout.free_var(spec.placement, e));
  }
  void add_extra_derivative(const RowSpec& spec, int var, const RowEvaluation& at,
                            double& d) const override {
    const Eigen::MatrixXd& rho = *at.rho[source_index(IntervalSource::kinematics)];
    for (int e = 0; e < 3; ++e)
      if (var == at.layout->free_var(spec.placement, 3 + e))
        for (int t = spec.term_begin; t < spec.term_begin + spec.term_count; ++t)
          d += at.coefficient_derivatives[t][static_cast<std::size_t>(e)] *
               rho(at.terms[t].output, at.column);
  }
  bool varying_coefficients() const override { return true; }
  void coefficients(const RowSpec& spec, const ProblemLayout& layout, const double* z,
                    double* coefficient, std::array<double, 3>* derivative) const override {
    const Eigen::Matrix<double, 6, 1> pose = layout.placement_pose(spec.placement, z);
    const double cr = std::cos(pose(3)), sr = std::sin(pose(3));
    const double cp = std::cos(pose(4)), sp = std::sin(pose(4));
    const double cy = std::cos(pose(5)), sy = std::sin(pose(5));
    Eigen::Matrix3d Rx, Ry, Rz, dRx, dRy, dRz;
    Rx << 1, 0, 0, 0, cr, -sr, 0, sr, cr;
    Ry << cp, 0, sp, 0, 1, 0, -sp, 0, cp;
    Rz << cy, -sy, 0, sy, cy, 0, 0, 0, 1;
    dRx << 0, 0, 0, 0, -sr, -cr, 0, cr, -sr;
    dRy << -sp, 0, cp, 0, 0, 0, -cp, 0, -sp;
    dRz << -sy, -cy, 0, cy, -sy, 0, 0, 0, 0;
    // R_t and its derivatives with respect to roll, pitch, yaw.
    const std::array<Eigen::Matrix3d, 4> Rt = {Rz * Ry * Rx, Rz * Ry * dRx, Rz * dRy * Rx,
                                               dRz * Ry * Rx};
    const int e = spec.component - 3;
    // (column of R used with +, column of R_t with it), (column with −, its R_t column).
    static const int plus_col[3] = {1, 2, 0}, plus_t[3] = {2, 0, 1};
    static const int minus_col[3] = {2, 0, 1}, minus_t[3] = {1, 2, 0};
    for (int c = 0; c < 3; ++c)
      for (int col = 0; col < 3; ++col) {
        const int t = 3 * c + col;
        for (int d = 0; d < 4; ++d) {
          double value = 0.0;
          if (col == plus_col[e]) value += 0.5 * Rt[static_cast<std::size_t>(d)](c, plus_t[e]);
          if (col == minus_col[e]) value -= 0.5 * Rt[static_cast<std::size_t>(d)](c, minus_t[e]);
          if (d == 0)
            coefficient[t] = value;
          else
            derivative[t][static_cast<std::size_t>(d - 1)] = value;
        }
      }
  }
};

}  // namespace

std::unique_ptr<RowFamily> make_contact_orientation_rows() {
  return std::make_unique<ContactOrientationRows>();
}

}  // namespace mcpc::planner::detail
