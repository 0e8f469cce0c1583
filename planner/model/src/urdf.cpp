// URDF → Model. The XML is first checked element by element with tinyxml2 (so every message can
// give a line number), then parsed by urdfdom, whose tree is flattened into bodies: fixed joints
// merge their child link into the body they hang from.
#include "mcpc/model/urdf.hpp"

#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "mcpc/model/error.hpp"

namespace mcpc::model {
namespace {

thread_local std::vector<std::string> load_warnings;

// The largest triangle-inequality violation (share of I3) a URDF may have and still load.
constexpr double kTriangleSlack = 0.10;

std::string percent(double fraction) {
  std::ostringstream text;
  text.precision(2);
  text << fraction * 100.0 << " %";
  return text.str();
}

[[noreturn]] void fail(const std::string& source, int line, const std::string& what) {
  std::ostringstream message;
  message << source;
  if (line > 0) message << ":" << line;
  message << ": " << what;
  throw ModelError(message.str());
}

// Parses whitespace-separated numbers; false when the text is not exactly `count` finite numbers.
bool parse_numbers(const char* text, std::size_t count, std::vector<double>& out) {
  out.clear();
  if (text == nullptr) return false;
  std::istringstream stream(text);
  std::string token;
  while (stream >> token) {
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(value)) return false;
    out.push_back(value);
  }
  return out.size() == count;
}

struct XmlJoint {
  std::string name, type, parent, child;
  int line = 0;
  int order = 0;
};

// Element-by-element checks with line numbers; returns the joints in file order.
std::vector<XmlJoint> check_xml(const tinyxml2::XMLDocument& document, const std::string& source) {
  const tinyxml2::XMLElement* robot = document.FirstChildElement("robot");
  if (robot == nullptr) fail(source, 0, "no <robot> element");
  std::map<std::string, int> link_lines;
  std::vector<double> numbers;
  for (auto* link = robot->FirstChildElement("link"); link;
       link = link->NextSiblingElement("link")) {
    const char* name = link->Attribute("name");
    if (name == nullptr || *name == '\0') fail(source, link->GetLineNum(), "<link> without a name");
    if (!link_lines.emplace(name, link->GetLineNum()).second) {
      fail(source, link->GetLineNum(), "link '" + std::string(name) + "' is defined twice");
    }
    if (auto* inertial = link->FirstChildElement("inertial")) {
      const std::string where = "link '" + std::string(name) + "' <inertial>";
      auto* mass = inertial->FirstChildElement("mass");
      if (mass == nullptr) fail(source, inertial->GetLineNum(), where + " has no <mass>");
      if (!parse_numbers(mass->Attribute("value"), 1, numbers) || numbers[0] < 0.0) {
        fail(source, mass->GetLineNum(), where + ": <mass value> must be a number >= 0");
      }
      auto* inertia = inertial->FirstChildElement("inertia");
      if (inertia == nullptr) fail(source, inertial->GetLineNum(), where + " has no <inertia>");
      for (const char* key : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}) {
        if (!parse_numbers(inertia->Attribute(key), 1, numbers)) {
          fail(source, inertia->GetLineNum(),
               where + ": <inertia " + key + "> is missing or not a number");
        }
      }
      if (auto* origin = inertial->FirstChildElement("origin")) {
        for (const char* key : {"xyz", "rpy"}) {
          if (origin->Attribute(key) && !parse_numbers(origin->Attribute(key), 3, numbers)) {
            fail(source, origin->GetLineNum(), where + ": <origin " + key + "> needs 3 numbers");
          }
        }
      }
    }
  }
  if (link_lines.empty()) fail(source, robot->GetLineNum(), "<robot> has no <link>");

  std::vector<XmlJoint> joints;
  std::map<std::string, const XmlJoint*> parent_joint_of;
  for (auto* joint = robot->FirstChildElement("joint"); joint;
       joint = joint->NextSiblingElement("joint")) {
    XmlJoint j;
    j.line = joint->GetLineNum();
    j.order = static_cast<int>(joints.size());
    const char* name = joint->Attribute("name");
    if (name == nullptr || *name == '\0') fail(source, j.line, "<joint> without a name");
    j.name = name;
    const std::string where = "joint '" + j.name + "'";
    const char* type = joint->Attribute("type");
    j.type = type ? type : "";
    if (j.type == "floating" || j.type == "planar") {
      fail(source, j.line,
           where + ": joint type '" + j.type +
               "' is not supported (revolute, continuous, prismatic, fixed; the floating base is "
               "the root link)");
    }
    if (j.type != "revolute" && j.type != "continuous" && j.type != "prismatic" &&
        j.type != "fixed") {
      fail(source, j.line, where + ": unknown joint type '" + j.type + "'");
    }
    auto* parent = joint->FirstChildElement("parent");
    auto* child = joint->FirstChildElement("child");
    if (parent == nullptr || parent->Attribute("link") == nullptr) {
      fail(source, j.line, where + " has no <parent link>");
    }
    if (child == nullptr || child->Attribute("link") == nullptr) {
      fail(source, j.line, where + " has no <child link>");
    }
    j.parent = parent->Attribute("link");
    j.child = child->Attribute("link");
    if (!link_lines.count(j.parent)) {
      fail(source, parent->GetLineNum(), where + ": parent link '" + j.parent + "' does not exist");
    }
    if (!link_lines.count(j.child)) {
      fail(source, child->GetLineNum(), where + ": child link '" + j.child + "' does not exist");
    }
    if (j.parent == j.child)
      fail(source, j.line, where + " connects link '" + j.child + "' to itself");
    if (auto* origin = joint->FirstChildElement("origin")) {
      for (const char* key : {"xyz", "rpy"}) {
        if (origin->Attribute(key) && !parse_numbers(origin->Attribute(key), 3, numbers)) {
          fail(source, origin->GetLineNum(), where + ": <origin " + key + "> needs 3 numbers");
        }
      }
    }
    if (j.type != "fixed") {
      if (auto* axis = joint->FirstChildElement("axis")) {
        if (!parse_numbers(axis->Attribute("xyz"), 3, numbers)) {
          fail(source, axis->GetLineNum(), where + ": <axis xyz> needs 3 numbers");
        }
        if (std::hypot(numbers[0], numbers[1], numbers[2]) < 1e-9) {
          fail(source, axis->GetLineNum(), where + " has a zero-length axis");
        }
      }
      auto* limit = joint->FirstChildElement("limit");
      if (limit == nullptr && j.type != "continuous") {
        fail(source, j.line, where + ": a " + j.type + " joint needs a <limit> element");
      }
      if (limit != nullptr) {
        for (const char* key : {"lower", "upper", "effort", "velocity"}) {
          if (limit->Attribute(key) && !parse_numbers(limit->Attribute(key), 1, numbers)) {
            fail(source, limit->GetLineNum(), where + ": <limit " + key + "> is not a number");
          }
        }
        if (j.type != "continuous" &&
            limit->DoubleAttribute("lower", 0.0) > limit->DoubleAttribute("upper", 0.0)) {
          fail(source, limit->GetLineNum(), where + ": <limit> lower is above upper");
        }
      }
    }
    joints.push_back(j);
  }
  for (const XmlJoint& j : joints) {
    auto [it, inserted] = parent_joint_of.emplace(j.child, &j);
    if (!inserted) {
      fail(source, j.line,
           "kinematic loop: link '" + j.child + "' is the child of joint '" + it->second->name +
               "' (line " + std::to_string(it->second->line) + ") and of joint '" + j.name + "'");
    }
  }
  std::vector<std::string> roots;
  for (const auto& [name, line] : link_lines) {
    if (!parent_joint_of.count(name)) roots.push_back(name);
  }
  if (roots.empty()) fail(source, robot->GetLineNum(), "kinematic loop: every link has a parent");
  if (roots.size() > 1) {
    std::string names;
    for (const auto& r : roots) names += (names.empty() ? "'" : ", '") + r + "'";
    fail(source, robot->GetLineNum(),
         "the links do not form one tree: several links have no parent (" + names + ")");
  }
  // With one parent per link and one root, a link not reachable from the root lies on a cycle.
  std::set<std::string> reached{roots.front()};
  for (bool grew = true; grew;) {
    grew = false;
    for (const XmlJoint& j : joints) {
      if (reached.count(j.parent) && reached.insert(j.child).second) grew = true;
    }
  }
  for (const XmlJoint& j : joints) {
    if (!reached.count(j.child)) {
      fail(source, j.line,
           "kinematic loop through joint '" + j.name + "' and link '" + j.child + "'");
    }
  }
  return joints;
}

Eigen::Matrix3d rotation(const urdf::Rotation& r) {
  return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
}
Eigen::Vector3d translation(const urdf::Vector3& v) {
  return {v.x, v.y, v.z};
}

// Builds the Model from the urdfdom tree.
class Flattener {
 public:
  Flattener(const urdf::ModelInterface& urdf, const std::vector<XmlJoint>& xml_joints,
            const std::map<std::string, int>& link_lines, const std::string& source,
            InertiaCheck inertia_check, Model& model)
      : urdf_(urdf),
        link_lines_(link_lines),
        source_(source),
        inertia_check_(inertia_check),
        model_(model) {
    for (const XmlJoint& j : xml_joints) joint_order_[j.name] = j.order;
  }

  void run() {
    const urdf::LinkConstSharedPtr root = urdf_.getRoot();
    Body base;
    base.link_name = root->name;
    model_.bodies.push_back(base);
    body_links_.push_back({root->name});
    visit(root, 0, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  }

 private:
  int line_of(const std::string& link) const {
    auto it = link_lines_.find(link);
    return it == link_lines_.end() ? 0 : it->second;
  }

  // Adds `link` (at pose body_R_link, body_p_link in body `body`) and its subtree.
  void visit(const urdf::LinkConstSharedPtr& link, int body, const Eigen::Matrix3d& body_R_link,
             const Eigen::Vector3d& body_p_link) {
    Frame frame;
    frame.name = link->name;
    frame.body = body;
    frame.body_R_frame = body_R_link;
    frame.body_p_frame = body_p_link;
    model_.frames.push_back(frame);

    if (link->inertial) {
      Inertia inertia;
      inertia.mass = link->inertial->mass;
      const auto& in = *link->inertial;
      Eigen::Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      check_inertia(link->name, inertia.mass, I);
      const Eigen::Matrix3d link_R_inertial = rotation(in.origin.rotation);
      inertia.com = translation(in.origin.position);
      inertia.inertia_com = link_R_inertial * I * link_R_inertial.transpose();
      model_.bodies[body].inertia =
          model_.bodies[body].inertia + inertia.transformed(body_R_link, body_p_link);
    }
    for (const auto& collision : link->collision_array)
      add_shape(*link, *collision, body, body_R_link, body_p_link);

    std::vector<urdf::JointSharedPtr> children = link->child_joints;
    std::sort(children.begin(), children.end(), [&](const auto& a, const auto& b) {
      return joint_order_.at(a->name) < joint_order_.at(b->name);
    });
    for (const auto& joint : children) {
      const urdf::LinkConstSharedPtr child = urdf_.getLink(joint->child_link_name);
      const Eigen::Matrix3d link_R_joint =
          rotation(joint->parent_to_joint_origin_transform.rotation);
      const Eigen::Vector3d link_p_joint =
          translation(joint->parent_to_joint_origin_transform.position);
      const Eigen::Matrix3d body_R_joint = body_R_link * link_R_joint;
      const Eigen::Vector3d body_p_joint = body_p_link + body_R_link * link_p_joint;
      if (joint->type == urdf::Joint::FIXED) {
        body_links_[body].push_back(child->name);
        visit(child, body, body_R_joint, body_p_joint);
        continue;
      }
      Body next;
      next.link_name = child->name;
      next.parent = body;
      next.joint_name = joint->name;
      next.joint_type =
          joint->type == urdf::Joint::PRISMATIC ? JointType::prismatic : JointType::revolute;
      next.axis = translation(joint->axis);
      if (next.axis.norm() < 1e-9) next.axis = Eigen::Vector3d::UnitX();  // urdfdom's default
      next.axis.normalize();
      next.parent_R_joint = body_R_joint;
      next.parent_p_joint = body_p_joint;
      next.unrotated_joint = body_R_joint == Eigen::Matrix3d::Identity();
      for (int k = 0; k < 3; ++k) {
        if (next.axis == Eigen::Vector3d::Unit(k)) next.axis_index = k;
      }
      JointLimits limits;
      if (joint->limits) {
        if (joint->type != urdf::Joint::CONTINUOUS) {
          limits.position_min = joint->limits->lower;
          limits.position_max = joint->limits->upper;
        }
        if (joint->limits->velocity > 0.0) limits.velocity_max = joint->limits->velocity;
        if (joint->limits->effort > 0.0) limits.effort_max = joint->limits->effort;
      }
      const int index = static_cast<int>(model_.bodies.size());
      model_.bodies.push_back(next);
      model_.limits.push_back(limits);
      body_links_.push_back({child->name});
      visit(child, index, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
    }
  }

  // Mass and rotational inertia of one link. Errors: inertia without mass, a matrix that is not
  // positive semi-definite, principal moments that miss the triangle inequality I1 + I2 >= I3
  // by more than kTriangleSlack of I3 (not a rounding matter: wrong data). Any rigid body meets
  // it, but CAD exports often miss it by a few percent on small links: those are recorded, and
  // refused (InertiaCheck::error) or balanced in place (InertiaCheck::balance) on request.
  void check_inertia(const std::string& link, double mass, Eigen::Matrix3d& I) {
    const std::string where = "link '" + link + "' <inertial>";
    if (mass == 0.0 && I.isZero()) return;
    if (mass <= 0.0) fail(source_, line_of(link), where + ": inertia without mass");
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> principal(I);
    Eigen::Vector3d moments = principal.eigenvalues();  // increasing
    const double tolerance = 1e-9 * std::max(1.0, moments.cwiseAbs().maxCoeff());
    if (moments.minCoeff() < -tolerance) {
      fail(source_, line_of(link),
           where + ": the rotational inertia is not positive semi-definite");
    }
    if (moments(0) + moments(1) >= moments(2) - tolerance) return;
    const double violation = (moments(2) - moments(0) - moments(1)) / moments(2);
    if (inertia_check_ == InertiaCheck::error || violation > kTriangleSlack) {
      fail(source_, line_of(link),
           where + ": principal moments violate the triangle inequality (I1 + I2 >= I3) by " +
               percent(violation) + " of I3");
    }
    triangle_violations_.push_back({link, violation});
    if (inertia_check_ == InertiaCheck::balance) {
      // MuJoCo's balanceinertia: the largest principal moment becomes the sum of the others.
      moments(2) = moments(0) + moments(1);
      I = principal.eigenvectors() * moments.asDiagonal() * principal.eigenvectors().transpose();
    }
  }

  void add_shape(const urdf::Link& link, const urdf::Collision& collision, int body,
                 const Eigen::Matrix3d& body_R_link, const Eigen::Vector3d& body_p_link) {
    if (!collision.geometry) return;
    CollisionShape shape;
    shape.link_name = link.name;
    shape.body = body;
    shape.body_R_shape = body_R_link * rotation(collision.origin.rotation);
    shape.body_p_shape = body_p_link + body_R_link * translation(collision.origin.position);
    switch (collision.geometry->type) {
      case urdf::Geometry::BOX: {
        const auto& box = static_cast<const urdf::Box&>(*collision.geometry);
        shape.type = ShapeType::box;
        shape.size = translation(box.dim);
        break;
      }
      case urdf::Geometry::SPHERE:
        shape.type = ShapeType::sphere;
        shape.size = {static_cast<const urdf::Sphere&>(*collision.geometry).radius, 0.0, 0.0};
        break;
      case urdf::Geometry::CYLINDER: {
        const auto& cylinder = static_cast<const urdf::Cylinder&>(*collision.geometry);
        shape.type = ShapeType::cylinder;
        shape.size = {cylinder.radius, cylinder.length, 0.0};
        break;
      }
      case urdf::Geometry::MESH:
      default:
        if (mesh_links_.empty() || mesh_links_.back() != link.name) {
          mesh_links_.push_back(link.name);
        }
        return;
    }
    model_.shapes.push_back(shape);
  }

  const urdf::ModelInterface& urdf_;
  const std::map<std::string, int>& link_lines_;
  const std::string& source_;
  InertiaCheck inertia_check_;
  Model& model_;
  std::map<std::string, int> joint_order_;
  std::vector<std::vector<std::string>> body_links_;
  std::vector<std::pair<std::string, double>> triangle_violations_;  // link, (I3 − I1 − I2) / I3
  std::vector<std::string> mesh_links_;

 public:
  const std::vector<std::vector<std::string>>& body_links() const { return body_links_; }
  const std::vector<std::pair<std::string, double>>& triangle_violations() const {
    return triangle_violations_;
  }
  const std::vector<std::string>& mesh_links() const { return mesh_links_; }
};

// One line for the links whose principal moments miss the triangle inequality (largest first).
std::string triangle_warning(std::vector<std::pair<std::string, double>> violations,
                             const std::string& source, InertiaCheck check) {
  std::sort(violations.begin(), violations.end(),
            [](const auto& a, const auto& b) { return a.second > b.second; });
  std::string text = source + ": " + std::to_string(violations.size()) +
                     (violations.size() == 1 ? " link's" : " links'") +
                     " principal moments miss the triangle inequality I1 + I2 >= I3 (by the "
                     "share of I3): ";
  for (std::size_t k = 0; k < violations.size(); ++k) {
    text += (k == 0 ? "" : ", ") + violations[k].first + " " + percent(violations[k].second);
  }
  text += check == InertiaCheck::balance
              ? "; balanced: I3 raised to I1 + I2 (MuJoCo's balanceinertia)"
              : "; loaded as given (inertia_check: error refuses them, balance raises I3 to "
                "I1 + I2)";
  return text;
}

// One line for the links with mesh collision geometry: the first few names, or all of them.
std::string mesh_warning(const std::vector<std::string>& links, const std::string& source,
                         bool all_names) {
  constexpr std::size_t kShown = 5;
  const std::size_t shown = all_names ? links.size() : std::min(links.size(), kShown);
  std::string text = source + ": mesh collision geometry is not loaded for " +
                     std::to_string(links.size()) + (links.size() == 1 ? " link" : " links") +
                     " (only box, sphere, cylinder and capsule primitives are kept): ";
  for (std::size_t k = 0; k < shown; ++k) text += (k == 0 ? "" : ", ") + links[k];
  if (shown < links.size()) {
    text += " and " + std::to_string(links.size() - shown) + " more (--verbose lists them)";
  }
  return text;
}

// Reorders the bodies so that q follows `order`; every parent must come before its children.
void reorder(Model& model, const std::vector<std::string>& order, const std::string& source) {
  const int joints = model.joint_count();
  if (static_cast<int>(order.size()) != joints) {
    fail(source, 0,
         "joint order names " + std::to_string(order.size()) + " joints but the model has " +
             std::to_string(joints) + " actuated joints");
  }
  std::vector<int> new_index(model.bodies.size(), -1);
  new_index[0] = 0;
  for (int k = 0; k < joints; ++k) {
    const int old = model.joint_index(order[k]);
    if (old < 0)
      fail(source, 0, "joint order names '" + order[k] + "', which is not an actuated joint");
    if (new_index[old + 1] >= 0) fail(source, 0, "joint order names '" + order[k] + "' twice");
    new_index[old + 1] = k + 1;
  }
  std::vector<Body> bodies(model.bodies.size());
  std::vector<JointLimits> limits(model.limits.size());
  for (std::size_t old = 0; old < model.bodies.size(); ++old) {
    Body body = model.bodies[old];
    if (body.parent >= 0) {
      body.parent = new_index[body.parent];
      if (body.parent >= new_index[old]) {
        fail(source, 0,
             "joint order puts '" + body.joint_name + "' before the joint of its parent link");
      }
      limits[new_index[old] - 1] = model.limits[old - 1];
    }
    bodies[new_index[old]] = body;
  }
  model.bodies = std::move(bodies);
  model.limits = std::move(limits);
  for (Frame& frame : model.frames) frame.body = new_index[frame.body];
  for (CollisionShape& shape : model.shapes) shape.body = new_index[shape.body];
  std::stable_sort(model.frames.begin(), model.frames.end(),
                   [](const Frame& a, const Frame& b) { return a.body < b.body; });
}

}  // namespace

InertiaCheck parse_inertia_check(const std::string& text, const std::string& where) {
  if (text == "warn") return InertiaCheck::warn;
  if (text == "error") return InertiaCheck::error;
  if (text == "balance") return InertiaCheck::balance;
  throw ConfigError(where + ": inertia check '" + text + "' is not warn, error or balance");
}

const std::vector<std::string>& last_load_warnings() {
  return load_warnings;
}

Model load_urdf_string(const std::string& xml, const std::string& source,
                       const LoadOptions& options) {
  load_warnings.clear();
  tinyxml2::XMLDocument document;
  if (document.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
    fail(source, document.ErrorLineNum(), std::string("malformed XML: ") + document.ErrorStr());
  }
  const std::vector<XmlJoint> joints = check_xml(document, source);
  std::map<std::string, int> link_lines;
  for (auto* link = document.FirstChildElement("robot")->FirstChildElement("link"); link;
       link = link->NextSiblingElement("link")) {
    link_lines[link->Attribute("name")] = link->GetLineNum();
  }

  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf) fail(source, 0, "urdfdom could not parse the robot (see its message above)");

  Model model;
  model.name = urdf->getName();
  model.source = source;
  model.floating_base = options.floating_base;
  Flattener flattener(*urdf, joints, link_lines, source, options.inertia, model);
  flattener.run();
  if (!flattener.triangle_violations().empty()) {
    load_warnings.push_back(
        triangle_warning(flattener.triangle_violations(), source, options.inertia));
  }
  if (!flattener.mesh_links().empty()) {
    load_warnings.push_back(mesh_warning(flattener.mesh_links(), source, options.all_warnings));
  }

  // Every body that moves must have mass: a massless moving body makes the dynamics singular.
  for (std::size_t i = 0; i < model.bodies.size(); ++i) {
    if (i == 0 && !model.floating_base) continue;
    if (model.bodies[i].inertia.mass <= 0.0) {
      std::string links;
      for (const auto& link : flattener.body_links()[i])
        links += (links.empty() ? "" : ", ") + link;
      const std::string& link = model.bodies[i].link_name;
      fail(source, link_lines[link],
           "moving link '" + link + "' has no mass (with the links fixed to it: " + links + ")");
    }
  }
  if (!options.joint_order.empty()) reorder(model, options.joint_order, source);
  return model;
}

Model load_urdf(const std::string& path, const LoadOptions& options) {
  std::ifstream file(path);
  if (!file) throw ModelError(path + ": cannot open the URDF file");
  std::stringstream text;
  text << file.rdbuf();
  return load_urdf_string(text.str(), path, options);
}

}  // namespace mcpc::model
