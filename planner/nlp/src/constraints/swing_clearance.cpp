// The swing-clearance family: per point of a contact body not active in the phase, its height
// above the surface it leaves or lands on is at least the clearance and at most max_swing_height
// above the higher of the two (the swing's ceiling), scaled by max(clearance, ε).
//
// The surfaces: the ground under the placements of the phases before and after (the floor, a
// platform, a table top), the floor when it has none there. Between two surfaces, half the phase
// above each. A body that comes from the air (the initial posture) onto a surface keeps its
// clearance above that surface from the second interval on, or from the first when it starts
// that high (with kStartAllowance to spare for the truncation margin); one that leaves a surface
// for the air (the final rest) keeps it above the surface left all phase. The surface it passes
// over on the way is the other one (a hand rising onto a table beside it went through the
// table's side when the first half counted the floor; docs/planner.md). The first (last) interval
// only keeps the points above the surface when the body leaves (lands) there.
#include <algorithm>
#include <string>
#include <vector>

#include "constraint_family.hpp"
#include "families.hpp"
#include "mcpc/model/algorithms.hpp"
#include "mcpc/planner/base_coordinates.hpp"
#include "mcpc/planner/bspline.hpp"

namespace mcpc::planner::detail {
namespace {

// A body that starts in the air this far above its clearance over the surface it lands on keeps
// that clearance from phase 0's first interval, m.
constexpr double kStartAllowance = 0.005;

class SwingClearanceRows final : public RowFamily {
 public:
  const char* name() const override { return "swing clearance"; }
  RowScope scope() const override { return RowScope::free_body; }

  void add_rows(PhaseRows& rows, const RowScopeSite& site) override {
    const Scenario& s = rows.scenario();
    const model::Model& model = s.robot.model;
    const int k = rows.phase();
    const int b = site.body;
    const ContactBody& body = s.contacts[static_cast<std::size_t>(b)];
    double ground_before = s.ground_height(Eigen::Vector3d(0.0, 0.0, -1e9));
    double ground_after = ground_before;
    const int left = s.placement_before(b, k);
    const int lands = s.placement_after(b, k);
    const bool before = left >= 0, after = lands >= 0;
    const auto ground_under = [&](int p) {
      return s.ground_height(s.placements[static_cast<std::size_t>(p)].target.head<3>() +
                             Eigen::Vector3d(0, 0, 1e-3));
    };
    if (before) ground_before = ground_under(left);
    if (after) ground_after = ground_under(lands);
    // Phase 0 starts from the initial posture (or a window's state): the height of each point.
    std::vector<double> start_height(body.points.size(), -1e9);
    if (k == 0) {
      model::Data data(model);
      const Eigen::VectorXd& x0 = rows.layout().initial_coordinates();
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(kBaseCoordinates);
      model::forward_kinematics<double>(
          model, data,
          base_state_from_coordinates<double>(Eigen::VectorXd(x0.head<kBaseCoordinates>()), zero,
                                              zero),
          x0.tail(model.joint_count()));
      for (std::size_t q = 0; q < body.points.size(); ++q) {
        Eigen::Matrix3d R;
        Eigen::Vector3d p;
        model::frame_pose(model, data, body.points[q], R, p);
        start_height[q] = p.z();
      }
    }
    for (std::size_t q = 0; q < body.points.size(); ++q) {
      const int output = rows.add_point_frame(body.points[q]);
      RowSpec spec;
      spec.lower = ground_before + s.swing_clearance_m;
      // A body that neither leaves nor lands on a surface around a later phase (a hand that stays
      // in the air) has no ceiling; in phase 0 the ceiling is also above its start height.
      double ceiling = std::max(before ? ground_before : -1e9, after ? ground_after : -1e9);
      if (k == 0) ceiling = std::max(ceiling, start_height[q]);
      spec.upper = ceiling > -1e8 ? ceiling + s.max_swing_height_m : 2e19;
      spec.scale = 1.0 / std::max(s.swing_clearance_m, s.position_tolerance_m);
      spec.range = std::max(s.swing_clearance_m, s.position_tolerance_m);
      spec.what = body.name + " point " + std::to_string(q);
      Record r;
      r.relax_first = before;
      r.relax_last = after;
      r.ground_before = ground_before;
      r.ground_after = ground_after;
      r.clearance = s.swing_clearance_m;
      const bool starts_clear =
          start_height[q] >= ground_after + s.swing_clearance_m + kStartAllowance;
      r.first_after = before == after ? (kIntervalsPerPhase + 1) / 2
                      : after         ? (starts_clear ? 0 : 1)
                                      : kIntervalsPerPhase;
      spec.record = static_cast<int>(records_.size());
      records_.push_back(r);
      rows.add(spec, {{IntervalSource::kinematics, output + 2, 1.0}});
    }
  }

  void interval_bounds(const RowSpec& spec, const RowSite& site, double& lower,
                       double& upper) const override {
    (void)upper;
    const Record& r = records_[static_cast<std::size_t>(spec.record)];
    const double ground = site.interval >= r.first_after ? r.ground_after : r.ground_before;
    lower = ground + r.clearance;
    if ((r.relax_first && site.interval == 0) ||
        (r.relax_last && site.interval == kIntervalsPerPhase - 1))
      lower = ground;
  }

 private:
  // Intervals before first_after keep the clearance above the surface left (ground_before), the
  // others above the one landed on (ground_after).
  struct Record {
    bool relax_first = false, relax_last = false;
    double ground_before = 0.0, ground_after = 0.0;
    double clearance = 0.0;
    int first_after = 0;
  };
  std::vector<Record> records_;
};

}  // namespace

std::unique_ptr<RowFamily> make_swing_clearance_rows() {
  return std::make_unique<SwingClearanceRows>();
}

}  // namespace mcpc::planner::detail
