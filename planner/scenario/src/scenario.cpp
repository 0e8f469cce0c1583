#include "mcpc/planner/scenario.hpp"
#include <limits>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>

#include <Eigen/Geometry>

#include "mcpc/model/config.hpp"
#include "mcpc/model/error.hpp"

#include "scenario_collisions.hpp"

namespace mcpc::planner {
namespace {

using model::config::Node;

// A contact point further than this from its link (its origin or its collision shapes) is a typo.
constexpr double kMaxPointDistance_m = 0.5;
// Three points span a plane when their triangle's doubled area exceeds this (m²).
constexpr double kCollinearArea_m2 = 1e-6;

std::string joined(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& name : names) list += (list.empty() ? "" : ", ") + name;
  return list;
}

std::string number(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

int joint_of(const model::Robot& robot, const Node& node, const std::string& name) {
  const int j = robot.model.joint_index(name);
  if (j < 0) {
    node.fail("unknown joint '" + name +
              "' (the robot's joints: " + joined(robot.model.joint_names()) + ")");
  }
  return j;
}

double positive(const Node& node, const std::string& what) {
  const double value = node.as<double>();
  if (!(value > 0.0)) node.fail(what + " must be > 0, got " + node.as<std::string>());
  return value;
}

double non_negative(const Node& node, const std::string& what) {
  const double value = node.as<double>();
  if (value < 0.0) node.fail(what + " must be >= 0, got " + node.as<std::string>());
  return value;
}

// An angle in radians; beyond 2π it is refused as most likely given in degrees.
double checked_angle(const Node& node, double value, const std::string& what) {
  constexpr double two_pi = 2.0 * 3.14159265358979323846;
  if (std::abs(value) > two_pi) {
    node.fail(what + " " + number(value) + " is beyond 2π: angles are in radians (degrees? " +
              number(value) + "° is " + number(value * 3.14159265358979323846 / 180.0) + " rad)");
  }
  return value;
}

// Roll, pitch, yaw (rad), each checked by checked_angle.
Eigen::Vector3d angles_rpy(const Node& rpy) {
  const Eigen::Vector3d angles = rpy.as_vector3();
  const char* names[] = {"roll", "pitch", "yaw"};
  for (int i = 0; i < 3; ++i) checked_angle(rpy, angles(i), names[i]);
  return angles;
}

Eigen::Matrix3d rotation(const std::optional<Node>& rpy) {
  if (!rpy) return Eigen::Matrix3d::Identity();
  const Eigen::Vector3d angles = angles_rpy(*rpy);
  return model::rpy_to_matrix(angles(0), angles(1), angles(2));
}

// Whether some three of the points span a plane.
bool spans_plane(const std::vector<Eigen::Vector3d>& points) {
  for (std::size_t a = 0; a < points.size(); ++a) {
    for (std::size_t b = a + 1; b < points.size(); ++b) {
      for (std::size_t c = b + 1; c < points.size(); ++c) {
        if ((points[b] - points[a]).cross(points[c] - points[a]).norm() > kCollinearArea_m2) {
          return true;
        }
      }
    }
  }
  return false;
}

// Radius of a sphere about the shape's centre that contains it.
double bounding_radius(const model::CollisionShape& shape) {
  switch (shape.type) {
    case model::ShapeType::box:
      return 0.5 * shape.size.norm();
    case model::ShapeType::sphere:
      return shape.size(0);
    case model::ShapeType::cylinder:
      return std::hypot(shape.size(0), 0.5 * shape.size(1));
    case model::ShapeType::capsule:
      return shape.size(0) + 0.5 * shape.size(1);
  }
  return 0.0;
}

// Distance from a point in body coordinates to the body: to the nearest of the link's origin and
// the bounding spheres of the body's collision shapes.
double distance_to_body(const model::Model& model, int body, const Eigen::Vector3d& link_origin,
                        const Eigen::Vector3d& body_p) {
  double distance = (body_p - link_origin).norm();
  for (const auto& shape : model.shapes) {
    if (shape.body != body) continue;
    distance = std::min(
        distance, std::max(0.0, (body_p - shape.body_p_shape).norm() - bounding_radius(shape)));
  }
  return distance;
}

// Position of frame `point` in the frame `frame` of the same body.
Eigen::Vector3d in_frame(const model::Model& model, int frame, int point) {
  const model::Frame& f = model.frames[frame];
  const model::Frame& p = model.frames[point];
  return f.body_R_frame.transpose() * (p.body_p_frame - f.body_p_frame);
}

int add_frame(model::Robot& robot, const Node& node, const std::string& name, int body,
              const Eigen::Matrix3d& body_R, const Eigen::Vector3d& body_p) {
  if (robot.model.frame_index(name) >= 0) {
    node.fail("the frame '" + name + "' this contact would add exists already in the model");
  }
  model::Frame frame;
  frame.name = name;
  frame.body = body;
  frame.body_R_frame = body_R;
  frame.body_p_frame = body_p;
  robot.model.frames.push_back(frame);
  return static_cast<int>(robot.model.frames.size()) - 1;
}

// A contact body defined in the scenario: link, points in the link frame, optional frame pose.
ContactBody define_contact(model::Robot& robot, const Node& node, const std::string& name) {
  node.expect_keys({"name", "link", "points", "frame", "type", "friction", "max_normal_force",
                    "min_normal_force"});
  ContactBody contact;
  contact.name = name;
  const Node link_node = node.require("link");
  contact.link = link_node.as<std::string>();
  const int link_frame = robot.model.frame_index(contact.link);
  if (link_frame < 0) link_node.fail("unknown link '" + contact.link + "'");
  const model::Frame link = robot.model.frames[link_frame];
  const Node points = node.require("points");
  if (points.size() == 0) points.fail("expected a non-empty list of points [x, y, z] (m)");
  std::vector<Eigen::Vector3d> link_points;
  for (const Node& point : points.items()) {
    const Eigen::Vector3d link_p = point.as_vector3();
    const Eigen::Vector3d body_p = link.body_R_frame * link_p + link.body_p_frame;
    const double distance = distance_to_body(robot.model, link.body, link.body_p_frame, body_p);
    if (distance > kMaxPointDistance_m) {
      std::ostringstream what;
      what << "contact point off its body: " << distance << " m from link '" << contact.link
           << "' and its collision shapes (at most " << kMaxPointDistance_m
           << " m; points are in the link frame)";
      point.fail(what.str());
    }
    link_points.push_back(link_p);
  }
  // The contact body's frame: given, or at the points' centroid with the link's orientation.
  Eigen::Matrix3d link_R_frame = Eigen::Matrix3d::Identity();
  Eigen::Vector3d link_p_frame = Eigen::Vector3d::Zero();
  if (const auto frame = node.optional("frame")) {
    frame->expect_keys({"position", "rpy"});
    link_p_frame = frame->require("position").as_vector3();
    link_R_frame = rotation(frame->optional("rpy"));
  } else {
    for (const auto& p : link_points) link_p_frame += p / static_cast<double>(link_points.size());
  }
  contact.frame = add_frame(robot, node, name, link.body, link.body_R_frame * link_R_frame,
                            link.body_R_frame * link_p_frame + link.body_p_frame);
  for (std::size_t k = 0; k < link_points.size(); ++k) {
    contact.points.push_back(add_frame(robot, points[k], name + "_" + std::to_string(k), link.body,
                                       link.body_R_frame,
                                       link.body_R_frame * link_points[k] + link.body_p_frame));
  }
  const std::string type =
      node.get<std::string>("type", link_points.size() >= 3 ? "planar" : "point");
  if (type != "planar" && type != "point") {
    node.require("type").fail("unknown contact type '" + type + "', expected planar or point");
  }
  contact.planar = type == "planar";
  if (contact.planar && !spans_plane(link_points)) {
    (node.has("type") ? node.require("type") : points)
        .fail("a planar contact needs at least 3 non-collinear points");
  }
  return contact;
}

ContactBody read_contact(model::Robot& robot, const Node& node) {
  const bool by_name = node.is_scalar();
  const Node name_node = by_name ? node : node.require("name");
  const std::string name = name_node.as<std::string>();
  ContactBody contact;
  if (!by_name && node.has("link")) {
    for (const auto& surface : robot.contacts) {
      if (surface.name == name) {
        name_node.fail("'" + name +
                       "' is a contact of the robot: leave out 'link' and 'points' to use it, "
                       "or give the new contact another name");
      }
    }
    contact = define_contact(robot, node, name);
  } else {
    if (!by_name) {
      node.expect_keys({"name", "friction", "max_normal_force", "min_normal_force"});
    }
    const model::ContactSurface* surface = nullptr;
    std::vector<std::string> names;
    for (const auto& candidate : robot.contacts) {
      if (candidate.name == name) surface = &candidate;
      names.push_back(candidate.name);
    }
    if (surface == nullptr) {
      name_node.fail("unknown contact body '" + name + "' (the robot's: " + joined(names) +
                     "; or define one with 'link' and 'points')");
    }
    contact.name = name;
    contact.link = surface->link;
    contact.frame = surface->frame;
    contact.points = surface->points;
    contact.planar = surface->type == model::ContactType::planar;
    contact.friction = surface->friction;
  }
  if (by_name) return contact;
  if (const auto friction = node.optional("friction")) {
    contact.friction = positive(*friction, "friction");
  }
  if (const auto force = node.optional("max_normal_force")) {
    contact.max_normal_force_N = positive(*force, "max_normal_force");
  }
  if (const auto force = node.optional("min_normal_force")) {
    contact.min_normal_force_N = non_negative(*force, "min_normal_force");
  }
  if (contact.min_normal_force_N > contact.max_normal_force_N) {
    node.fail("min_normal_force is above max_normal_force");
  }
  return contact;
}

Obstacle read_obstacle(const Node& node) {
  Obstacle obstacle;
  obstacle.name = node.require("name").as<std::string>();
  const Node type = node.require("type");
  const std::string kind = type.as<std::string>();
  if (kind == "box") {
    node.expect_keys({"name", "type", "size", "position", "rpy"});
    obstacle.type = ObstacleType::box;
    const Node size = node.require("size");
    obstacle.size = size.as_vector3();
    if (!(obstacle.size.minCoeff() > 0.0)) size.fail("a box's extents must be > 0 (m)");
  } else if (kind == "cylinder") {
    node.expect_keys({"name", "type", "radius", "length", "position", "rpy"});
    obstacle.type = ObstacleType::cylinder;
    obstacle.size = {positive(node.require("radius"), "radius"),
                     positive(node.require("length"), "length"), 0.0};
  } else if (kind == "plane") {
    node.expect_keys({"name", "type", "position", "rpy"});
    obstacle.type = ObstacleType::plane;
  } else {
    type.fail("unknown obstacle type '" + kind + "', expected box, cylinder or plane");
  }
  if (const auto position = node.optional("position")) obstacle.p_world = position->as_vector3();
  obstacle.R_world = rotation(node.optional("rpy"));
  return obstacle;
}

SolverOption solver_option(const Node& node) {
  const std::string text = node.as<std::string>();
  if (node.yaml().Tag() != "!") {  // a plain scalar; a quoted one stays a string
    int integer = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), integer);
    if (error == std::errc() && end == text.data() + text.size()) return integer;
    try {
      return node.as<double>();
    } catch (const model::ConfigError&) {
    }
  }
  return text;
}

// How deep a point lies inside an obstacle (m; ≤ 0: outside or on its surface). A plane's inside
// is below it (local z < 0).
double penetration_depth(const Obstacle& obstacle, const Eigen::Vector3d& p_world) {
  const Eigen::Vector3d local = obstacle.R_world.transpose() * (p_world - obstacle.p_world);
  switch (obstacle.type) {
    case ObstacleType::plane:
      return -local.z();
    case ObstacleType::box:
      return (0.5 * obstacle.size - local.cwiseAbs()).minCoeff();
    case ObstacleType::cylinder:
      return std::min(obstacle.size(0) - local.head<2>().norm(),
                      0.5 * obstacle.size(1) - std::abs(local.z()));
  }
  return 0.0;
}

// Pose of placement p's contact points in the world, at its target.
std::vector<Eigen::Vector3d> world_points(const Scenario& scenario, const Placement& placement) {
  const ContactBody& body = scenario.contacts[placement.body];
  const Eigen::Matrix3d R =
      model::rpy_to_matrix(placement.target(roll), placement.target(pitch), placement.target(yaw));
  const Eigen::Vector3d p = placement.target.head<3>();
  std::vector<Eigen::Vector3d> points;
  for (const int point : body.points) {
    points.push_back(R * in_frame(scenario.robot.model, body.frame, point) + p);
  }
  return points;
}

// `final_posture`: half_sitting, initial, or a map of joint values (rad) imposed at the end; the
// joints it does not name keep only the final-posture cost toward the initial posture.
void read_final_posture(const Node& root, Scenario& scenario) {
  const model::Robot& robot = scenario.robot;
  const int n = robot.model.joint_count();
  scenario.final_joints = scenario.initial_joints;
  scenario.final_imposed.assign(static_cast<std::size_t>(n), false);
  const auto posture = root.optional("final_posture");
  if (!posture) return;
  auto impose = [&](int j, double q, const Node& where) {
    const model::JointLimits& limit = robot.model.limits[static_cast<std::size_t>(j)];
    const std::string& joint = robot.model.bodies[static_cast<std::size_t>(j + 1)].joint_name;
    if (scenario.locked[static_cast<std::size_t>(j)]) {
      if (std::abs(q - scenario.initial_joints(j)) > kFinalPostureTolerance_rad)
        where.fail("final_posture puts the locked joint " + joint + " at " + number(q) +
                   " rad, but it is held at " + number(scenario.initial_joints(j)));
      return;
    }
    if (q < limit.position_min || q > limit.position_max)
      where.fail("final_posture puts " + joint + " at " + number(q) + " rad, outside its limits [" +
                 number(limit.position_min) + ", " + number(limit.position_max) + "]");
    scenario.final_joints(j) = q;
    scenario.final_imposed[static_cast<std::size_t>(j)] = true;
  };
  if (posture->is_scalar()) {
    const std::string name = posture->as<std::string>();
    if (name != "half_sitting" && name != "initial")
      posture->fail("unknown final posture '" + name +
                    "', expected half_sitting, initial or a map of joint values (rad)");
    for (int j = 0; j < n; ++j)
      if (!scenario.locked[static_cast<std::size_t>(j)])
        impose(j, name == "initial" ? scenario.initial_joints(j) : robot.half_sitting(j), *posture);
    return;
  }
  for (const auto& [joint, value] : posture->entries())
    impose(joint_of(robot, value, joint), value.as<double>(), value);
}

Scenario read(const Node& root, const std::string& text, const std::string& file) {
  root.expect_keys({"name",
                    "description",
                    "robot",
                    "initial_posture",
                    "locked_joints",
                    "limits",
                    "contacts",
                    "environment",
                    "placements",
                    "phases",
                    "cost",
                    "tolerances",
                    "swing_clearance",
                    "max_swing_height",
                    "final_posture",
                    "discretisation",
                    "taylor_order",
                    "hessian",
                    "ipopt",
                    "collisions"});
  Scenario scenario;
  scenario.file = file;
  scenario.text = text;
  scenario.name = root.get<std::string>("name", std::filesystem::path(file).stem().string());

  // The robot, relative to the scenario file.
  const Node robot_node = root.require("robot");
  const std::string robot_name = robot_node.as<std::string>();
  const std::filesystem::path robot_path = std::filesystem::path(file).parent_path() / robot_name;
  std::error_code missing;
  if (!std::filesystem::exists(robot_path, missing)) {
    robot_node.fail("the robot '" + robot_name + "' resolves to " +
                    std::filesystem::absolute(robot_path).lexically_normal().string() +
                    ", no such file: a relative robot path is resolved against the scenario "
                    "file's directory (" +
                    file + ")");
  }
  try {
    scenario.robot = model::load_robot(robot_path.string());
  } catch (const model::ModelError& error) {
    robot_node.fail(std::string("cannot load the robot: ") + error.what());
  }
  model::Robot& robot = scenario.robot;
  const int n = robot.model.joint_count();

  // Initial posture: half-sitting, or joint values over it.
  scenario.initial_joints = robot.half_sitting;
  std::vector<bool> given(n, false);
  if (const auto posture = root.optional("initial_posture")) {
    if (posture->is_scalar()) {
      const std::string name = posture->as<std::string>();
      if (name != "half_sitting") {
        posture->fail("unknown posture '" + name +
                      "', expected half_sitting or a map of joint values (rad) over it");
      }
    } else {
      for (const auto& [joint, value] : posture->entries()) {
        const int j = joint_of(robot, value, joint);
        scenario.initial_joints(j) = checked_angle(value, value.as<double>(), joint);
        given[j] = true;
      }
    }
  }

  // Limit overrides; lower == upper locks the joint at that value.
  scenario.locked.assign(n, false);
  if (const auto limits = root.optional("limits")) {
    for (const auto& [joint, entry] : limits->entries()) {
      const int j = joint_of(robot, entry, joint);
      entry.expect_keys({"lower", "upper", "velocity", "effort"});
      model::JointLimits& limit = robot.model.limits[j];
      limit.position_min = entry.get<double>("lower", limit.position_min);
      limit.position_max = entry.get<double>("upper", limit.position_max);
      if (const auto v = entry.optional("velocity")) limit.velocity_max = positive(*v, "velocity");
      if (const auto e = entry.optional("effort")) limit.effort_max = positive(*e, "effort");
      if (limit.position_min > limit.position_max) {
        entry.fail("lower is above upper, expected lower <= upper (lower == upper locks it)");
      }
      if (limit.position_min == limit.position_max) {
        scenario.locked[j] = true;
        if (given[j] && scenario.initial_joints(j) != limit.position_min) {
          entry.fail("locked at " + number(limit.position_min) + " but initial_posture gives " +
                     number(scenario.initial_joints(j)));
        }
        scenario.initial_joints(j) = limit.position_min;
      }
    }
  }
  for (int j = 0; j < n; ++j) {
    const model::JointLimits& limit = robot.model.limits[j];
    const double q = scenario.initial_joints(j);
    if (q < limit.position_min || q > limit.position_max) {
      std::ostringstream what;
      what << "the initial posture puts " << robot.model.bodies[j + 1].joint_name << " at " << q
           << " rad, outside its limits [" << limit.position_min << ", " << limit.position_max
           << "]";
      (root.optional("initial_posture") ? *root.optional("initial_posture") : root)
          .fail(what.str());
    }
  }
  // Locked joints: held at the initial value (their position limits become that value).
  if (const auto locked = root.optional("locked_joints")) {
    for (const Node& item : locked->items()) {
      const int j = joint_of(robot, item, item.as<std::string>());
      scenario.locked[j] = true;
      robot.model.limits[j].position_min = scenario.initial_joints(j);
      robot.model.limits[j].position_max = scenario.initial_joints(j);
    }
  }

  // Contact bodies.
  const Node contacts = root.require("contacts");
  for (const Node& item : contacts.items()) {
    ContactBody contact = read_contact(robot, item);
    for (const auto& other : scenario.contacts) {
      if (other.name == contact.name)
        item.fail("the contact '" + contact.name + "' is given twice");
    }
    scenario.contacts.push_back(std::move(contact));
  }
  if (scenario.contacts.empty()) contacts.fail("expected at least one contact body");

  if (const auto environment = root.optional("environment")) {
    for (const Node& item : environment->items()) scenario.obstacles.push_back(read_obstacle(item));
  }

  // Placements.
  std::vector<Node> placement_nodes;
  for (const Node& item : root.require("placements").items()) {
    item.expect_keys({"name", "body", "position", "rpy", "kappa", "bounds", "friction"});
    Placement placement;
    placement.name = item.require("name").as<std::string>();
    for (const auto& other : scenario.placements) {
      if (other.name == placement.name) {
        item.require("name").fail("the placement '" + placement.name + "' is given twice");
      }
    }
    const Node body = item.require("body");
    const std::string body_name = body.as<std::string>();
    placement.body = -1;
    std::vector<std::string> names;
    for (std::size_t c = 0; c < scenario.contacts.size(); ++c) {
      if (scenario.contacts[c].name == body_name) placement.body = static_cast<int>(c);
      names.push_back(scenario.contacts[c].name);
    }
    if (placement.body < 0) {
      body.fail("unknown contact body '" + body_name +
                "' (the scenario's contacts: " + joined(names) + ")");
    }
    placement.target.head<3>() = item.require("position").as_vector3();
    if (const auto rpy = item.optional("rpy")) placement.target.tail<3>() = angles_rpy(*rpy);
    if (const auto kappa = item.optional("kappa")) {
      if (!kappa->is_sequence() || kappa->size() != 6) {
        kappa->fail("expected a κ mask of 6 entries of 0 or 1 (x, y, z, roll, pitch, yaw), got " +
                    (kappa->is_sequence() ? "a list of " + std::to_string(kappa->size())
                                          : std::string("no list")));
      }
      for (std::size_t i = 0; i < 6; ++i) {
        const Node entry = (*kappa)[i];
        const int value = entry.as<int>();
        if (value != 0 && value != 1) entry.fail("a κ entry is 0 (free) or 1 (imposed)");
        placement.kappa[i] = value == 1;
      }
    }
    if (const auto bounds = item.optional("bounds")) {
      // Ranges of free components: {x: [min, max], …}, absolute (world frame, as the target).
      static const char* const kComponents[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
      bounds->expect_keys({"x", "y", "z", "roll", "pitch", "yaw"});
      for (int c = 0; c < 6; ++c) {
        const auto range = bounds->optional(kComponents[c]);
        if (!range) continue;
        if (placement.kappa[static_cast<std::size_t>(c)])
          range->fail(std::string("bounds on ") + kComponents[c] +
                      ", an imposed component (κ = 1): only free components have a range");
        if (!range->is_sequence() || range->size() != 2) range->fail("expected a range [min, max]");
        const double lo = (*range)[0].as<double>(), hi = (*range)[1].as<double>();
        if (!(lo <= hi))
          range->fail("an empty range: min " + number(lo) + " is above max " + number(hi));
        const double initial = placement.target(c);
        if (initial < lo || initial > hi)
          range->fail("the placement's initial " + std::string(kComponents[c]) + " " +
                      number(initial) + " lies outside its range");
        placement.free_lower(c) = lo;
        placement.free_upper(c) = hi;
      }
    }
    placement.friction = scenario.contacts[placement.body].friction;
    if (const auto friction = item.optional("friction")) {
      placement.friction = positive(*friction, "friction");
    }
    placement.first_phase = -1;
    placement.last_phase = -1;
    scenario.placements.push_back(placement);
    placement_nodes.push_back(item);
  }

  // Phases.
  const Node phases = root.require("phases");
  if (phases.size() == 0) phases.fail("expected at least one phase");
  for (const Node& item : phases.items()) {
    item.expect_keys({"placements", "duration"});
    const int k = static_cast<int>(scenario.phases.size());
    Phase phase;
    const Node list = item.require("placements");
    for (const Node& entry : list.items()) {
      const std::string name = entry.as<std::string>();
      int index = -1;
      std::vector<std::string> names;
      for (std::size_t p = 0; p < scenario.placements.size(); ++p) {
        if (scenario.placements[p].name == name) index = static_cast<int>(p);
        names.push_back(scenario.placements[p].name);
      }
      if (index < 0) {
        entry.fail("unknown placement '" + name + "' (the scenario's: " + joined(names) + ")");
      }
      for (const int other : phase.placements) {
        if (other == index) entry.fail("the placement '" + name + "' is listed twice");
        if (scenario.placements[other].body == scenario.placements[index].body) {
          entry.fail("the placements '" + scenario.placements[other].name + "' and '" + name +
                     "' put the same body '" +
                     scenario.contacts[scenario.placements[index].body].name +
                     "' in two places at once");
        }
      }
      Placement& placement = scenario.placements[index];
      if (placement.first_phase < 0) {
        placement.first_phase = k;
      } else if (placement.last_phase != k - 1) {
        entry.fail("the placement '" + name + "' is active in phases " +
                   std::to_string(placement.first_phase) + ".." +
                   std::to_string(placement.last_phase) +
                   " and again here, expected one run of "
                   "consecutive phases (a new stay of the body is a new placement)");
      }
      placement.last_phase = k;
      phase.placements.push_back(index);
    }
    // Support: an active planar contact, or at least 3 non-collinear points overall.
    bool planar = false;
    std::vector<Eigen::Vector3d> points;
    for (const int p : phase.placements) {
      planar = planar || scenario.contacts[scenario.placements[p].body].planar;
      for (const auto& point : world_points(scenario, scenario.placements[p])) {
        points.push_back(point);
      }
    }
    if (!planar && !spans_plane(points)) {
      list.fail(
          "a phase with no support: expected a planar contact or at least 3 non-collinear "
          "contact points among its placements");
    }
    if (const auto duration = item.optional("duration")) {
      duration->expect_keys({"min", "max", "initial"});
      if (const auto min = duration->optional("min")) {
        phase.duration_min_s = positive(*min, "min");
      }
      if (const auto max = duration->optional("max")) phase.duration_max_s = max->as<double>();
      if (phase.duration_min_s > phase.duration_max_s) {
        duration->fail("an empty duration range: min " + number(phase.duration_min_s) +
                       " s is above max " + number(phase.duration_max_s) + " s");
      }
      phase.duration_initial_s =
          std::clamp(phase.duration_initial_s, phase.duration_min_s, phase.duration_max_s);
      if (const auto initial = duration->optional("initial")) {
        phase.duration_initial_s = initial->as<double>();
        if (phase.duration_initial_s < phase.duration_min_s ||
            phase.duration_initial_s > phase.duration_max_s) {
          initial->fail("the initial duration is outside [min, max] = [" +
                        number(phase.duration_min_s) + ", " + number(phase.duration_max_s) + "] s");
        }
      }
    }
    scenario.phases.push_back(phase);
  }
  for (std::size_t p = 0; p < scenario.placements.size(); ++p) {
    if (scenario.placements[p].first_phase < 0) {
      placement_nodes[p].fail("the placement '" + scenario.placements[p].name +
                              "' is active in no phase");
    }
  }

  if (const auto cost = root.optional("cost")) {
    cost->expect_keys({"torque", "jerk", "time", "posture", "final_posture"});
    if (const auto a = cost->optional("torque")) scenario.cost.torque = non_negative(*a, "torque");
    if (const auto b = cost->optional("jerk")) scenario.cost.jerk = non_negative(*b, "jerk");
    if (const auto c = cost->optional("time")) scenario.cost.time = non_negative(*c, "time");
    if (const auto p = cost->optional("posture"))
      scenario.cost.posture = non_negative(*p, "posture");
    if (const auto f = cost->optional("final_posture"))
      scenario.cost.final_posture = non_negative(*f, "final_posture");
  }
  read_final_posture(root, scenario);
  if (const auto tolerances = root.optional("tolerances")) {
    tolerances->expect_keys({"position", "orientation"});
    if (const auto p = tolerances->optional("position")) {
      scenario.position_tolerance_m = positive(*p, "position");
    }
    if (const auto o = tolerances->optional("orientation")) {
      scenario.orientation_tolerance_rad = positive(*o, "orientation");
    }
  }
  // A placement's contact points at its target must not lie inside an obstacle (a contact rests
  // on a surface): deeper than the position tolerance is refused, naming both.
  for (std::size_t p = 0; p < scenario.placements.size(); ++p) {
    const std::vector<Eigen::Vector3d> points = world_points(scenario, scenario.placements[p]);
    for (std::size_t o = 0; o < scenario.obstacles.size(); ++o) {
      for (std::size_t k = 0; k < points.size(); ++k) {
        const double depth = penetration_depth(scenario.obstacles[o], points[k]);
        if (depth > scenario.position_tolerance_m) {
          std::ostringstream what;
          what << "the placement '" << scenario.placements[p].name << "' puts its contact point "
               << k << " at (" << points[k].x() << ", " << points[k].y() << ", " << points[k].z()
               << ") m, " << depth << " m inside the obstacle '" << scenario.obstacles[o].name
               << "' (environment[" << o << "]): a contact rests on a surface, not in it";
          placement_nodes[p].fail(what.str());
        }
      }
    }
  }
  if (const auto clearance = root.optional("swing_clearance")) {
    scenario.swing_clearance_m = non_negative(*clearance, "swing_clearance");
  }
  if (const auto height = root.optional("max_swing_height")) {
    scenario.max_swing_height_m = positive(*height, "max_swing_height");
  }
  if (scenario.max_swing_height_m < scenario.swing_clearance_m) {
    (root.optional("max_swing_height") ? *root.optional("max_swing_height") : root)
        .fail("max_swing_height " + number(scenario.max_swing_height_m) +
              " m is below swing_clearance " + number(scenario.swing_clearance_m) +
              " m, expected max_swing_height >= swing_clearance");
  }
  if (const auto discretisation = root.optional("discretisation")) {
    const std::string value = discretisation->as<std::string>();
    if (value == "taylor") {
      scenario.discretisation = Discretisation::taylor;
    } else if (value == "grid") {
      scenario.discretisation = Discretisation::grid;
    } else {
      discretisation->fail("unknown discretisation '" + value + "', expected taylor or grid");
    }
  }
  if (const auto hessian = root.optional("hessian")) {
    const std::string value = hessian->as<std::string>();
    if (value == "limited-memory") {
      scenario.hessian = Hessian::limited_memory;
    } else if (value == "gauss-newton") {
      scenario.hessian = Hessian::gauss_newton;
    } else if (value == "partitioned-quasi-newton") {
      scenario.hessian = Hessian::partitioned_quasi_newton;
    } else if (value == "finite-difference" || value == "finite-difference-constraints") {
      hessian->fail(
          "hessian " + value +
          " is a measurement tool (tens to hundreds of Jacobian evaluations per iteration), not "
          "a scenario's Hessian: use `mcpc plan --hessian " +
          value + "`");
    } else {
      hessian->fail("unknown hessian '" + value +
                    "', expected limited-memory, gauss-newton or partitioned-quasi-newton");
    }
  }
  if (const auto order = root.optional("taylor_order")) {
    scenario.taylor_order = order->as<int>();
    if (std::find(kTaylorOrders.begin(), kTaylorOrders.end(), scenario.taylor_order) ==
        kTaylorOrders.end()) {
      std::string orders;
      for (const int o : kTaylorOrders) orders += (orders.empty() ? "" : ", ") + std::to_string(o);
      order->fail("taylor_order " + std::to_string(scenario.taylor_order) +
                  " is not compiled, expected one of " + orders);
    }
  }
  read_collisions(root.optional("collisions"), scenario);
  if (const auto ipopt = root.optional("ipopt")) {
    for (const auto& [key, value] : ipopt->entries()) {
      // Its Hessian comes from the problem (MotionProblem::hessian): chosen with `hessian`.
      if (key == "hessian_approximation")
        value.fail(
            "set the Hessian with the scenario's `hessian` (limited-memory or "
            "gauss-newton), not with ipopt.hessian_approximation");
      // The KKT systems' solver is mcpc's (or MUMPS): SolveSettings::linear_solver.
      if (key == "linear_solver" || key == "linear_system_scaling")
        value.fail(
            "the KKT systems' solver is chosen with `mcpc plan --linear-solver` "
            "(condensed or mumps), not with ipopt." +
            key);
      scenario.solver_options.emplace_back(key, solver_option(value));
    }
  }
  return scenario;
}

}  // namespace

const char* hessian_name(Hessian hessian) {
  switch (hessian) {
    case Hessian::limited_memory:
      return "limited-memory";
    case Hessian::gauss_newton:
      return "gauss-newton";
    case Hessian::partitioned_quasi_newton:
      return "partitioned-quasi-newton";
    case Hessian::finite_difference:
      return "finite-difference";
    case Hessian::finite_difference_constraints:
      return "finite-difference-constraints";
  }
  return "?";
}

bool Scenario::active(int placement, int phase) const {
  const Placement& p = placements[placement];
  return p.first_phase <= phase && phase <= p.last_phase;
}

bool Scenario::made_at_start(int placement, int phase) const {
  if (!active(placement, phase)) return false;
  if (phase > 0) return !active(placement, phase - 1);
  if (!cut.active || cut.elapsed_s > 0.0) return false;
  return std::find(cut.before.begin(), cut.before.end(), placement) == cut.before.end();
}

bool Scenario::broken_at_end(int placement, int phase) const {
  return active(placement, phase) && phase + 1 < static_cast<int>(phases.size()) &&
         !active(placement, phase + 1);
}

int Scenario::placement_before(int body, int phase) const {
  if (phase > 0) {
    for (const int p : phases[static_cast<std::size_t>(phase - 1)].placements)
      if (placements[static_cast<std::size_t>(p)].body == body) return p;
    return -1;
  }
  for (const int p : cut.before)
    if (placements[static_cast<std::size_t>(p)].body == body) return p;
  return -1;
}

int Scenario::placement_after(int body, int phase) const {
  if (phase + 1 >= static_cast<int>(phases.size())) return -1;
  for (const int p : phases[static_cast<std::size_t>(phase + 1)].placements)
    if (placements[static_cast<std::size_t>(p)].body == body) return p;
  return -1;
}

Scenario load_scenario(const std::string& path) {
  const std::string text = model::config::read_text_file(path);
  return load_scenario_text(text, path);
}

Scenario load_scenario_text(const std::string& text, const std::string& file) {
  return read(Node::load_text(text, file), text, file);
}

double Scenario::ground_height(const Eigen::Vector3d& p_world) const {
  bool any_plane = false;
  double ground = -std::numeric_limits<double>::infinity();
  for (const Obstacle& obstacle : obstacles) {
    if (obstacle.type == ObstacleType::plane) {
      if (std::abs(obstacle.R_world(2, 2)) < 1.0 - 1e-9) continue;  // not horizontal
      any_plane = true;
      ground = std::max(ground, obstacle.p_world.z());
    } else if (obstacle.type == ObstacleType::box) {
      const Eigen::Vector3d local = obstacle.R_world.transpose() * (p_world - obstacle.p_world);
      if (std::abs(local.x()) > 0.5 * obstacle.size.x() ||
          std::abs(local.y()) > 0.5 * obstacle.size.y())
        continue;
      double half_height = 0.0;
      for (int i = 0; i < 3; ++i)
        half_height += 0.5 * std::abs(obstacle.R_world(2, i)) * obstacle.size(i);
      if (p_world.z() <= obstacle.p_world.z() - half_height) continue;  // a table over the point
      ground = std::max(ground, obstacle.p_world.z() + half_height);
    }
  }
  if (!any_plane) ground = std::max(ground, 0.0);
  return ground;
}

}  // namespace mcpc::planner
