// Seeded random kinematic trees as URDF text, for property tests of the model layer: random
// parents, joint types, axes, offsets and physically valid inertias (principal moments of a box,
// so positive definite and satisfying the triangle inequality), some fixed children with mass
// (merged by the loader) and some massless frame leaves.
#pragma once

#include <cmath>
#include <random>
#include <sstream>
#include <string>

namespace mcpc::test {

inline std::string random_urdf(unsigned seed, int body_count) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> positive(0.05, 0.4);
  std::uniform_real_distribution<double> mass(0.3, 6.0);
  std::ostringstream out;
  out.precision(17);
  auto inertial = [&](double m) {
    const double a = positive(rng), b = positive(rng), c = positive(rng);
    out << "    <inertial><origin xyz=\"" << 0.1 * unit(rng) << " " << 0.1 * unit(rng) << " "
        << 0.1 * unit(rng) << "\" rpy=\"" << 3 * unit(rng) << " " << 1.5 * unit(rng) << " "
        << 3 * unit(rng) << "\"/><mass value=\"" << m << "\"/>"
        << "<inertia ixx=\"" << m * (b * b + c * c) / 12 << "\" ixy=\"0\" ixz=\"0\" iyy=\""
        << m * (a * a + c * c) / 12 << "\" iyz=\"0\" izz=\"" << m * (a * a + b * b) / 12
        << "\"/></inertial>\n";
  };
  out << "<robot name=\"random" << seed << "\">\n";
  out << "  <link name=\"link0\">\n";
  inertial(mass(rng));
  out << "  </link>\n";
  int links = 1;
  for (int i = 1; i < body_count; ++i) {
    const int parent = std::uniform_int_distribution<int>(0, links - 1)(rng);
    const double draw = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
    const char* type = draw < 0.5    ? "revolute"
                       : draw < 0.65 ? "continuous"
                       : draw < 0.85 ? "prismatic"
                                     : "fixed";
    const std::string name = "link" + std::to_string(links);
    out << "  <link name=\"" << name << "\">\n";
    inertial(mass(rng));
    out << "  </link>\n";
    out << "  <joint name=\"joint" << links << "\" type=\"" << type << "\">\n"
        << "    <parent link=\"link" << parent << "\"/><child link=\"" << name << "\"/>\n"
        << "    <origin xyz=\"" << 0.3 * unit(rng) << " " << 0.3 * unit(rng) << " "
        << 0.3 * unit(rng) << "\" rpy=\"" << 3 * unit(rng) << " " << 1.5 * unit(rng) << " "
        << 3 * unit(rng) << "\"/>\n";
    double ax = unit(rng), ay = unit(rng), az = unit(rng);
    const double norm = std::sqrt(ax * ax + ay * ay + az * az) + 1e-3;
    out << "    <axis xyz=\"" << ax / norm << " " << ay / norm << " " << az / norm << "\"/>\n"
        << "    <limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"10\"/>\n"
        << "  </joint>\n";
    ++links;
    if (std::uniform_real_distribution<double>(0.0, 1.0)(rng) < 0.15) {
      // A massless frame leaf, as used for contact points.
      out << "  <link name=\"frame" << links << "\"/>\n"
          << "  <joint name=\"frame_joint" << links << "\" type=\"fixed\"><parent link=\"" << name
          << "\"/><child link=\"frame" << links << "\"/><origin xyz=\"0.1 0.02 -0.05\"/></joint>\n";
    }
  }
  out << "</robot>\n";
  return out.str();
}

}  // namespace mcpc::test
