#include "mcpc/model/robot.hpp"

#include <Eigen/Geometry>
#include <filesystem>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/config.hpp"
#include "mcpc/model/error.hpp"
#include "mcpc/model/urdf.hpp"

namespace mcpc::model {
namespace {

using config::Node;

int joint_of(const Robot& robot, const Node& key, const std::string& name) {
  const int index = robot.model.joint_index(name);
  if (index < 0) key.fail("unknown joint '" + name + "'");
  return index;
}

void apply_limits(Robot& robot, const std::optional<Node>& overrides) {
  if (!overrides) return;
  for (const auto& [name, entry] : overrides->entries()) {
    const int j = joint_of(robot, entry, name);
    entry.expect_keys({"lower", "upper", "velocity", "effort"});
    JointLimits& limits = robot.model.limits[static_cast<std::size_t>(j)];
    limits.position_min = entry.get<double>("lower", limits.position_min);
    limits.position_max = entry.get<double>("upper", limits.position_max);
    limits.velocity_max = entry.get<double>("velocity", limits.velocity_max);
    limits.effort_max = entry.get<double>("effort", limits.effort_max);
    if (limits.position_min > limits.position_max) {
      entry.fail("limits of '" + name + "': lower is above upper");
    }
  }
}

void apply_contacts(Robot& robot, const std::optional<Node>& contacts) {
  if (!contacts) return;
  for (const Node& node : contacts->items()) {
    node.expect_keys({"name", "link", "frame", "points", "type", "friction"});
    ContactSurface surface;
    surface.name = node.require("name").as<std::string>();
    const std::string where = " (contact '" + surface.name + "')";
    const Node link = node.require("link");
    surface.link = link.as<std::string>();
    const int link_frame = robot.model.frame_index(surface.link);
    if (link_frame < 0) link.fail("unknown link '" + surface.link + "'" + where);
    const int body = robot.model.frames[static_cast<std::size_t>(link_frame)].body;
    auto frame_on_link = [&](const Node& name_node) {
      const std::string name = name_node.as<std::string>();
      const int frame = robot.model.frame_index(name);
      if (frame < 0) name_node.fail("unknown link or frame '" + name + "'" + where);
      if (robot.model.frames[static_cast<std::size_t>(frame)].body != body) {
        name_node.fail("frame '" + name + "' is not fixed to link '" + surface.link + "'" + where);
      }
      return frame;
    };
    const auto frame = node.optional("frame");
    surface.frame = frame ? frame_on_link(*frame) : link_frame;
    const Node points = node.require("points");
    if (!points.is_sequence() || points.size() == 0) points.fail("needs a non-empty list" + where);
    for (const Node& point : points.items()) surface.points.push_back(frame_on_link(point));
    const std::string type = node.get<std::string>("type", "planar");
    if (type == "planar") {
      surface.type = ContactType::planar;
    } else if (type == "point") {
      surface.type = ContactType::point;
    } else {
      node.require("type").fail("unknown contact type '" + type + "' (planar, point)");
    }
    if (const auto friction = node.optional("friction")) {
      surface.friction = friction->as<double>();
      if (surface.friction <= 0.0) friction->fail("friction must be > 0" + where);
    }
    robot.contacts.push_back(surface);
  }
}

// The planar contacts the robot stands on in half-sitting: their centre within 1 cm of the
// ground plane z = 0 (the robot YAML's half_sitting_base puts the soles there).
std::vector<int> standing_contacts(const Robot& robot) {
  std::vector<int> feet;
  if (!robot.model.floating_base) return feet;
  Data data(robot.model);
  BaseState base = robot.half_sitting_base;
  forward_kinematics(robot.model, data, base, robot.half_sitting);
  for (std::size_t c = 0; c < robot.contacts.size(); ++c) {
    const ContactSurface& surface = robot.contacts[c];
    if (surface.type != ContactType::planar) continue;
    Eigen::Matrix3d R;
    Eigen::Vector3d p;
    frame_pose(robot.model, data, surface.frame, R, p);
    if (std::abs(p.z()) < 0.01) feet.push_back(static_cast<int>(c));
  }
  return feet;
}

}  // namespace

const ContactSurface& Robot::contact(const std::string& name) const {
  for (const auto& surface : contacts) {
    if (surface.name == name) return surface;
  }
  throw ModelError(config_path + ": no contact surface named '" + name + "'");
}

const std::string& Robot::root_link() const {
  return model.bodies.front().link_name;
}

Robot robot_from_urdf(const std::string& urdf_path, const RobotLoadOptions& options) {
  Robot robot;
  LoadOptions load;
  load.floating_base = options.floating_base.value_or(true);
  load.inertia = options.inertia.value_or(InertiaCheck::warn);
  load.all_warnings = options.all_warnings;
  robot.model = load_urdf(urdf_path, load);
  robot.config_path = urdf_path;
  robot.half_sitting = Eigen::VectorXd::Zero(robot.model.joint_count());
  robot.servo_gains.assign(static_cast<std::size_t>(robot.model.joint_count()), PdGains{});
  robot.armature.assign(static_cast<std::size_t>(robot.model.joint_count()), std::nullopt);
  return robot;
}

Robot load_robot(const std::string& path, const RobotLoadOptions& options) {
  const Node root = Node::load_file(path);
  root.expect_keys({"robot", "urdf", "base", "root_link", "total_mass", "joint_order",
                    "inertia_check", "half_sitting", "half_sitting_base", "limits_override",
                    "contacts", "capsules", "self_collision_exclude",
                    "self_collision_safety_distance", "armature", "servo_gains",
                    "servo_gains_no_armature"});
  const std::filesystem::path urdf =
      std::filesystem::path(path).parent_path() / root.require("urdf").as<std::string>();

  LoadOptions load;
  load.floating_base = true;
  if (const auto base = root.optional("base")) {
    const std::string text = base->as<std::string>();
    if (text != "floating" && text != "fixed") base->fail("'base' is floating or fixed");
    load.floating_base = text == "floating";
  }
  if (options.floating_base) load.floating_base = *options.floating_base;
  if (const auto check = root.optional("inertia_check")) {
    load.inertia = parse_inertia_check(check->as<std::string>(), check->where());
  }
  if (options.inertia) load.inertia = *options.inertia;
  load.all_warnings = options.all_warnings;
  if (const auto order = root.optional("joint_order")) load.joint_order = order->as_strings();

  Robot robot;
  robot.config_path = path;
  robot.model = load_urdf(urdf.string(), load);
  const auto joints = static_cast<std::size_t>(robot.model.joint_count());
  robot.half_sitting = Eigen::VectorXd::Zero(robot.model.joint_count());
  robot.servo_gains.assign(joints, PdGains{});
  robot.armature.assign(joints, std::nullopt);
  if (const auto root_link = root.optional("root_link")) {
    if (root_link->as<std::string>() != robot.root_link()) {
      root_link->fail("the URDF's root link is '" + robot.root_link() + "', not '" +
                      root_link->as<std::string>() + "'");
    }
  }

  apply_limits(robot, root.optional("limits_override"));
  if (const auto posture = root.optional("half_sitting")) {
    for (const auto& [name, value] : posture->entries()) {
      robot.half_sitting(joint_of(robot, value, name)) = value.as<double>();
    }
  }
  if (const auto base = root.optional("half_sitting_base")) {
    base->expect_keys({"position", "rpy"});
    if (const auto position = base->optional("position")) {
      robot.half_sitting_base.p = position->as_vector3();
    }
    if (const auto rpy_node = base->optional("rpy")) {
      const Eigen::Vector3d rpy = rpy_node->as_vector3();
      robot.half_sitting_base.R = rpy_to_matrix(rpy(0), rpy(1), rpy(2));
    }
  }
  apply_contacts(robot, root.optional("contacts"));
  if (const auto capsules = root.optional("capsules")) {
    for (const Node& link_node : capsules->items()) {
      const std::string link = link_node.as<std::string>();
      bool found = false;
      for (auto& shape : robot.model.shapes) {
        if (shape.link_name == link && shape.type == ShapeType::cylinder) {
          shape.type = ShapeType::capsule;
          found = true;
        }
      }
      if (!found) link_node.fail("link '" + link + "' has no cylinder collision shape");
      robot.capsule_links.push_back(link);
    }
  }
  if (const auto armature = root.optional("armature")) {
    for (const auto& [name, value] : armature->entries()) {
      const double a = value.as<double>();
      if (a < 0.0) value.fail("armature must be >= 0");
      robot.armature[static_cast<std::size_t>(joint_of(robot, value, name))] = a;
    }
  }
  if (const auto gains = root.optional("servo_gains")) {
    for (const auto& [name, entry] : gains->entries()) {
      const auto j = static_cast<std::size_t>(joint_of(robot, entry, name));
      entry.expect_keys({"kp", "kd"});
      robot.servo_gains[j].kp = entry.require("kp").as<double>();
      robot.servo_gains[j].kd = entry.require("kd").as<double>();
      if (robot.servo_gains[j].kp < 0.0 || robot.servo_gains[j].kd < 0.0) {
        entry.fail("servo gains must be >= 0");
      }
    }
  }
  if (const auto excludes = root.optional("self_collision_exclude")) {
    for (const Node& pair : excludes->items()) {
      const std::vector<std::string> links = pair.as_strings();
      if (links.size() != 2) pair.fail("entries are [link, link]");
      for (std::size_t k = 0; k < 2; ++k) {
        if (robot.model.frame_index(links[k]) < 0) pair[k].fail("unknown link '" + links[k] + "'");
      }
      robot.self_collision_exclude.emplace_back(links[0], links[1]);
    }
  }
  if (const auto safety = root.optional("self_collision_safety_distance")) {
    robot.self_collision_safety_distance = safety->as<double>();
    if (!(robot.self_collision_safety_distance >= 0.0)) safety->fail("must be >= 0 (metres)");
  }
  robot.feet = standing_contacts(robot);
  return robot;
}

}  // namespace mcpc::model
