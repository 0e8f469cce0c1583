#include "mcpc/model/robot.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <sstream>

#include "mcpc/model/error.hpp"
#include "mcpc/model/urdf.hpp"

namespace mcpc::model {
namespace {

[[noreturn]] void fail(const std::string& path, const YAML::Node& node, const std::string& what) {
  std::ostringstream message;
  message << path;
  if (node.IsDefined() && node.Mark().line >= 0) message << ":" << node.Mark().line + 1;
  message << ": " << what;
  throw ModelError(message.str());
}

template <typename T>
T scalar(const std::string& path, const YAML::Node& node, const std::string& key) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    fail(path, node, "'" + key + "' has the wrong type");
  }
}

double number(const std::string& path, const YAML::Node& node, const std::string& key) {
  const double value = scalar<double>(path, node, key);
  if (!std::isfinite(value)) fail(path, node, "'" + key + "' is not a finite number");
  return value;
}

Eigen::Vector3d vector3(const std::string& path, const YAML::Node& node, const std::string& key) {
  if (!node.IsSequence() || node.size() != 3) fail(path, node, "'" + key + "' needs 3 numbers");
  return {number(path, node[0], key), number(path, node[1], key), number(path, node[2], key)};
}

int joint_of(const Robot& robot, const std::string& path, const YAML::Node& key_node) {
  const std::string name = scalar<std::string>(path, key_node, "joint name");
  const int index = robot.model.joint_index(name);
  if (index < 0) fail(path, key_node, "unknown joint '" + name + "'");
  return index;
}

void apply_limits(Robot& robot, const std::string& path, const YAML::Node& overrides) {
  if (!overrides) return;
  if (!overrides.IsMap()) fail(path, overrides, "'limits_override' must be a map of joints");
  for (const auto& entry : overrides) {
    const int j = joint_of(robot, path, entry.first);
    JointLimits& limits = robot.model.limits[j];
    for (const auto& item : entry.second) {
      const std::string key = scalar<std::string>(path, item.first, "limit key");
      const double value = number(path, item.second, key);
      if (key == "lower") {
        limits.position_min = value;
      } else if (key == "upper") {
        limits.position_max = value;
      } else if (key == "velocity") {
        limits.velocity_max = value;
      } else if (key == "effort") {
        limits.effort_max = value;
      } else {
        fail(path, item.first, "unknown limit key '" + key + "' (lower, upper, velocity, effort)");
      }
    }
    if (limits.position_min > limits.position_max) {
      fail(path, entry.first,
           "limits of '" + robot.model.bodies[j + 1].joint_name + "': lower is above upper");
    }
  }
}

void apply_contacts(Robot& robot, const std::string& path, const YAML::Node& contacts) {
  if (!contacts) return;
  if (!contacts.IsSequence()) fail(path, contacts, "'contacts' must be a list");
  for (const auto& node : contacts) {
    ContactSurface surface;
    if (!node["name"]) fail(path, node, "a contact has no 'name'");
    surface.name = scalar<std::string>(path, node["name"], "name");
    const std::string where = "contact '" + surface.name + "'";
    if (!node["link"]) fail(path, node, where + " has no 'link'");
    surface.link = scalar<std::string>(path, node["link"], "link");
    const int link_frame = robot.model.frame_index(surface.link);
    if (link_frame < 0) fail(path, node["link"], where + ": unknown link '" + surface.link + "'");
    const int body = robot.model.frames[link_frame].body;
    auto frame_on_link = [&](const YAML::Node& name_node) {
      const std::string name = scalar<std::string>(path, name_node, "frame");
      const int frame = robot.model.frame_index(name);
      if (frame < 0) fail(path, name_node, where + ": unknown link or frame '" + name + "'");
      if (robot.model.frames[frame].body != body) {
        fail(path, name_node,
             where + ": frame '" + name + "' is not fixed to link '" + surface.link + "'");
      }
      return frame;
    };
    surface.frame = node["frame"] ? frame_on_link(node["frame"]) : link_frame;
    if (!node["points"] || !node["points"].IsSequence() || node["points"].size() == 0) {
      fail(path, node, where + " needs a non-empty list 'points'");
    }
    for (const auto& point : node["points"]) surface.points.push_back(frame_on_link(point));
    const std::string type =
        node["type"] ? scalar<std::string>(path, node["type"], "type") : "planar";
    if (type == "planar") {
      surface.type = ContactType::planar;
    } else if (type == "point") {
      surface.type = ContactType::point;
    } else {
      fail(path, node["type"], where + ": unknown contact type '" + type + "' (planar, point)");
    }
    if (node["friction"]) {
      surface.friction = number(path, node["friction"], "friction");
      if (surface.friction <= 0.0) fail(path, node["friction"], where + ": friction must be > 0");
    }
    robot.contacts.push_back(surface);
  }
}

}  // namespace

const ContactSurface& Robot::contact(const std::string& name) const {
  for (const auto& surface : contacts) {
    if (surface.name == name) return surface;
  }
  throw ModelError(config_path + ": no contact surface named '" + name + "'");
}

Eigen::Matrix3d rpy_to_matrix(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Robot robot_from_urdf(const std::string& urdf_path, const RobotLoadOptions& options) {
  Robot robot;
  LoadOptions load;
  load.floating_base = options.floating_base.value_or(true);
  robot.model = load_urdf(urdf_path, load);
  robot.config_path = urdf_path;
  robot.half_sitting = Eigen::VectorXd::Zero(robot.model.joint_count());
  robot.servo_gains.assign(robot.model.joint_count(), ServoGains{});
  return robot;
}

Robot load_robot(const std::string& path, const RobotLoadOptions& options) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ModelError(path + ": cannot open the robot file");
  } catch (const YAML::Exception& error) {
    throw ModelError(path + ":" + std::to_string(error.mark.line + 1) +
                     ": malformed YAML: " + error.msg);
  }
  if (!root.IsMap()) fail(path, root, "the robot file must be a map");
  if (!root["urdf"]) fail(path, root, "no 'urdf' key");
  const std::filesystem::path urdf =
      std::filesystem::path(path).parent_path() / scalar<std::string>(path, root["urdf"], "urdf");

  LoadOptions load;
  load.floating_base = true;
  if (root["base"]) {
    const std::string base = scalar<std::string>(path, root["base"], "base");
    if (base != "floating" && base != "fixed")
      fail(path, root["base"], "'base' is floating or fixed");
    load.floating_base = base == "floating";
  }
  if (options.floating_base) load.floating_base = *options.floating_base;
  if (root["joint_order"]) {
    if (!root["joint_order"].IsSequence())
      fail(path, root["joint_order"], "'joint_order' must be a list");
    for (const auto& name : root["joint_order"]) {
      load.joint_order.push_back(scalar<std::string>(path, name, "joint_order"));
    }
  }

  Robot robot;
  robot.config_path = path;
  robot.model = load_urdf(urdf.string(), load);
  robot.half_sitting = Eigen::VectorXd::Zero(robot.model.joint_count());
  robot.servo_gains.assign(robot.model.joint_count(), ServoGains{});

  apply_limits(robot, path, root["limits_override"]);
  if (const auto posture = root["half_sitting"]) {
    if (!posture.IsMap()) fail(path, posture, "'half_sitting' must be a map of joints");
    for (const auto& entry : posture) {
      robot.half_sitting(joint_of(robot, path, entry.first)) =
          number(path, entry.second, "half_sitting");
    }
  }
  if (const auto base = root["half_sitting_base"]) {
    if (base["position"]) robot.half_sitting_base.p = vector3(path, base["position"], "position");
    if (base["rpy"]) {
      const Eigen::Vector3d rpy = vector3(path, base["rpy"], "rpy");
      robot.half_sitting_base.R = rpy_to_matrix(rpy(0), rpy(1), rpy(2));
    }
  }
  apply_contacts(robot, path, root["contacts"]);
  if (const auto capsules = root["capsules"]; capsules && !capsules.IsNull()) {
    if (!capsules.IsSequence()) fail(path, capsules, "'capsules' must be a list of links");
    for (const auto& link_node : capsules) {
      const std::string link = scalar<std::string>(path, link_node, "capsules");
      bool found = false;
      for (auto& shape : robot.model.shapes) {
        if (shape.link_name == link && shape.type == ShapeType::cylinder) {
          shape.type = ShapeType::capsule;
          found = true;
        }
      }
      if (!found)
        fail(path, link_node, "capsules: link '" + link + "' has no cylinder collision shape");
    }
  }
  if (const auto gains = root["servo_gains"]) {
    for (const auto& entry : gains) {
      const int j = joint_of(robot, path, entry.first);
      if (!entry.second["kp"] || !entry.second["kd"])
        fail(path, entry.second, "servo gains need kp and kd");
      robot.servo_gains[j].kp = number(path, entry.second["kp"], "kp");
      robot.servo_gains[j].kd = number(path, entry.second["kd"], "kd");
      if (robot.servo_gains[j].kp < 0.0 || robot.servo_gains[j].kd < 0.0) {
        fail(path, entry.second, "servo gains must be >= 0");
      }
    }
  }
  if (const auto excludes = root["self_collision_exclude"]) {
    for (const auto& pair : excludes) {
      if (!pair.IsSequence() || pair.size() != 2)
        fail(path, pair, "self_collision_exclude entries are [link, link]");
      const std::string a = scalar<std::string>(path, pair[0], "link");
      const std::string b = scalar<std::string>(path, pair[1], "link");
      for (const auto& [node, name] : {std::pair{pair[0], a}, std::pair{pair[1], b}}) {
        if (robot.model.frame_index(name) < 0)
          fail(path, node, "self_collision_exclude: unknown link '" + name + "'");
      }
      robot.self_collision_exclude.emplace_back(a, b);
    }
  }
  return robot;
}

}  // namespace mcpc::model
