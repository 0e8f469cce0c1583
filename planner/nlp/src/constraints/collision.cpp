// The collision family (issue 27, docs/collisions.md): per scenario collision pair not touching in
// the phase and per pair of its primitives (member), one row per sample instant s_m = m / N of
// every interval, "the member's signed distance at s_m ≥ bound" (the margin covers the distance
// between the samples: collision_source.hpp), bound = the safety distance, or 0 in the interval
// before a contact of the pair is made and in the one after it is broken (collision_bound). Its
// term is the collision source's output for the member, which takes the primitives' poses from
// the kinematics' frame polynomials: the frame of each robot link is added to the phase's
// kinematic frames with its orientation. Scaled by 1 / max(safety distance, 1 cm).
#include <algorithm>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "collision_source.hpp"
#include "constraint_family.hpp"
#include "families.hpp"
#include "mcpc/collision/scenario_pairs.hpp"

namespace mcpc::planner::detail {
namespace {

// The natural range of a distance row, for the margin cap at the start (10 % of it), m.
constexpr double kDistanceRange = 0.1;

class CollisionRows final : public RowFamily {
 public:
  const char* name() const override { return "collision"; }
  RowScope scope() const override { return RowScope::phase; }

  void add_rows(PhaseRows& rows, const RowScopeSite& site) override {
    (void)site;
    const Scenario& s = rows.scenario();
    if (s.collision_pairs.empty()) return;
    if (!pairs_) pairs_ = std::make_unique<collision::ScenarioPairs>(s);
    const model::Model& model = s.robot.model;
    const int k = rows.phase();
    // A frame of each body (the first whose body it is): the shapes are placed relative to it.
    const auto body_frame = [&](int body) {
      for (std::size_t f = 0; f < model.frames.size(); ++f)
        if (model.frames[f].body == body) return static_cast<int>(f);
      throw std::invalid_argument("collision pair: body " + std::to_string(body) + " has no frame");
    };
    const auto on_frame = [&](const collision::BodyShape& shape, int& first, Eigen::Matrix3d& R,
                              Eigen::Vector3d& p) {
      const int frame = body_frame(shape.body);
      const model::Frame& f = model.frames[static_cast<std::size_t>(frame)];
      first = rows.add_pose_frame(frame);
      R = f.body_R_frame.transpose() * shape.body_R_shape;
      p = f.body_R_frame.transpose() * (shape.body_p_shape - f.body_p_frame);
    };
    for (std::size_t i = 0; i < s.collision_pairs.size(); ++i) {
      const CollisionPair& pair = s.collision_pairs[i];
      if (k < static_cast<int>(pair.touching.size()) && pair.touching[static_cast<std::size_t>(k)])
        continue;
      // One output, and one row per sample instant, per member (pair of primitives): a row
      // holding the least over the members would switch gradient where the attaining member
      // changes (the foot's two boxes), which IPOPT's linear model does not foresee.
      for (const auto& [a, b] : pairs_->members(i)) {
        CollisionMember member;
        const collision::BodyShape& sa = pairs_->shapes()[static_cast<std::size_t>(a)];
        member.a = sa.shape;
        on_frame(sa, member.frame_a, member.R_a, member.p_a);
        if (pair.self()) {
          const collision::BodyShape& sb = pairs_->shapes()[static_cast<std::size_t>(b)];
          member.b = sb.shape;
          on_frame(sb, member.frame_b, member.R_b, member.p_b);
        } else {
          const collision::ObstacleShape& ob = pairs_->obstacles()[static_cast<std::size_t>(b)];
          member.b = ob.shape;
          member.frame_b = -1;
          member.R_b = ob.placement.R;
          member.p_b = ob.placement.p;
        }
        CollisionOutput output;
        output.safety_distance = pair.safety_distance_m;
        output.members.push_back(member);
        const int out = rows.add_collision(std::move(output));
        RowSpec spec;
        spec.lower = pair.safety_distance_m;
        spec.upper = 2e19;
        spec.scale = 1.0 / std::max(pair.safety_distance_m, 0.01);
        spec.range = kDistanceRange;
        spec.what = pair.link + " - " + pair.other;
        spec.record = static_cast<int>(records_.size());
        records_.push_back({pair, s.position_tolerance_m});
        rows.add(spec, {{IntervalSource::collision, out, 1.0}});
      }
    }
  }

  void interval_bounds(const RowSpec& spec, const RowSite& site, double& lower,
                       double& upper) const override {
    (void)upper;
    const Record& r = records_[static_cast<std::size_t>(spec.record)];
    if (adjacent_to_contact(r, site)) lower = -r.tolerance;
  }

  // Next to a contact the least distance sits at the instant of contact, where the contact rows
  // hold the body within ±ε of the surface: the row allows −ε and the margin widens it.
  bool margin_widens(const RowSpec& spec, const RowSite& site) const override {
    return adjacent_to_contact(records_[static_cast<std::size_t>(spec.record)], site);
  }

 private:
  struct Record {
    CollisionPair pair;      // its touching phases and safety distance
    double tolerance = 0.0;  // the scenario's contact position tolerance ε, m
  };
  // The interval before a contact of the pair is made or after it is broken (collision_bound 0).
  static bool adjacent_to_contact(const Record& r, const RowSite& site) {
    const double tau = (site.interval + 0.5) / kIntervalsPerPhase;
    return collision_bound(r.pair, site.phase, tau, kIntervalsPerPhase) == 0.0 &&
           r.pair.safety_distance_m > 0.0;
  }
  std::unique_ptr<collision::ScenarioPairs> pairs_;
  std::vector<Record> records_;
};

}  // namespace

std::unique_ptr<RowFamily> make_collision_rows() {
  return std::make_unique<CollisionRows>();
}

}  // namespace mcpc::planner::detail
