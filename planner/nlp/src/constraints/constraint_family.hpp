// A constraint family of the per-interval rows (torque, normal force, friction, contact position,
// contact orientation, swing clearance, …): one interface, one file per family, registered in
// families.cpp (docs/planner.md, "How to add a family"). The problem never asks which family a
// row is of; it asks the row's family.
//
// A family adds its rows for a phase (PhaseRows::add), each a linear combination of outputs of
// the interval sources (interval_source.hpp) at one control point ρ_m (taylor) or at the knot
// (grid):   g = Σ_t c_t ρ_{source_t, output_t, m} − target(z),   lower ≤ g ≤ upper   (scaled).
// The same row spec repeats on every interval of the phase; the family's hooks give what varies
// with the interval (bounds, the margin's sign) and what does not come from the interval
// sources (a target of free variables, coefficients that depend on the variables). The rows'
// structure follows from the sources' dependence and extra_variables, never from values.
// Private to planner/nlp.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../problem_layout.hpp"
#include "interval_source.hpp"
#include "mcpc/collision/distance.hpp"
#include "mcpc/planner/interval_dynamics.hpp"
#include "mcpc/planner/interval_kinematics.hpp"

namespace mcpc::planner::detail {

// One term c · ρ_{source, output, m} of a row.
struct Term {
  IntervalSource source = IntervalSource::dynamics;
  int output = 0;
  double coefficient = 1.0;
};

// A row of a phase, the same on each of its intervals.
struct RowSpec {
  int family = 0;   // index of its family in the problem's families
  int record = -1;  // the family's own record of this row (its tables), or −1
  int m = 0;        // control point (taylor) or 0 (grid: the value at the interval's start)
  int term_begin = 0, term_count = 0;  // in the phase's terms
  double lower = 0.0, upper = 0.0;     // without margins, unscaled
  double scale = 1.0;
  double range = 1.0;  // natural range, for the margin cap (unscaled)
  int placement = -1;  // contact rows: the placement
  int component = -1;  // contact rows: the pose component (x, y, z, roll, pitch, yaw)
  std::string what;
};

// Where a row is evaluated: its phase, interval and control point's place in the phase.
struct RowSite {
  int phase = 0;
  int interval = 0;
  bool end_knot = false;     // grid: the phase's final knot
  bool phase_start = false;  // the row's point is the phase's first (its force share is fixed)
  bool phase_end = false;    // the row's point is the phase's last
};

// What a family's Jacobian hook sees of an evaluated interval.
struct RowEvaluation {
  const ProblemLayout* layout = nullptr;
  std::array<const Eigen::MatrixXd*, kIntervalSources> rho{};  // per source: outputs × points
  int column = 0;                                              // the row's point in ρ
  const Term* terms = nullptr;                                 // the phase's terms
  // Per term of the phase: the derivatives of its coefficient (varying_coefficients families).
  const std::array<double, 3>* coefficient_derivatives = nullptr;
};

class PhaseRows;

// The entity a family adds rows for (PhaseRows walks them in this order, so that the rows of one
// contact point or placement stay together whatever the families).
enum class RowScope {
  joint,          // per joint (site.joint)
  contact_point,  // per point of an active placement (site.active, placement, point, force_point)
  placement,      // per active placement (site.active, placement, frame_output)
  free_body,      // per contact body not active in the phase (site.body)
  phase,          // once per phase
};

struct RowScopeSite {
  int joint = -1;
  int active = -1;        // index among the phase's placements
  int placement = -1;     // scenario placement
  int point = -1;         // index among its body's points
  int force_point = -1;   // index among the phase's contact points (the dynamics' force outputs)
  int frame_output = -1;  // first kinematics output of the placement's contact frame
  int body = -1;          // scenario contact body
};

class RowFamily {
 public:
  virtual ~RowFamily() = default;

  // "torque", "friction", …: ConstraintInfo::family of its rows.
  virtual const char* name() const = 0;
  virtual RowScope scope() const = 0;
  // Adds the family's rows for one entity of a phase (configuration time; may throw).
  virtual void add_rows(PhaseRows& rows, const RowScopeSite& site) = 0;

  // Bounds on an interval (unscaled, without margin); default: the spec's.
  virtual void interval_bounds(const RowSpec& spec, const RowSite& site, double& lower,
                               double& upper) const {
    (void)spec;
    (void)site;
    (void)lower;
    (void)upper;
  }
  // Whether the truncation margin widens the row at this site instead of tightening it (a force
  // row where the contact's share is fixed at zero: docs/planner.md).
  virtual bool margin_widens(const RowSpec& spec, const RowSite& site) const {
    (void)spec;
    (void)site;
    return false;
  }

  // Rows g = Σ terms − target(z): whether the family has a target, and its value.
  virtual bool has_target() const { return false; }
  virtual double target(const RowSpec& spec, const ProblemLayout& layout, const double* z) const {
    (void)spec;
    (void)layout;
    (void)z;
    return 0.0;
  }
  // Variables a row depends on besides the interval sources' parameters (a target's, a
  // coefficient's), and their derivatives: adds ∂g/∂z[var] (unscaled) into d.
  virtual bool has_extra_variables() const { return false; }
  virtual void extra_variables(const RowSpec& spec, const ProblemLayout& layout,
                               std::vector<int>& vars) const {
    (void)spec;
    (void)layout;
    (void)vars;
  }
  virtual void add_extra_derivative(const RowSpec& spec, int var, const RowEvaluation& at,
                                    double& d) const {
    (void)spec;
    (void)var;
    (void)at;
    (void)d;
  }
  // Coefficients that depend on the variables: the row's term_count coefficients at z and their
  // derivatives with respect to up to three variables (extra_variables' order).
  virtual bool varying_coefficients() const { return false; }
  virtual void coefficients(const RowSpec& spec, const ProblemLayout& layout, const double* z,
                            double* coefficient, std::array<double, 3>* derivative) const {
    (void)spec;
    (void)layout;
    (void)z;
    (void)coefficient;
    (void)derivative;
  }
  // Whether the contact regularisation penalises the row's value (cost_terms.hpp).
  virtual bool regularised() const { return false; }
};

// One output of the collision source (collision_source.hpp): a scenario pair's distance, the least
// over its members (pairs of primitives). A member's shape a sits on a kinematic frame evaluated
// with its orientation (first kinematics output frame_a, the shape's pose in that frame), b on
// another one or, when frame_b < 0, fixed in the world (an obstacle; its pose is the world's).
struct CollisionMember {
  collision::Shape a, b;
  int frame_a = 0, frame_b = -1;
  Eigen::Matrix3d R_a = Eigen::Matrix3d::Identity(), R_b = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_a = Eigen::Vector3d::Zero(), p_b = Eigen::Vector3d::Zero();
};
struct CollisionOutput {
  std::vector<CollisionMember> members;
  double safety_distance = 0.0;  // the pair's (the row's largest bound), m
};

// A phase's rows and what the interval sources compute for them.
struct PhaseSetup {
  std::vector<ContactSurfacePoints> surfaces;  // dynamics: per active placement
  std::vector<KinematicFrame> frames;          // kinematics: the frames evaluated
  std::vector<CollisionOutput> collisions;     // collision: its outputs
  std::vector<RowSpec> rows;
  std::vector<Term> terms;
  std::vector<int> varying_rows;  // rows whose family has varying coefficients
  int torque_outputs = 0;
  int kinematic_outputs = 0;
  int regularised_rows = 0;         // rows whose family is regularised()
  std::vector<int> cost_residuals;  // per cost term: its residuals per interval
  int residuals = 0;                // their sum
};

// What a family sees while it adds a phase's rows: the scenario, the layout, the interval
// sources' outputs, and the phase being built.
class PhaseRows {
 public:
  PhaseRows(const Scenario& scenario, const ProblemLayout& layout, int phase, int rows_per_output,
            PhaseSetup& setup)
      : scenario_(scenario),
        layout_(layout),
        phase_(phase),
        rows_per_output_(rows_per_output),
        setup_(setup) {}

  const Scenario& scenario() const { return scenario_; }
  const ProblemLayout& layout() const { return layout_; }
  int phase() const { return phase_; }
  double weight_N() const { return scenario_.robot.model.total_mass() * 9.81; }

  // Dynamics outputs: the joint torques, then per contact point its force (x, y, z).
  int torque_output(int joint) const { return joint; }
  int force_output(int force_point, int axis) const {
    return setup_.torque_outputs + 3 * force_point + axis;
  }
  // Kinematics: a point frame's position (3 outputs) evaluated from now on; returns its first.
  int add_point_frame(int frame);
  // Kinematics: a frame's pose (position, then orientation row-major: 12 outputs), shared by the
  // rows that ask for the same frame; returns its first output.
  int add_pose_frame(int frame);
  // Collision: one more output (a pair's least distance over the interval); returns its index.
  int add_collision(CollisionOutput output);

  // Adds the row once per control point of an interval (taylor: 0..N; grid: once), with its
  // terms; spec.family is set to the family adding it. Returns the index of the first row added.
  int add(RowSpec spec, const std::vector<Term>& terms);
  // Adds the row once per interval (control point 0): for a source whose outputs are one number
  // per interval (the collision source fills every column of ρ with it).
  int add_once(RowSpec spec, const std::vector<Term>& terms);

  // Set by the problem while a family adds rows.
  void set_family(int index, bool varying) {
    family_ = index;
    varying_ = varying;
  }

 private:
  const Scenario& scenario_;
  const ProblemLayout& layout_;
  int phase_;
  int rows_per_output_;
  PhaseSetup& setup_;
  int family_ = 0;
  bool varying_ = false;
};

// The registered families, in the order their rows come in a phase (families.cpp).
std::vector<std::unique_ptr<RowFamily>> make_row_families();

// Builds phase k's rows with the families (the walk of RowScope; compiled once for every Taylor
// order). rows_per_output: the control points per interval (N + 1) or 1 (grid).
PhaseSetup build_phase(const Scenario& scenario, const ProblemLayout& layout,
                       std::vector<std::unique_ptr<RowFamily>>& families, int k,
                       int rows_per_output);

}  // namespace mcpc::planner::detail
