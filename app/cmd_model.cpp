// `mcpc model inspect ROBOT` and `mcpc model id ROBOT [--fixed-base]`.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <iostream>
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

// A robot from a URDF, or from a robot YAML (which names its URDF and the joint order).
Robot open_robot(const std::string& path, std::optional<bool> floating_base) {
  model::RobotLoadOptions options;
  options.floating_base = floating_base;
  const bool yaml = path.ends_with(".yaml") || path.ends_with(".yml");
  return yaml ? model::load_robot(path, options) : model::robot_from_urdf(path, options);
}

std::string number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

int inspect(const std::vector<std::string>& args) {
  if (args.size() != 1) {
    std::cerr << "usage: mcpc model inspect ROBOT.urdf|ROBOT.yaml\n";
    return 2;
  }
  const Robot robot = open_robot(args[0], std::nullopt);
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

int inverse_dynamics(const std::vector<std::string>& args) {
  std::string path;
  bool fixed_base = false;
  for (const auto& arg : args) {
    if (arg == "--fixed-base") {
      fixed_base = true;
    } else if (path.empty() && !arg.starts_with("--")) {
      path = arg;
    } else {
      std::cerr << "usage: mcpc model id ROBOT.urdf|ROBOT.yaml [--fixed-base]\n";
      return 2;
    }
  }
  if (path.empty()) {
    std::cerr << "usage: mcpc model id ROBOT.urdf|ROBOT.yaml [--fixed-base]\n";
    return 2;
  }
  const Robot robot = open_robot(path, !fixed_base);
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

int run_model(int argc, char** argv) {
  const std::vector<std::string> args(argv, argv + argc);
  if (args.empty()) {
    std::cerr << "usage: mcpc model inspect|id ... (see mcpc model --help)\n";
    return 2;
  }
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (args[0] == "inspect") return inspect(rest);
  if (args[0] == "id") return inverse_dynamics(rest);
  std::cerr << "mcpc model: unknown subcommand '" << args[0] << "' (inspect, id)\n";
  return 2;
}

}  // namespace

MCPC_REGISTER_COMMAND(
    model, "model", "inspect a robot model; inverse dynamics from standard input",
    "usage: mcpc model inspect ROBOT.urdf|ROBOT.yaml\n"
    "       mcpc model id ROBOT.urdf|ROBOT.yaml [--fixed-base]\n\n"
    "inspect  degrees of freedom, joint names in the order used everywhere, limits, total mass,\n"
    "         contacts, and the centre of mass in half-sitting (with the robot YAML).\n"
    "id       reads one sample per line from standard input (numbers separated by commas or\n"
    "         spaces) and writes the generalised forces, one line each (gravity 9.81 m/s^2, -z):\n"
    "           fixed base:    q(n) dq(n) ddq(n)  ->  tau(n)\n"
    "           floating base: p(3) quat_wxyz(4) q(n) v(3) w(3) dq(n) a(3) dw(3) ddq(n)\n"
    "                          ->  f(3) m(3) tau(n)\n"
    "         p, v, a: position, velocity, acceleration of the base origin; w, dw: base angular\n"
    "         velocity and its derivative; f, m: force and moment about the base origin that the\n"
    "         base needs; all in world coordinates. A YAML gives its joint order; a URDF is taken\n"
    "         depth-first in file order. A malformed line stops with an error naming it.\n",
    run_model);

}  // namespace mcpc::app
