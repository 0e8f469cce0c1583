// Shared fixtures of the planner tests and the Taylor benchmark: the HRP-2 robot with both feet in
// contact, and random but realistic intervals (cubic B-spline segments around half-sitting).
#pragma once

#include <cmath>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Core>

#include "mcpc/model/robot.hpp"
#include "mcpc/model/spatial.hpp"
#include "mcpc/planner/bspline.hpp"
#include "mcpc/planner/interval_dynamics.hpp"
#include "mcpc/taylor/taylor.hpp"

namespace mcpc::planner::test {

struct Hrp2Fixture {
  model::Robot robot;
  std::vector<ContactSurfacePoints> feet;  // right_foot, left_foot
  Eigen::VectorXd half_sitting;            // 6 base coordinates + joints
};

inline Hrp2Fixture load_hrp2(const std::string& config_dir) {
  Hrp2Fixture f;
  f.robot = model::load_robot(config_dir + "/robots/hrp2/hrp2.yaml");
  for (const char* name : {"right_foot", "left_foot"}) {
    ContactSurfacePoints surface;
    surface.frames = f.robot.contact(name).points;
    f.feet.push_back(surface);
  }
  const int n = f.robot.model.joint_count();
  f.half_sitting = Eigen::VectorXd::Zero(kBaseCoordinates + n);
  f.half_sitting.head<3>() = f.robot.half_sitting_base.p;
  f.half_sitting.segment<3>(3) = model::rpy_from_matrix(f.robot.half_sitting_base.R);
  f.half_sitting.tail(n) = f.robot.half_sitting;
  return f;
}

#ifdef MCPC_CONFIG_DIR
inline const Hrp2Fixture& hrp2() {
  static const Hrp2Fixture fixture = load_hrp2(MCPC_CONFIG_DIR);
  return fixture;
}
#endif

// One interval of a random motion: for every coordinate its 4 local control points (around
// half-sitting, spread `amplitude` rad or m·0.1 for the base position), the interval index in the
// phase and the phase duration; β of each foot linear over the phase.
struct RandomInterval {
  int interval = 0;
  double phase_s = 1.0;
  Eigen::MatrixXd local;                        // coordinates × 4
  std::vector<double> beta_start, beta_end;     // per surface
  std::vector<taylor::Taylor<double, 5>> beta;  // β(s) on this interval (linear)

  double h() const { return phase_s / kIntervalsPerPhase; }

  // Taylor polynomials (exact: cubic, quadratic, linear) of x, ẋ, ẍ in s.
  template <int N>
  std::tuple<model::VectorX<taylor::Taylor<double, N>>, model::VectorX<taylor::Taylor<double, N>>,
             model::VectorX<taylor::Taylor<double, N>>>
  taylor() const {
    using P = taylor::Taylor<double, N>;
    const int nc = static_cast<int>(local.rows());
    model::VectorX<P> x(nc), dx(nc), ddx(nc);
    for (int c = 0; c < nc; ++c) {
      const SegmentPolynomials seg = segment(interval, local.row(c).transpose(), h());
      for (int m = 0; m < 4; ++m) {
        if (m > N) break;
        x(c)[m] = seg.q(m);
        dx(c)[m] = seg.dq(m);
        ddx(c)[m] = seg.ddq(m);
      }
    }
    return {x, dx, ddx};
  }

  void sample(double s, Eigen::VectorXd& x, Eigen::VectorXd& dx, Eigen::VectorXd& ddx) const {
    const int nc = static_cast<int>(local.rows());
    for (int c = 0; c < nc; ++c) {
      const SegmentPolynomials seg = segment(interval, local.row(c).transpose(), h());
      auto horner = [s](const Cubic& p) { return p(0) + s * (p(1) + s * (p(2) + s * p(3))); };
      x(c) = horner(seg.q);
      dx(c) = horner(seg.dq);
      ddx(c) = horner(seg.ddq);
    }
  }

  void update_beta() {
    beta.clear();
    for (std::size_t i = 0; i < beta_start.size(); ++i) {
      // β(τ) = β_start + (β_end − β_start) τ/T, τ/T = (interval + s)/6.
      const double slope = (beta_end[i] - beta_start[i]) / kIntervalsPerPhase;
      beta.push_back(taylor::Taylor<double, 5>::variable(beta_start[i] + slope * interval, slope));
    }
  }
};

inline bool is_leg(const Hrp2Fixture& f, int joint) {
  const std::string& name = f.robot.model.bodies[static_cast<std::size_t>(joint + 1)].joint_name;
  return name.rfind("RLEG", 0) == 0 || name.rfind("LLEG", 0) == 0;
}

// `amplitude`: spread of the joint control points (rad); the base moves a tenth of it in metres
// and a third of it in radians. `phase_s`: the phase duration.
// `random_walk`: consecutive control points differ by at most `amplitude` (a smooth motion)
// instead of each being drawn independently around half-sitting. `upper_body_only`: the base and
// the legs stay in half-sitting, so the feet do not move and the contacts hold exactly (a
// contact-consistent motion, as the planner's equality constraints make it).
inline RandomInterval random_interval(const Hrp2Fixture& f, std::uint64_t seed, double phase_s,
                                      double amplitude = 0.15, bool random_walk = false,
                                      bool upper_body_only = false) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RandomInterval r;
  r.interval = static_cast<int>(seed % kIntervalsPerPhase);
  r.phase_s = phase_s;
  const int nc = static_cast<int>(f.half_sitting.size());
  r.local.resize(nc, 4);
  for (int c = 0; c < nc; ++c)
    for (int k = 0; k < 4; ++k) {
      const double spread = c < 3 ? 0.1 * amplitude : c < 6 ? amplitude / 3 : amplitude;
      const double origin = random_walk && k > 0 ? r.local(c, k - 1) : f.half_sitting(c);
      const double step = spread * u(rng);
      const bool fixed =
          upper_body_only && (c < kBaseCoordinates || is_leg(f, c - kBaseCoordinates));
      r.local(c, k) = fixed ? f.half_sitting(c) : origin + step;
    }
  std::uniform_real_distribution<double> b(0.5, 2.0);
  for (std::size_t i = 0; i < f.feet.size(); ++i) {
    r.beta_start.push_back(b(rng));
    r.beta_end.push_back(b(rng));
  }
  r.update_beta();
  return r;
}

}  // namespace mcpc::planner::test
