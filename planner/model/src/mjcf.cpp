#include "mcpc/model/mjcf.hpp"

#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "mcpc/model/error.hpp"
#include "mcpc/model/urdf.hpp"

namespace mcpc::model {
namespace {

std::string num(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

std::string vec(const urdf::Vector3& v) {
  return num(v.x) + " " + num(v.y) + " " + num(v.z);
}

std::string quat(const urdf::Rotation& r) {
  return num(r.w) + " " + num(r.x) + " " + num(r.y) + " " + num(r.z);
}

std::string pose(const urdf::Pose& p) {
  return "pos=\"" + vec(p.position) + "\" quat=\"" + quat(p.rotation) + "\"";
}

bool is_frame_leaf(const urdf::Link& link) {
  return (!link.inertial || link.inertial->mass <= 0.0) && link.child_joints.empty() &&
         link.collision_array.empty();
}

class Writer {
 public:
  Writer(const urdf::ModelInterface& urdf, const MjcfOptions& options)
      : urdf_(urdf), options_(options) {}

  std::string run() {
    out_ << "<mujoco model=\"" << urdf_.getName() << "\">\n"
         << "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>\n"
         << "  <option timestep=\"" << num(options_.timestep_s) << "\" gravity=\"0 0 -9.81\">\n";
    if (!options_.contacts || !options_.constraints) {
      out_ << "    <flag" << (options_.contacts ? "" : " contact=\"disable\"")
           << (options_.constraints ? "" : " constraint=\"disable\"") << "/>\n";
    }
    out_ << "  </option>\n";
    if (!options_.geom_defaults.empty()) {
      out_ << "  <default><geom " << options_.geom_defaults << "/></default>\n";
    }
    out_ << "  <worldbody>\n" << options_.extra_worldbody << "\n";
    const auto root = urdf_.getRoot();
    const auto& p = options_.base_position;
    out_ << "    <body name=\"" << root->name << "\" pos=\"" << num(p.x()) << " " << num(p.y())
         << " " << num(p.z()) << "\">\n";
    if (options_.floating_base) out_ << "      <freejoint name=\"root\"/>\n";
    link_contents(*root, 3);
    out_ << "    </body>\n  </worldbody>\n" << options_.extra_model << "\n</mujoco>\n";
    return out_.str();
  }

 private:
  void indent(int depth) { out_ << std::string(2 * depth, ' '); }

  void link_contents(const urdf::Link& link, int depth) {
    if (link.inertial && link.inertial->mass > 0.0) {
      const auto& in = *link.inertial;
      Eigen::Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const auto& r = in.origin.rotation;
      const Eigen::Matrix3d R =
          Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
      // Principal axes computed here to full double precision, so that MuJoCo does not have to
      // diagonalise (its own iterative eig3 stops near 1e-9 relative).
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> principal(R * I * R.transpose());
      Eigen::Matrix3d axes = principal.eigenvectors();
      if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);
      const Eigen::Quaterniond q(axes);
      const Eigen::Vector3d moments = principal.eigenvalues();
      indent(depth);
      out_ << "<inertial pos=\"" << vec(in.origin.position) << "\" quat=\"" << num(q.w()) << " "
           << num(q.x()) << " " << num(q.y()) << " " << num(q.z()) << "\" mass=\"" << num(in.mass)
           << "\" diaginertia=\"" << num(moments(0)) << " " << num(moments(1)) << " "
           << num(moments(2)) << "\"/>\n";
    }
    if (options_.collision_geoms) {
      int count = 0;
      for (const auto& collision : link.collision_array) geom(link, *collision, count++, depth);
    }
    std::vector<urdf::JointSharedPtr> children = link.child_joints;
    std::sort(children.begin(), children.end(),
              [](const auto& a, const auto& b) { return a->name < b->name; });
    for (const auto& joint : children) {
      const auto child = urdf_.getLink(joint->child_link_name);
      const auto& origin = joint->parent_to_joint_origin_transform;
      if (joint->type == urdf::Joint::FIXED && is_frame_leaf(*child)) {
        indent(depth);
        out_ << "<site name=\"" << child->name << "\" " << pose(origin) << " size=\"0.005\"/>\n";
        continue;
      }
      indent(depth);
      out_ << "<body name=\"" << child->name << "\" " << pose(origin) << ">\n";
      if (joint->type != urdf::Joint::FIXED) {
        const bool slide = joint->type == urdf::Joint::PRISMATIC;
        indent(depth + 1);
        out_ << "<joint name=\"" << joint->name << "\" type=\"" << (slide ? "slide" : "hinge")
             << "\" axis=\"" << vec(joint->axis) << "\"";
        if (options_.joint_ranges && joint->limits && joint->type != urdf::Joint::CONTINUOUS) {
          out_ << " range=\"" << num(joint->limits->lower) << " " << num(joint->limits->upper)
               << "\"";
        }
        out_ << "/>\n";
      }
      link_contents(*child, depth + 1);
      indent(depth);
      out_ << "</body>\n";
    }
  }

  void geom(const urdf::Link& link, const urdf::Collision& collision, int index, int depth) {
    if (!collision.geometry) return;
    std::string type, size;
    switch (collision.geometry->type) {
      case urdf::Geometry::BOX: {
        const auto& d = static_cast<const urdf::Box&>(*collision.geometry).dim;
        type = "box";
        size = num(d.x / 2) + " " + num(d.y / 2) + " " + num(d.z / 2);
        break;
      }
      case urdf::Geometry::SPHERE:
        type = "sphere";
        size = num(static_cast<const urdf::Sphere&>(*collision.geometry).radius);
        break;
      case urdf::Geometry::CYLINDER: {
        const auto& c = static_cast<const urdf::Cylinder&>(*collision.geometry);
        const bool capsule = std::find(options_.capsule_links.begin(), options_.capsule_links.end(),
                                       link.name) != options_.capsule_links.end();
        type = capsule ? "capsule" : "cylinder";
        size = num(c.radius) + " " + num(c.length / 2);
        break;
      }
      default:
        return;  // meshes are not loaded (load_urdf warns)
    }
    indent(depth);
    out_ << "<geom name=\"" << link.name << "_collision" << index << "\" type=\"" << type
         << "\" size=\"" << size << "\" " << pose(collision.origin) << "/>\n";
  }

  const urdf::ModelInterface& urdf_;
  const MjcfOptions& options_;
  std::ostringstream out_;
};

}  // namespace

std::string urdf_string_to_mjcf(const std::string& urdf_xml, const std::string& source,
                                const MjcfOptions& options) {
  // The same checks as the model loader, with line numbers, before urdfdom sees the text.
  (void)load_urdf_string(urdf_xml, source, LoadOptions{options.floating_base, {}});
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(urdf_xml);
  if (!urdf) throw ModelError(source + ": urdfdom could not parse the robot");
  return Writer(*urdf, options).run();
}

std::string urdf_to_mjcf(const std::string& urdf_path, const MjcfOptions& options) {
  std::ifstream file(urdf_path);
  if (!file) throw ModelError(urdf_path + ": cannot open the URDF file");
  std::stringstream text;
  text << file.rdbuf();
  return urdf_string_to_mjcf(text.str(), urdf_path, options);
}

}  // namespace mcpc::model
