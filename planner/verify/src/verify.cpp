#include "mcpc/planner/verify.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "mcpc/model/robot.hpp"
#include "mcpc/planner/collision_check.hpp"
#include "mcpc/planner/sampler.hpp"

namespace mcpc::planner {
namespace {

constexpr double kRelativeTolerance = 1e-9;
constexpr double kStartTolerance = 1e-6;  // start_state (verify.hpp)

// `locked`: a locked joint's margin, kept apart from the moving joints'. A negative margin within
// the tolerance is round-off: it counts as 0.
void consider(FamilyReport& report, double margin, double bound, const MarginLocation& where,
              bool locked = false) {
  ++report.checks;
  if (margin < -kRelativeTolerance * std::max(1.0, std::abs(bound)))
    ++report.violations;
  else if (margin < 0.0)
    margin = 0.0;
  double& worst = locked ? report.locked_worst_margin : report.worst_margin;
  if (locked) ++report.locked_checks;
  if (margin < worst) {
    worst = margin;
    (locked ? report.locked_where : report.where) = where;
  }
}

// Height of the ground under a point (verify.hpp): horizontal planes, and the tops of the boxes
// whose footprint holds it and whose bottom is below it.
const char* const kAxes[] = {"x", "y", "z"};
const char* const kPoseComponents[] = {"x", "y", "z", "roll", "pitch", "yaw"};

std::string number(double value, const char* format = "%.6g") {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

}  // namespace

const char* family_name(ConstraintFamily family) {
  switch (family) {
    case ConstraintFamily::joint_position:
      return "joint_position";
    case ConstraintFamily::joint_velocity:
      return "joint_velocity";
    case ConstraintFamily::torque:
      return "torque";
    case ConstraintFamily::normal_force:
      return "normal_force";
    case ConstraintFamily::friction:
      return "friction";
    case ConstraintFamily::contact_position:
      return "contact_position";
    case ConstraintFamily::contact_orientation:
      return "contact_orientation";
    case ConstraintFamily::swing_clearance:
      return "swing_clearance";
    case ConstraintFamily::placement_target:
      return "placement_target";
    case ConstraintFamily::self_collision:
      return "self_collision";
    case ConstraintFamily::environment_collision:
      return "environment_collision";
    case ConstraintFamily::start_state:
      return "start_state";
    case ConstraintFamily::swing_height:
      return "swing_height";
  }
  return "?";
}

const char* family_unit(ConstraintFamily family) {
  switch (family) {
    case ConstraintFamily::joint_position:
      return "rad";
    case ConstraintFamily::joint_velocity:
      return "rad/s";
    case ConstraintFamily::torque:
      return "N·m";
    case ConstraintFamily::normal_force:
    case ConstraintFamily::friction:
      return "N";
    case ConstraintFamily::contact_position:
    case ConstraintFamily::swing_clearance:
    case ConstraintFamily::self_collision:
    case ConstraintFamily::environment_collision:
    case ConstraintFamily::swing_height:
      return "m";
    case ConstraintFamily::contact_orientation:
      return "rad";
    case ConstraintFamily::placement_target:
      return "m or rad";
    case ConstraintFamily::start_state:
      return "m, rad /s^d";
  }
  return "?";
}

VerificationReport verify_plan(const Plan& plan, const Scenario& scenario, double rate_hz) {
  const std::vector<double> times = sample_times(plan.duration(), rate_hz);
  PlanSampler sampler(plan, scenario);
  const model::Model& model = scenario.robot.model;
  const int n = model.joint_count();

  VerificationReport report;
  report.rate_hz = rate_hz;
  report.families.resize(kConstraintFamilies);
  for (int f = 0; f < kConstraintFamilies; ++f)
    report.families[static_cast<std::size_t>(f)].family = static_cast<ConstraintFamily>(f);
  auto& position = report.families[static_cast<std::size_t>(ConstraintFamily::joint_position)];
  auto& velocity = report.families[static_cast<std::size_t>(ConstraintFamily::joint_velocity)];
  auto& torque = report.families[static_cast<std::size_t>(ConstraintFamily::torque)];
  auto& normal = report.families[static_cast<std::size_t>(ConstraintFamily::normal_force)];
  auto& friction = report.families[static_cast<std::size_t>(ConstraintFamily::friction)];
  auto& contact_p = report.families[static_cast<std::size_t>(ConstraintFamily::contact_position)];
  auto& contact_r =
      report.families[static_cast<std::size_t>(ConstraintFamily::contact_orientation)];
  auto& swing = report.families[static_cast<std::size_t>(ConstraintFamily::swing_clearance)];
  auto& swing_top = report.families[static_cast<std::size_t>(ConstraintFamily::swing_height)];
  auto& target = report.families[static_cast<std::size_t>(ConstraintFamily::placement_target)];

  // Imposed placement components: once, not per sample.
  // Free components within their bounds (Placement::free_lower, free_upper), where bounded.
  for (std::size_t p = 0; p < scenario.placements.size(); ++p)
    for (int c = 0; c < 6; ++c) {
      const Placement& placement = scenario.placements[p];
      if (placement.kappa[static_cast<std::size_t>(c)]) continue;
      const double lo = placement.free_lower(c), hi = placement.free_upper(c);
      if (!std::isfinite(lo) && !std::isfinite(hi)) continue;
      MarginLocation where;
      where.placement = static_cast<int>(p);
      where.component = c;
      where.t_s = std::numeric_limits<double>::quiet_NaN();
      const double value = plan.placements[p](c);
      const double margin = std::min(std::isfinite(lo) ? value - lo : HUGE_VAL,
                                     std::isfinite(hi) ? hi - value : HUGE_VAL);
      consider(target, margin, std::isfinite(hi) && hi - value <= value - lo ? hi : lo, where);
    }
  for (std::size_t p = 0; p < scenario.placements.size(); ++p)
    for (int c = 0; c < 6; ++c) {
      if (!scenario.placements[p].kappa[static_cast<std::size_t>(c)]) continue;
      MarginLocation where;
      where.placement = static_cast<int>(p);
      where.component = c;
      where.t_s = std::numeric_limits<double>::quiet_NaN();
      const double wanted = scenario.placements[p].target(c);
      consider(target, 0.0 - std::abs(plan.placements[p](c) - wanted), wanted,
               where);  // +0, not −0
    }
  // The start: a window's own state, a whole plan's rest.
  {
    auto& start = report.families[static_cast<std::size_t>(ConstraintFamily::start_state)];
    const PlanSample& s0 = sampler.sample(0.0);
    const PlanWindow& w = plan.window;
    for (int d = 0; d < 3; ++d) {
      if (d == 0 && !w.active) continue;
      const Eigen::VectorXd& value = d == 0 ? s0.x : d == 1 ? s0.dx : s0.ddx;
      for (Eigen::Index c = 0; c < value.size(); ++c) {
        const double wanted = !w.active ? 0.0 : d == 0 ? w.x(c) : d == 1 ? w.dx(c) : w.ddx(c);
        MarginLocation where;
        where.t_s = 0.0;
        where.phase = 0;
        where.component = d;
        where.coordinate = static_cast<int>(c);
        const double tolerance = kStartTolerance * std::max(1.0, std::abs(wanted));
        consider(start, tolerance - std::abs(value(c) - wanted), 1.0, where);
      }
    }
  }
  // Per phase and contact body: in contact in the phase before (it lifts off at this phase's
  // start) and in the phase after (it lands at its end), which relaxes the clearance there.
  std::vector<std::vector<std::array<bool, 2>>> lifts_lands(scenario.phases.size());
  for (std::size_t k = 0; k < scenario.phases.size(); ++k)
    for (std::size_t c = 0; c < scenario.contacts.size(); ++c) {
      const int phase = static_cast<int>(k), body = static_cast<int>(c);
      lifts_lands[k].push_back({scenario.placement_before(body, phase) >= 0,
                                scenario.placement_after(body, phase) >= 0});
    }
  // Per phase and contact body: the top of the surfaces it leaves and lands on, at the plan's
  // poses of those placements (−∞: neither; no ceiling), and per point its height at t = 0.
  const auto surface_under = [&](int placement) {
    const auto& pose = plan.placements[static_cast<std::size_t>(placement)];
    return scenario.ground_height(Eigen::Vector3d(pose(0), pose(1), pose(2) + 1e-3));
  };
  constexpr double kNoSurface = -std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> swing_top_of(scenario.phases.size());
  for (std::size_t k = 0; k < scenario.phases.size(); ++k)
    for (std::size_t c = 0; c < scenario.contacts.size(); ++c) {
      const int left = scenario.placement_before(static_cast<int>(c), static_cast<int>(k));
      const int lands = scenario.placement_after(static_cast<int>(c), static_cast<int>(k));
      swing_top_of[k].push_back(std::max(left >= 0 ? surface_under(left) : kNoSurface,
                                         lands >= 0 ? surface_under(lands) : kNoSurface));
    }
  std::vector<std::vector<double>> start_height(scenario.contacts.size());
  {
    const PlanSample& s0 = sampler.sample(0.0);
    for (std::size_t c = 0; c < scenario.contacts.size(); ++c)
      for (const Eigen::Vector3d& p : s0.contacts[c].p_world) start_height[c].push_back(p.z());
  }
  auto& self_collision =
      report.families[static_cast<std::size_t>(ConstraintFamily::self_collision)];
  auto& environment_collision =
      report.families[static_cast<std::size_t>(ConstraintFamily::environment_collision)];
  std::optional<FclCollisionCheck> collisions;
  if (!scenario.collision_pairs.empty()) collisions.emplace(scenario);
  std::vector<double> distances, bounds(scenario.collision_pairs.size());
  std::vector<bool> checked(scenario.collision_pairs.size());
  // Target frames of the placements (solved poses).
  std::vector<Eigen::Matrix3d> target_R;
  for (const auto& pose : plan.placements)
    target_R.push_back(model::rpy_to_matrix(pose(3), pose(4), pose(5)));

  for (const double t : times) {
    const PlanSample& s = sampler.sample(t);
    ++report.samples;
    MarginLocation where;
    where.t_s = s.t_s;
    where.phase = s.phase;
    for (int j = 0; j < n; ++j) {
      const model::JointLimits& limits = model.limits[static_cast<std::size_t>(j)];
      where.joint = j;
      const bool locked = scenario.locked[static_cast<std::size_t>(j)];
      const double q = s.x(6 + j), v = s.dx(6 + j);
      if (std::isfinite(limits.position_min)) {
        where.component = 0;
        consider(position, q - limits.position_min, limits.position_min, where, locked);
      }
      if (std::isfinite(limits.position_max)) {
        where.component = 1;
        consider(position, limits.position_max - q, limits.position_max, where, locked);
      }
      where.component = -1;
      if (std::isfinite(limits.velocity_max))
        consider(velocity, limits.velocity_max - std::abs(v), limits.velocity_max, where, locked);
      if (s.forces_ok && std::isfinite(limits.effort_max))
        consider(torque, limits.effort_max - std::abs(s.tau(j)), limits.effort_max, where, locked);
    }
    where.joint = -1;
    if (!s.forces_ok) {
      if (report.singular_samples++ == 0) report.first_singular_t_s = s.t_s;
    }

    const double phase_s = plan.phases[static_cast<std::size_t>(s.phase)].duration_s;
    const bool first_interval = s.phase_time_s <= phase_s / kIntervalsPerPhase;
    const bool last_interval =
        s.phase_time_s >= phase_s * (kIntervalsPerPhase - 1) / kIntervalsPerPhase;
    for (std::size_t c = 0; c < scenario.contacts.size(); ++c) {
      const ContactBody& body = scenario.contacts[c];
      const ContactSample& contact = s.contacts[c];
      where.contact = static_cast<int>(c);
      where.placement = contact.placement;
      if (!contact.active) {
        const auto& [lifts, lands] = lifts_lands[static_cast<std::size_t>(s.phase)][c];
        const bool relaxed = (first_interval && lifts) || (last_interval && lands);
        const double clearance = relaxed ? 0.0 : scenario.swing_clearance_m;
        for (std::size_t k = 0; k < body.points.size(); ++k) {
          where.point = static_cast<int>(k);
          where.component = 2;
          const Eigen::Vector3d& p = contact.p_world[k];
          const double ground = scenario.ground_height(p);
          consider(swing, p.z() - ground - clearance, ground + clearance, where);
          double top = swing_top_of[static_cast<std::size_t>(s.phase)][c];
          if (s.phase == 0) top = std::max(top, start_height[c][k]);  // as the NLP's ceiling
          if (top > kNoSurface)
            consider(swing_top, top + scenario.max_swing_height_m - p.z(),
                     top + scenario.max_swing_height_m, where);
        }
        where.point = -1;
        continue;
      }
      if (s.forces_ok) {
        for (std::size_t k = 0; k < body.points.size(); ++k) {
          where.point = static_cast<int>(k);
          const Eigen::Vector3d& f = contact.f_local[k];
          where.component = 0;
          consider(normal, f.z() - body.min_normal_force_N, body.min_normal_force_N, where);
          if (std::isfinite(body.max_normal_force_N)) {
            where.component = 1;
            consider(normal, body.max_normal_force_N - f.z(), body.max_normal_force_N, where);
          }
          where.component = -1;
          const double cone = contact.friction * f.z();
          consider(friction, cone - std::hypot(f.x(), f.y()), cone, where);
        }
        where.point = -1;
      }
      const auto p = static_cast<std::size_t>(contact.placement);
      const Eigen::Matrix<double, 6, 1>& pose = plan.placements[p];
      const Eigen::Matrix3d E = target_R[p].transpose() * contact.frame_R_world;
      const Eigen::Vector3d e(0.5 * (E(2, 1) - E(1, 2)), 0.5 * (E(0, 2) - E(2, 0)),
                              0.5 * (E(1, 0) - E(0, 1)));
      for (int k = 0; k < 3; ++k) {
        where.component = k;
        consider(contact_p,
                 scenario.position_tolerance_m - std::abs(contact.frame_p_world(k) - pose(k)),
                 scenario.position_tolerance_m, where);
        consider(contact_r, scenario.orientation_tolerance_rad - std::abs(e(k)),
                 scenario.orientation_tolerance_rad, where);
      }
      where.component = -1;
    }
    where.contact = where.placement = -1;
    if (collisions) {
      const double tau = phase_s > 0.0 ? s.phase_time_s / phase_s : 0.0;
      for (std::size_t i = 0; i < bounds.size(); ++i) {
        bounds[i] = collision_bound(scenario.collision_pairs[i], s.phase, tau, kIntervalsPerPhase);
        checked[i] = !std::isnan(bounds[i]);  // not while touching
      }
      collisions->distances(sampler.data().oRi, sampler.data().oPi, distances, &checked);
      for (std::size_t i = 0; i < distances.size(); ++i) {
        const CollisionPair& pair = scenario.collision_pairs[i];
        const double bound = bounds[i];
        if (!checked[i]) continue;
        where.pair = static_cast<int>(i);
        consider(pair.self() ? self_collision : environment_collision, distances[i] - bound, bound,
                 where);
      }
      where.pair = -1;
    }
  }
  report.passed = report.singular_samples == 0;
  for (const auto& family : report.families)
    if (family.violated()) report.passed = false;
  return report;
}

std::string describe(const MarginLocation& where, ConstraintFamily family,
                     const Scenario& scenario) {
  std::string text;
  const auto add = [&](const std::string& part) { text += (text.empty() ? "" : ", ") + part; };
  if (std::isfinite(where.t_s)) add("t=" + number(where.t_s, "%.4f") + " s");
  if (where.phase >= 0) add("phase " + std::to_string(where.phase));
  if (where.joint >= 0) {
    add("joint " + scenario.robot.model.joint_names()[static_cast<std::size_t>(where.joint)]);
    if (family == ConstraintFamily::joint_position && where.component >= 0)
      add(where.component == 0 ? "lower limit" : "upper limit");
  }
  if (family == ConstraintFamily::start_state && where.coordinate >= 0) {
    add(coordinate_names(scenario.robot.model)[static_cast<std::size_t>(where.coordinate)]);
    const char* const orders[] = {"position", "velocity", "acceleration"};
    if (where.component >= 0 && where.component < 3) add(orders[where.component]);
    return text;
  }
  if (family == ConstraintFamily::placement_target && where.placement >= 0) {
    const Placement& placement = scenario.placements[static_cast<std::size_t>(where.placement)];
    add("placement " + (placement.name.empty() ? std::to_string(where.placement) : placement.name));
    if (where.component >= 0) add(kPoseComponents[where.component]);
    return text;
  }
  if (where.pair >= 0) {
    const CollisionPair& pair = scenario.collision_pairs[static_cast<std::size_t>(where.pair)];
    add("pair " + pair.link + " - " + pair.other);
  }
  if (where.contact >= 0) {
    add("contact " + scenario.contacts[static_cast<std::size_t>(where.contact)].name);
    if (where.point >= 0) add("point " + std::to_string(where.point));
    if (family == ConstraintFamily::normal_force && where.component >= 0)
      add(where.component == 0 ? "minimum" : "maximum");
    else if ((family == ConstraintFamily::contact_position ||
              family == ConstraintFamily::contact_orientation) &&
             where.component >= 0)
      add(kAxes[where.component]);
  }
  return text;
}

std::string format_report(const VerificationReport& report, const Scenario& scenario) {
  std::ostringstream out;
  out << "verified " << report.samples << " samples at " << number(report.rate_hz) << " Hz\n";
  char line[512];
  std::snprintf(line, sizeof line, "%-20s %14s %-8s %10s  %s\n", "family", "worst margin", "unit",
                "violations", "where");
  out << line;
  for (const auto& family : report.families) {
    const bool checked = family.checks > family.locked_checks;
    std::snprintf(
        line, sizeof line, "%-20s %14s %-8s %10ld  %s\n", family_name(family.family),
        checked ? number(family.worst_margin, "%.6g").c_str() : "-", family_unit(family.family),
        family.violations,
        checked ? describe(family.where, family.family, scenario).c_str() : "(nothing to check)");
    out << line;
    if (family.locked_checks > 0) {
      std::snprintf(line, sizeof line, "  %-18s %14s %-8s %10s  %s\n", "locked joints",
                    number(family.locked_worst_margin, "%.6g").c_str(), family_unit(family.family),
                    "", describe(family.locked_where, family.family, scenario).c_str());
      out << line;
    }
  }
  if (report.singular_samples > 0)
    out << "singular contact distribution at " << report.singular_samples
        << " samples (first at t=" << number(report.first_singular_t_s, "%.4f") << " s)\n";
  out << (report.passed ? "PASS" : "FAIL") << "\n";
  return out.str();
}

nlohmann::json report_json(const VerificationReport& report, const Scenario& scenario) {
  using nlohmann::json;
  json families = json::array();
  for (const auto& family : report.families) {
    const bool checked = family.checks > 0;
    const MarginLocation& w = family.where;
    json where = nullptr;
    if (checked)
      where = {{"text", describe(w, family.family, scenario)},
               {"t_s", std::isfinite(w.t_s) ? json(w.t_s) : json(nullptr)},
               {"phase", w.phase},
               {"joint",
                w.joint >= 0
                    ? json(scenario.robot.model.joint_names()[static_cast<std::size_t>(w.joint)])
                    : json(nullptr)},
               {"contact", w.contact >= 0
                               ? json(scenario.contacts[static_cast<std::size_t>(w.contact)].name)
                               : json(nullptr)},
               {"point", w.point},
               {"placement", w.placement},
               {"component", w.component},
               {"pair",
                w.pair >= 0
                    ? json(scenario.collision_pairs[static_cast<std::size_t>(w.pair)].link + " - " +
                           scenario.collision_pairs[static_cast<std::size_t>(w.pair)].other)
                    : json(nullptr)}};
    json entry = {
        {"name", family_name(family.family)},
        {"unit", family_unit(family.family)},
        {"worst_margin", checked && family.checks > family.locked_checks ? json(family.worst_margin)
                                                                         : json(nullptr)},
        {"violations", family.violations},
        {"checks", family.checks},
        {"where", family.checks > family.locked_checks ? where : json(nullptr)}};
    if (family.locked_checks > 0)
      entry["locked_joints"] = {{"worst_margin", family.locked_worst_margin},
                                {"checks", family.locked_checks},
                                {"where", describe(family.locked_where, family.family, scenario)}};
    families.push_back(entry);
  }
  return {{"passed", report.passed},
          {"rate_hz", report.rate_hz},
          {"samples", report.samples},
          {"singular_samples", report.singular_samples},
          {"families", families}};
}

VerificationSummary summarize(const VerificationReport& report, const Scenario& scenario) {
  VerificationSummary summary;
  summary.verified = true;
  summary.passed = report.passed;
  summary.rate_hz = report.rate_hz;
  summary.samples = report.samples;
  for (const auto& family : report.families) {
    VerificationSummary::Family f;
    f.name = family_name(family.family);
    f.unit = family_unit(family.family);
    f.worst_margin = family.worst_margin;
    f.where =
        family.checks > family.locked_checks ? describe(family.where, family.family, scenario) : "";
    f.violations = family.violations;
    summary.families.push_back(f);
  }
  return summary;
}

void write_verification_report(const VerificationReport& report, const Scenario& scenario,
                               const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  out << report_json(report, scenario).dump(2) << "\n";
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace mcpc::planner
