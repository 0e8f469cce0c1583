// The state, torques and contact forces of a plan at any time, with the plain double model only
// (`mcpc sample`, the verifier). It shares no code with the optimiser's interval evaluation:
//   1. x, ẋ, ẍ of every coordinate from the plan's B-spline phases (SplineTrajectory::evaluate);
//   2. the base pose and motion from its 6 coordinates (base_state_from_coordinates);
//   3. model::rnea without contact forces: the base wrench the contacts must supply;
//   4. model::distribute_contact_forces over the contact points of the phase's active placements,
//      each with its placement's share σ interpolated linearly over the phase (share_start at its
//      start, share_end at its end), reference the base origin, α = 1000 (the planner's);
//   5. model::rnea again with those forces applied as external point forces: the joint torques.
// At a phase boundary t = start of phase k + 1 the sample is phase k + 1's (the trajectory is C²
// there; the shares of a contact made or broken there are 0 on both sides).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/data.hpp"
#include "mcpc/planner/bspline.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {

// One contact body of the scenario (Scenario::contacts order) at one instant.
struct ContactSample {
  bool active = false;
  int placement = -1;     // the active placement (Scenario::placements index), −1 when inactive
  double share = 0.0;     // its σ at this instant
  double friction = 0.0;  // its μ
  // The contact body's frame (ContactBody::frame) in the world.
  Eigen::Matrix3d frame_R_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d frame_p_world = Eigen::Vector3d::Zero();
  // Per contact point (ContactBody::points order): world position, its frame's orientation
  // (columns: tangent x, tangent y, normal +z), the force of the environment on the robot in that
  // frame and in the world (zero when inactive).
  std::vector<Eigen::Vector3d> p_world;
  std::vector<Eigen::Matrix3d> R_world;
  std::vector<Eigen::Vector3d> f_local;
  std::vector<Eigen::Vector3d> f_world;
};

struct PlanSample {
  double t_s = 0.0;
  int phase = 0;
  double phase_time_s = 0.0;   // time since the phase's start
  Eigen::VectorXd x, dx, ddx;  // every coordinate (6 base, then the joints) and its derivatives
  model::BaseState base;       // pose, v, a of the origin, ω, ω̇ (world)
  Eigen::Vector4d base_quaternion_wxyz = Eigen::Vector4d(1.0, 0.0, 0.0, 0.0);  // w ≥ 0
  Eigen::VectorXd tau;    // joint torques (model order)
  bool forces_ok = true;  // false: the distribution was singular (forces and torques unset)
  std::vector<ContactSample> contacts;

  // Joint positions, velocities, accelerations (model order).
  auto q() const { return x.tail(x.size() - 6); }
  auto v() const { return dx.tail(dx.size() - 6); }
  auto a() const { return ddx.tail(ddx.size() - 6); }
};

class PlanSampler {
 public:
  // Checks the plan against the scenario (check_plan; throws std::runtime_error) and allocates
  // everything a sample needs. Both must outlive the sampler.
  PlanSampler(const Plan& plan, const Scenario& scenario);

  double duration() const { return trajectory_.total_duration(); }
  const SplineTrajectory& trajectory() const { return trajectory_; }
  const Scenario& scenario() const { return *scenario_; }

  // The sample at time t (clamped to [0, duration()]); allocation-free. The reference stays valid
  // until the next call.
  const PlanSample& sample(double t_s);
  // The model's workspace after the last sample: the bodies' world poses (oRi, oPi) at it.
  const model::Data& data() const { return data_; }

 private:
  struct PhaseContacts {
    std::vector<model::ContactPoint> points;  // every point of the active placements
    std::vector<Eigen::Vector3d> forces_local;
    std::vector<model::PointForce> external;
    std::vector<int> point_contact;  // per point: Scenario::contacts index
    std::vector<int> point_index;    // per point: index in that contact's points
    std::vector<int> point_slot;     // per point: index in the phase's placements (its share)
  };

  const Plan* plan_;
  const Scenario* scenario_;
  SplineTrajectory trajectory_;
  model::Data data_;
  std::vector<PhaseContacts> phases_;
  PlanSample sample_;
};

// Sample times at `rate_hz` over [0, T]: k / rate for k = 0, 1, … while ≤ T, plus T itself when the
// last one falls short of it by more than 1e-9 s.
std::vector<double> sample_times(double duration_s, double rate_hz);

// The CSV columns of `mcpc sample` (README, docs/plans.md): t_s, phase, base pose, velocity and
// acceleration, per joint q_ v_ a_ tau_, per contact body c: active_c, then per point k (0-based)
// p_c_k_x/y/z and f_c_k_x/y/z.
std::vector<std::string> sample_csv_columns(const Scenario& scenario);

// Writes the header and one row per sample_times(plan.duration(), rate_hz); numbers in their
// shortest form that reads back exactly. Throws std::invalid_argument on a bad rate and
// std::runtime_error when the contact distribution is singular at some sample.
void write_samples_csv(std::ostream& out, const Plan& plan, const Scenario& scenario,
                       double rate_hz);
// The same into a file (e.g. DIR/plan.csv at 200 Hz); throws std::runtime_error naming it.
void write_samples_csv(const std::string& path, const Plan& plan, const Scenario& scenario,
                       double rate_hz);

}  // namespace mcpc::planner
