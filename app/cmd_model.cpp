// `mcpc model inspect ROBOT [--verbose]` and `mcpc model id ROBOT [--fixed-base]`.
#include <CLI/CLI.hpp>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/model/urdf.hpp"

namespace mcpc::app {
namespace {

using model::Robot;

struct ModelOptions {
  std::string robot;
  bool fixed_base = false;  // id
  bool verbose = false;     // inspect: every name in the load warnings
  std::string inertia;      // --inertia-check; empty: the robot YAML's
};

// A robot from a URDF, or from a robot YAML (which names its URDF and the joint order).
Robot open_robot(const std::string& path, std::optional<bool> floating_base,
                 const ModelOptions& cli) {
  model::RobotLoadOptions options;
  options.floating_base = floating_base;
  if (!cli.inertia.empty())
    options.inertia = model::parse_inertia_check(cli.inertia, "--inertia-check");
  options.all_warnings = cli.verbose;
  const bool yaml = path.ends_with(".yaml") || path.ends_with(".yml");
  return yaml ? model::load_robot(path, options) : model::robot_from_urdf(path, options);
}

std::string number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

int inspect(const ModelOptions& options) {
  const Robot robot = open_robot(options.robot, std::nullopt, options);
  const model::Model& m = robot.model;
  for (const auto& warning : model::last_load_warnings())
    std::cerr << "warning: " << warning << "\n";
  std::cout << "robot:          " << m.name << " (" << m.source << ")\n"
            << "base:           " << (m.floating_base ? "floating (free-flyer root '" : "fixed ('")
            << m.bodies[0].link_name << "')\n"
            << "degrees of freedom: " << m.joint_count()
            << " actuated joints, nv = " << m.velocity_dimension() << "\n"
            << "bodies:         " << m.bodies.size()
            << " (fixed links merged), frames: " << m.frames.size()
            << ", collision shapes: " << m.shapes.size() << "\n";
  std::printf("total mass:     %.3f kg\n", m.total_mass());
  std::cout << "joints (the order used everywhere):\n";
  for (int j = 0; j < m.joint_count(); ++j) {
    const auto& body = m.bodies[j + 1];
    const auto& limits = m.limits[j];
    std::printf("  %2d  %-14s %-9s parent %-12s [%8.4f, %8.4f] v<=%.2f effort<=%.1f\n", j,
                body.joint_name.c_str(),
                body.joint_type == model::JointType::revolute ? "revolute" : "prismatic",
                m.bodies[body.parent].link_name.c_str(), limits.position_min, limits.position_max,
                limits.velocity_max, limits.effort_max);
  }
  if (!robot.contacts.empty()) {
    std::cout << "contacts:\n";
    for (const auto& contact : robot.contacts) {
      std::cout << "  " << contact.name << " on " << contact.link << ": " << contact.points.size()
                << (contact.type == model::ContactType::planar ? " points, planar" : " point")
                << ", mu " << contact.friction << "\n";
    }
  }
  if (robot.config_path.ends_with(".yaml")) {
    model::Data data(m);
    model::forward_kinematics(m, data, robot.half_sitting_base, robot.half_sitting);
    const Eigen::Vector3d com = model::center_of_mass(m, data);
    std::printf("centre of mass in half-sitting: %.4f %.4f %.4f m (base at %.4f %.4f %.4f)\n",
                com.x(), com.y(), com.z(), robot.half_sitting_base.p.x(),
                robot.half_sitting_base.p.y(), robot.half_sitting_base.p.z());
  } else {
    std::cout << "centre of mass in half-sitting: unknown (give the robot YAML for the posture)\n";
  }
  return 0;
}

// Numbers separated by commas and/or white space; false on anything else.
bool parse_line(const std::string& line, std::vector<double>& values, std::string& bad_token) {
  values.clear();
  std::string token;
  auto flush = [&]() {
    if (token.empty()) return true;
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(value)) {
      bad_token = token;
      return false;
    }
    values.push_back(value);
    token.clear();
    return true;
  };
  for (char c : line) {
    if (c == ',' || std::isspace(static_cast<unsigned char>(c))) {
      if (!flush()) return false;
    } else {
      token.push_back(c);
    }
  }
  return flush();
}

int inverse_dynamics(const ModelOptions& options) {
  const bool fixed_base = options.fixed_base;
  const Robot robot = open_robot(options.robot, !fixed_base, options);
  const model::Model& m = robot.model;
  const int n = m.joint_count();
  const int expected = fixed_base ? 3 * n : 3 + 4 + n + 3 + 3 + n + 3 + 3 + n;
  const std::string layout =
      fixed_base ? "q(n) dq(n) ddq(n)" : "p(3) quat_wxyz(4) q(n) v(3) w(3) dq(n) a(3) dw(3) ddq(n)";
  model::Data data(m);
  Eigen::VectorXd q(n), dq(n), ddq(n);
  model::BaseState base;
  std::vector<double> values;
  std::string line, bad;
  std::ostringstream out;
  for (int line_number = 1; std::getline(std::cin, line); ++line_number) {
    if (line.find_first_not_of(" \t\r,") == std::string::npos) continue;
    if (!parse_line(line, values, bad)) {
      std::cerr << "mcpc model id: stdin line " << line_number << ": '" << bad
                << "' is not a finite number\n";
      return 1;
    }
    if (static_cast<int>(values.size()) != expected) {
      std::cerr << "mcpc model id: stdin line " << line_number << ": expected " << expected
                << " numbers (" << layout << ", n = " << n << "), got " << values.size() << "\n";
      return 1;
    }
    const double* x = values.data();
    auto take = [&x](int count) {
      const double* start = x;
      x += count;
      return Eigen::Map<const Eigen::VectorXd>(start, count);
    };
    if (fixed_base) {
      q = take(n);
      dq = take(n);
      ddq = take(n);
    } else {
      base.p = take(3);
      const Eigen::Vector4d wxyz = take(4);
      if (std::abs(wxyz.norm() - 1.0) > 1e-6) {
        std::cerr << "mcpc model id: stdin line " << line_number
                  << ": the base quaternion is not of unit norm (" << wxyz.norm() << ")\n";
        return 1;
      }
      base.R =
          Eigen::Quaterniond(wxyz(0), wxyz(1), wxyz(2), wxyz(3)).normalized().toRotationMatrix();
      q = take(n);
      base.v = take(3);
      base.w = take(3);
      dq = take(n);
      base.a = take(3);
      base.dw = take(3);
      ddq = take(n);
    }
    model::rnea(m, data, base, q, dq, ddq);
    std::string row;
    if (!fixed_base) {
      for (int k = 0; k < 3; ++k) row += number(data.base_force_world(k)) + " ";
      for (int k = 0; k < 3; ++k) row += number(data.base_moment_world(k)) + " ";
    }
    for (int j = 0; j < n; ++j) row += number(data.tau(j)) + (j + 1 < n ? " " : "");
    std::cout << row << "\n";
  }
  return 0;
}

Action setup_model(CLI::App& cli) {
  auto options = std::make_shared<ModelOptions>();
  auto action = std::make_shared<Action>();
  cli.require_subcommand(1);
  const auto add_common = [&](CLI::App& sub) {
    sub.add_option("ROBOT", options->robot, "ROBOT.urdf or ROBOT.yaml")->required();
    sub.add_option("--inertia-check", options->inertia,
                   "links whose principal moments miss the triangle inequality: warn (default), "
                   "error, or balance (raise I3 to I1 + I2, as MuJoCo's balanceinertia); "
                   "overrides the robot YAML's inertia_check")
        ->check(CLI::IsMember({"warn", "error", "balance"}));
    sub.add_flag("-v,--verbose", options->verbose, "name every link in the load warnings");
  };
  CLI::App* inspect_cli = cli.add_subcommand(
      "inspect",
      "degrees of freedom, joint names in the order used everywhere, limits, total mass,\n"
      "contacts, and the centre of mass in half-sitting (with the robot YAML)");
  add_common(*inspect_cli);
  inspect_cli->callback([options, action] { *action = [options] { return inspect(*options); }; });
  CLI::App* id_cli = cli.add_subcommand(
      "id",
      "reads one sample per line from standard input (numbers separated by commas or spaces)\n"
      "and writes the generalised forces, one line each (gravity 9.81 m/s^2, -z):\n"
      "  fixed base:    q(n) dq(n) ddq(n)  ->  tau(n)\n"
      "  floating base: p(3) quat_wxyz(4) q(n) v(3) w(3) dq(n) a(3) dw(3) ddq(n)\n"
      "                 ->  f(3) m(3) tau(n)\n"
      "p, v, a: position, velocity, acceleration of the base origin; w, dw: base angular\n"
      "velocity and its derivative; f, m: force and moment about the base origin that the\n"
      "base needs; all in world coordinates. A YAML gives its joint order; a URDF is taken\n"
      "depth-first in file order. A malformed line stops with an error naming it.");
  add_common(*id_cli);
  id_cli->add_flag("--fixed-base", options->fixed_base, "the base is fixed to the world");
  id_cli->callback(
      [options, action] { *action = [options] { return inverse_dynamics(*options); }; });
  return [action] { return (*action)(); };
}

}  // namespace

MCPC_REGISTER_CLI_COMMAND(model, "model",
                          "inspect a robot model; inverse dynamics from standard input",
                          setup_model);

}  // namespace mcpc::app
