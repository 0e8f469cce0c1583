#include "mcpc/model/model.hpp"

#include "mcpc/model/error.hpp"

namespace mcpc::model {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

}  // namespace

Inertia Inertia::operator+(const Inertia& other) const {
  Inertia sum;
  sum.mass = mass + other.mass;
  if (sum.mass <= 0.0) return sum;
  sum.com = (mass * com + other.mass * other.com) / sum.mass;
  // Parallel-axis theorem: I_c' = I_c − m [d]×², d the offset from the new centre of mass.
  const Eigen::Vector3d d1 = com - sum.com;
  const Eigen::Vector3d d2 = other.com - sum.com;
  sum.inertia_com = inertia_com - mass * skew(d1) * skew(d1) + other.inertia_com -
                    other.mass * skew(d2) * skew(d2);
  return sum;
}

Inertia Inertia::transformed(const Eigen::Matrix3d& parent_R_this,
                             const Eigen::Vector3d& parent_p_this) const {
  Inertia out;
  out.mass = mass;
  out.com = parent_p_this + parent_R_this * com;
  out.inertia_com = parent_R_this * inertia_com * parent_R_this.transpose();
  return out;
}

double Model::total_mass() const {
  double mass = 0.0;
  for (const Body& body : bodies) mass += body.inertia.mass;
  return mass;
}

int Model::joint_index(const std::string& joint_name) const {
  for (std::size_t i = 1; i < bodies.size(); ++i) {
    if (bodies[i].joint_name == joint_name) return static_cast<int>(i) - 1;
  }
  return -1;
}

int Model::frame_index(const std::string& frame_name) const {
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].name == frame_name) return static_cast<int>(i);
  }
  return -1;
}

int Model::require_frame(const std::string& frame_name) const {
  const int index = frame_index(frame_name);
  if (index < 0) throw ModelError(source + ": no link or frame named '" + frame_name + "'");
  return index;
}

std::vector<std::string> Model::joint_names() const {
  std::vector<std::string> names;
  for (std::size_t i = 1; i < bodies.size(); ++i) names.push_back(bodies[i].joint_name);
  return names;
}

}  // namespace mcpc::model
