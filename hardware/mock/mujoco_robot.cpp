#include "mcpc/hardware/mock/mujoco_robot.hpp"

#include <mujoco/mujoco.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "mcpc/model/config.hpp"
#include "mcpc/model/mjcf.hpp"

namespace mcpc::hardware::mock {
namespace {

namespace fs = std::filesystem;

// Crane: a soft harness on the base (N/m, N·s/m, N·m/rad, N·m·s/rad). 58 kg sags about 3 cm.
constexpr double crane_k = 20'000.0;
constexpr double crane_c = 3'000.0;
constexpr double crane_kr = 3'000.0;
constexpr double crane_cr = 300.0;

constexpr double gravity_z = -9.81;

// The world's obstacles as static MuJoCo geoms that collide with the robot.
std::string obstacles_mjcf(const World& world, const std::string& friction) {
  std::string xml;
  for (const WorldObstacle& o : world.obstacles) {
    const auto& p = o.position_m;
    const auto& q = o.orientation_wxyz;
    std::string size;
    if (o.type == WorldObstacle::Type::box) {
      if (!(o.size[0] > 0.0 && o.size[1] > 0.0 && o.size[2] > 0.0)) {
        throw std::runtime_error(world.source + ": obstacle '" + o.name +
                                 "': a box needs three positive extents");
      }
      size = std::to_string(o.size[0] / 2) + " " + std::to_string(o.size[1] / 2) + " " +
             std::to_string(o.size[2] / 2);
    } else {
      if (!(o.size[0] > 0.0 && o.size[1] > 0.0)) {
        throw std::runtime_error(world.source + ": obstacle '" + o.name +
                                 "': a cylinder needs a positive radius and length");
      }
      size = std::to_string(o.size[0]) + " " + std::to_string(o.size[1] / 2);
    }
    xml += "    <geom name=\"obstacle_" + o.name + "\" type=\"" +
           (o.type == WorldObstacle::Type::box ? "box" : "cylinder") + "\" size=\"" + size +
           "\" pos=\"" + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " +
           std::to_string(p[2]) + "\" quat=\"" + std::to_string(q[0]) + " " + std::to_string(q[1]) +
           " " + std::to_string(q[2]) + " " + std::to_string(q[3]) +
           "\" contype=\"1\" conaffinity=\"1\" friction=\"" + friction + "\"/>\n";
  }
  return xml;
}

std::string resolve(const fs::path& base, const std::string& path) {
  if (path.empty()) return path;
  const fs::path p(path);
  return p.is_absolute() ? p.string() : (base / p).lexically_normal().string();
}

}  // namespace

MockOptions load_mock_options(const std::string& path) {
  const model::config::Node root = model::config::Node::load_file(path);
  root.expect_keys({"robot", "servo_map", "rate_hz", "physics_rate_hz", "realtime",
                    "floor_friction", "obstacles_mjcf", "crane", "crane_release_after_s",
                    "crane_lower_s", "fall_height_m", "fall_tilt_rad", "unplanned_contact_force_n",
                    "unplanned_contact_grace_s", "imu_link", "sensor_noise"});
  const fs::path dir = fs::path(path).parent_path();
  MockOptions o;
  o.source = path;
  o.robot_yaml = resolve(dir, root.require("robot").as<std::string>());
  o.servo_map = resolve(dir, root.require("servo_map").as<std::string>());
  o.rate_hz = root.get("rate_hz", o.rate_hz);
  o.physics_rate_hz = root.get("physics_rate_hz", o.physics_rate_hz);
  o.realtime = root.get("realtime", o.realtime);
  o.floor_friction = root.get("floor_friction", o.floor_friction);
  o.extra_worldbody = root.get("obstacles_mjcf", std::string());
  o.crane = root.get("crane", o.crane);
  o.crane_release_after_s = root.get("crane_release_after_s", o.crane_release_after_s);
  o.crane_lower_s = root.get("crane_lower_s", o.crane_lower_s);
  o.fall_height_m = root.get("fall_height_m", o.fall_height_m);
  o.fall_tilt_rad = root.get("fall_tilt_rad", o.fall_tilt_rad);
  o.unplanned_contact_force_n = root.get("unplanned_contact_force_n", o.unplanned_contact_force_n);
  o.unplanned_contact_grace_s = root.get("unplanned_contact_grace_s", o.unplanned_contact_grace_s);
  o.imu_link = root.get("imu_link", o.imu_link);
  if (const auto noise = root.optional("sensor_noise")) {
    noise->expect_keys({"enabled", "seed", "gyro_rad_s", "gyro_bias_rad_s", "accel_m_s2", "force_n",
                        "torque_nm", "encoder_rad"});
    SensorNoise& n = o.noise;
    n.enabled = noise->get("enabled", n.enabled);
    const int seed = noise->get("seed", static_cast<int>(n.seed));
    if (seed < 0) noise->require("seed").fail("must be >= 0");
    n.seed = static_cast<std::uint64_t>(seed);
    n.gyro_rad_s = noise->get("gyro_rad_s", n.gyro_rad_s);
    if (const auto bias = noise->optional("gyro_bias_rad_s")) {
      const std::vector<double> b = bias->as_doubles(3);
      n.gyro_bias_rad_s = {b[0], b[1], b[2]};
    }
    n.accel_m_s2 = noise->get("accel_m_s2", n.accel_m_s2);
    n.force_n = noise->get("force_n", n.force_n);
    n.torque_nm = noise->get("torque_nm", n.torque_nm);
    n.encoder_rad = noise->get("encoder_rad", n.encoder_rad);
    for (const double sigma : {n.gyro_rad_s, n.accel_m_s2, n.force_n, n.torque_nm, n.encoder_rad}) {
      if (!(sigma >= 0.0)) noise->fail("noise standard deviations must be >= 0");
    }
  }
  const double ratio = o.physics_rate_hz / o.rate_hz;
  if (!(o.rate_hz > 0.0) || !(o.physics_rate_hz >= o.rate_hz) ||
      std::abs(ratio - std::round(ratio)) > 1e-9) {
    root.require("physics_rate_hz").fail("must be a whole multiple of rate_hz (both > 0)");
  }
  return o;
}

MujocoRobot::MujocoRobot(const MockOptions& options)
    : MujocoRobot(options, model::load_robot(options.robot_yaml)) {}

MujocoRobot::MujocoRobot(const MockOptions& options, const model::Robot& robot)
    : options_(options) {
  servo_map_ = can::load_can_config(options_.servo_map);
  const std::string& urdf = robot.model.source;

  model::MjcfOptions mjcf;
  mjcf.floating_base = true;
  mjcf.timestep_s = 1.0 / options_.physics_rate_hz;
  mjcf.capsule_links = robot.capsule_links;
  mjcf.base_position = robot.half_sitting_base.p;
  // The robot's geoms collide with the floor and obstacles, not with each other (the planner
  // handles self-collision); friction on every geom.
  const std::string friction = std::to_string(options_.floor_friction) + " 0.005 0.0001";
  mjcf.geom_defaults = "contype=\"1\" conaffinity=\"0\" condim=\"3\" friction=\"" + friction + "\"";
  mjcf.extra_worldbody =
      "    <geom name=\"floor\" type=\"plane\" size=\"20 20 0.1\" contype=\"1\" "
      "conaffinity=\"1\" friction=\"" +
      friction + "\"/>\n" + obstacles_mjcf(options_.world, friction) + options_.extra_worldbody;
  const std::string xml = model::urdf_to_mjcf(urdf, mjcf);

  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* file = "mcpc_mock.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml.size())) != 0) {
    throw std::runtime_error("mock: MuJoCo virtual file system full");
  }
  const int index = mj_findFileVFS(vfs.get(), file);
  std::copy(xml.begin(), xml.end(), static_cast<char*>(vfs->filedata[index]));
  char error[1000] = "";
  model_ = mj_loadXML(file, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (model_ == nullptr) {
    throw std::runtime_error("mock: MuJoCo rejected the model from " + urdf + ": " + error);
  }
  data_ = mj_makeData(model_);

  // Joints in the servo map's order.
  for (const auto& joint : servo_map_.joints) {
    const int id = mj_name2id(model_, mjOBJ_JOINT, joint.name.c_str());
    const int model_joint = robot.model.joint_index(joint.name);
    if (id < 0 || model_joint < 0) {
      throw std::runtime_error(options_.servo_map + ": joint '" + joint.name + "' is not in " +
                               urdf);
    }
    names_.push_back(joint.name);
    limits_.push_back(joint.limits);
    gains_.push_back(joint.gains);
    qpos_address_.push_back(model_->jnt_qposadr[id]);
    const int dof = model_->jnt_dofadr[id];
    dof_address_.push_back(dof);
    // Reflected rotor inertia: the robot file's armature, else rotor inertia x gear ratio^2.
    const auto& armature = robot.armature[static_cast<std::size_t>(model_joint)];
    model_->dof_armature[dof] =
        armature ? *armature : joint.rotor_inertia_kgm2 * joint.gear_ratio * joint.gear_ratio;
    half_sitting_.push_back(robot.half_sitting(model_joint));
  }
  // The world's initial posture replaces half-sitting where it gives a joint.
  for (const auto& [name, q] : options_.world.initial_joints) {
    const auto it = std::find(names_.begin(), names_.end(), name);
    if (it == names_.end()) {
      throw std::runtime_error(options_.world.source + ": initial posture: joint '" + name +
                               "' is not one of the robot's");
    }
    half_sitting_[static_cast<std::size_t>(it - names_.begin())] = q;
  }
  applied_torque_.assign(names_.size(), 0.0);
  const Eigen::Quaterniond q(robot.half_sitting_base.R);
  const Eigen::Vector3d& p = robot.half_sitting_base.p;
  base_reset_ = {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()};
  base_body_ = mj_name2id(model_, mjOBJ_BODY, robot.root_link().c_str());
  if (base_body_ < 0) {
    throw std::runtime_error("mock: no MuJoCo body for the root link " + robot.root_link());
  }
  floor_geom_ = mj_name2id(model_, mjOBJ_GEOM, "floor");

  // Contact bodies: the world's (a scenario's contacts), else the feet the robot stands on in
  // half-sitting (Robot::feet). A link that is none of them touching the world is a fall.
  foot_of_body_.assign(static_cast<std::size_t>(model_->nbody), -1);
  const auto add_contact_body = [&](const std::string& name, const std::string& link) {
    const int body = mj_name2id(model_, mjOBJ_BODY, link.c_str());
    if (body < 0) {
      throw std::runtime_error("mock: contact body '" + name + "': no MuJoCo body for link '" +
                               link + "' (" + urdf + ")");
    }
    foot_of_body_[static_cast<std::size_t>(body)] = static_cast<int>(truth_.feet.size());
    FootTruth foot;
    foot.name = name;
    foot.body = body;
    truth_.feet.push_back(foot);
    unplanned_since_s_.push_back(-1.0);
    int site = -1;
    for (const auto& surface : robot.contacts) {
      if (surface.name == name && surface.frame >= 0) {
        site = mj_name2id(model_, mjOBJ_SITE,
                          robot.model.frames[static_cast<std::size_t>(surface.frame)].name.c_str());
      }
    }
    foot_site_.push_back(site);
  };
  if (!options_.world.contacts.empty()) {
    for (const WorldContact& c : options_.world.contacts) add_contact_body(c.name, c.link);
  } else {
    for (const int c : robot.feet) {
      const model::ContactSurface& surface = robot.contacts[static_cast<std::size_t>(c)];
      add_contact_body(surface.name, surface.link);
    }
  }
  // A contact body is its link and the links below it that are no contact body of their own (a
  // hand's gripper): what a force sensor at its wrist or ankle measures. Not below the base (a
  // seat on the waist is not the whole robot). MuJoCo orders bodies parents first, so one pass
  // hands each child its parent's contact body.
  for (int body = 1; body < model_->nbody; ++body) {
    const auto b = static_cast<std::size_t>(body);
    const int parent = model_->body_parentid[body];
    if (foot_of_body_[b] < 0 && parent > 0 && model_->body_parentid[parent] != 0)
      foot_of_body_[b] = foot_of_body_[static_cast<std::size_t>(parent)];
  }

  // Sensors: the IMU on imu_link; a 6-axis force sensor in every contact surface of the robot
  // that is not on the base link (ankles and wrists; the seat has none), in its contact frame.
  imu_body_ = mj_name2id(model_, mjOBJ_BODY, options_.imu_link.c_str());
  if (imu_body_ < 0) {
    throw std::runtime_error(options_.source + ": imu_link '" + options_.imu_link +
                             "' is not a link of " + urdf);
  }
  layout_.imu_link = options_.imu_link;
  for (const model::ContactSurface& surface : robot.contacts) {
    if (surface.link == robot.root_link() || surface.frame < 0) continue;
    const std::string& frame = robot.model.frames[static_cast<std::size_t>(surface.frame)].name;
    const int body = mj_name2id(model_, mjOBJ_BODY, surface.link.c_str());
    const int site = mj_name2id(model_, mjOBJ_SITE, frame.c_str());
    if (body < 0 || site < 0) {
      throw std::runtime_error("mock: force sensor of '" + surface.name + "': no MuJoCo body '" +
                               surface.link + "' or site '" + frame + "'");
    }
    layout_.force_sensors.push_back({surface.name, surface.link, frame});
    sensor_body_.push_back(body);
    sensor_site_.push_back(site);
  }
  sensors_.wrenches.assign(layout_.force_sensors.size(), WrenchSample{});
  truth_.fall_reason.reserve(256);  // set on the servo path when a fall latches
  reset();
}

MujocoRobot::~MujocoRobot() {
  if (data_ != nullptr) mj_deleteData(data_);
  if (model_ != nullptr) mj_deleteModel(model_);
}

double MujocoRobot::physics_dt_s() const {
  return model_->opt.timestep;
}

void MujocoRobot::reset() {
  mj_resetData(model_, data_);
  for (int i = 0; i < 7; ++i) data_->qpos[i] = base_reset_[static_cast<std::size_t>(i)];
  for (std::size_t j = 0; j < names_.size(); ++j) data_->qpos[qpos_address_[j]] = half_sitting_[j];
  mj_forward(model_, data_);
  crane_weight_ = options_.crane ? 1.0 : 0.0;
  crane_lowering_ = false;
  push_steps_left_ = 0;
  push_force_ = {0, 0, 0};
  active_contacts_ = 0;
  std::fill(unplanned_since_s_.begin(), unplanned_since_s_.end(), -1.0);
  truth_.fallen = false;
  truth_.fall_reason.clear();
  imu_time_prev_ = -1.0;
  update_truth();
}

void MujocoRobot::push(const std::array<double, 3>& force_world_n, double duration_s) {
  push_force_ = force_world_n;
  push_steps_left_ = std::max<long>(1, std::lround(duration_s / model_->opt.timestep));
}

void MujocoRobot::engage_crane() {
  crane_weight_ = 1.0;
  crane_lowering_ = false;
}

void MujocoRobot::release_crane() {
  if (crane_weight_ > 0.0) crane_lowering_ = true;
}

void MujocoRobot::disturb(std::size_t joint, double offset_rad) {
  data_->qpos[qpos_address_.at(joint)] += offset_rad;
  mj_forward(model_, data_);
}

bool MujocoRobot::finite() const {
  for (int i = 0; i < model_->nq; ++i) {
    if (!std::isfinite(data_->qpos[i])) return false;
  }
  return true;
}

void MujocoRobot::step_once(std::span<const ServoTarget> targets) {
  for (std::size_t j = 0; j < names_.size(); ++j) {
    const ServoTarget& t = targets[j];
    double tau = 0.0;
    if (t.enabled) {
      const double q = data_->qpos[qpos_address_[j]];
      const double v = data_->qvel[dof_address_[j]];
      tau = t.kp * (t.position_rad - q) + t.kd * (t.velocity_rad_s - v) + t.torque_ff_nm;
      tau = std::clamp(tau, -limits_[j].effort_max, limits_[j].effort_max);
    }
    applied_torque_[j] = tau;
    data_->qfrc_applied[dof_address_[j]] = tau;
  }
  // Crane: spring-damper on the base towards its reset pose, fading out while lowered.
  double* wrench = data_->xfrc_applied + 6 * base_body_;
  for (int i = 0; i < 6; ++i) wrench[i] = 0.0;
  if (crane_weight_ > 0.0) {
    const double* p = data_->qpos;
    const double* v = data_->qvel;  // free joint: linear velocity (world), angular (local)
    for (int i = 0; i < 3; ++i) {
      wrench[i] = crane_weight_ *
                  (-crane_k * (p[i] - base_reset_[static_cast<std::size_t>(i)]) - crane_c * v[i]);
    }
    // Orientation error as a rotation vector: 2 * vec(q * q0^-1), small angles.
    const double w0 = base_reset_[3], x0 = -base_reset_[4], y0 = -base_reset_[5],
                 z0 = -base_reset_[6];
    const double w = p[3], x = p[4], y = p[5], z = p[6];
    const double ew = w * w0 - x * x0 - y * y0 - z * z0;
    std::array<double, 3> e{w * x0 + x * w0 + y * z0 - z * y0, w * y0 - x * z0 + y * w0 + z * x0,
                            w * z0 + x * y0 - y * x0 + z * w0};
    const double sign = ew < 0.0 ? -1.0 : 1.0;
    // Angular velocity of the free joint is in the body frame: rotate to world with xmat.
    const double* R = data_->xmat + 9 * base_body_;
    for (int i = 0; i < 3; ++i) {
      const double omega_world = R[3 * i] * v[3] + R[3 * i + 1] * v[4] + R[3 * i + 2] * v[5];
      wrench[3 + i] = crane_weight_ * (-crane_kr * 2.0 * sign * e[static_cast<std::size_t>(i)] -
                                       crane_cr * omega_world);
    }
    if (crane_lowering_) {
      crane_weight_ = std::max(0.0, crane_weight_ - model_->opt.timestep / options_.crane_lower_s);
    }
  }
  if (push_steps_left_ > 0) {
    for (int i = 0; i < 3; ++i) wrench[i] += push_force_[static_cast<std::size_t>(i)];
    --push_steps_left_;
  }
  mj_step(model_, data_);
}

void MujocoRobot::advance(std::span<const ServoTarget> targets, double duration_s) {
  const auto steps = std::max<long>(1, std::lround(duration_s / model_->opt.timestep));
  for (long s = 0; s < steps; ++s) step_once(targets);
  update_truth();
}

void MujocoRobot::joint_state(std::span<double> q, std::span<double> v,
                              std::span<double> tau) const {
  for (std::size_t j = 0; j < names_.size(); ++j) {
    q[j] = data_->qpos[qpos_address_[j]];
    v[j] = data_->qvel[dof_address_[j]];
    tau[j] = applied_torque_[j];
  }
}

void MujocoRobot::update_truth() {
  GroundTruth& t = truth_;
  t.time_s = data_->time;
  for (int i = 0; i < 3; ++i) t.base_position[static_cast<std::size_t>(i)] = data_->qpos[i];
  for (int i = 0; i < 4; ++i) t.base_quaternion[static_cast<std::size_t>(i)] = data_->qpos[3 + i];
  const double* R = data_->xmat + 9 * base_body_;
  for (int i = 0; i < 3; ++i) {
    t.base_linear_velocity[static_cast<std::size_t>(i)] = data_->qvel[i];
    t.base_angular_velocity[static_cast<std::size_t>(i)] =
        R[3 * i] * data_->qvel[3] + R[3 * i + 1] * data_->qvel[4] + R[3 * i + 2] * data_->qvel[5];
  }
  for (std::size_t i = 0; i < t.feet.size(); ++i) {
    FootTruth& foot = t.feet[i];
    foot.force_world = {0, 0, 0};
    foot.torque_world = {0, 0, 0};
    foot.in_contact = false;
    const int site = foot_site_[i];
    for (int k = 0; k < 3; ++k) {
      foot.position[static_cast<std::size_t>(k)] =
          site >= 0 ? data_->site_xpos[3 * site + k] : data_->xpos[3 * foot.body + k];
    }
  }
  t.other_contact = false;
  const char* other_link = nullptr;
  for (int c = 0; c < data_->ncon; ++c) {
    const mjContact& contact = data_->contact[c];
    const int b1 = model_->geom_bodyid[contact.geom1];
    const int b2 = model_->geom_bodyid[contact.geom2];
    // Contacts between the world (floor, obstacles) and a robot body.
    if ((b1 == 0) == (b2 == 0)) continue;
    const int robot_body = b1 == 0 ? b2 : b1;
    const int foot = foot_of_body_[static_cast<std::size_t>(robot_body)];
    if (foot < 0) {
      t.other_contact = true;
      other_link = mj_id2name(model_, mjOBJ_BODY, robot_body);
      continue;
    }
    mjtNum local[6];
    mj_contactForce(model_, data_, c, local);
    // The force geom1 exerts on geom2, in the contact frame (rows: normal, tangents).
    const double sign = robot_body == b2 ? 1.0 : -1.0;
    FootTruth& f = t.feet[static_cast<std::size_t>(foot)];
    std::array<double, 3> force{};
    for (int k = 0; k < 3; ++k) {
      force[static_cast<std::size_t>(k)] =
          sign * (contact.frame[k] * local[0] + contact.frame[3 + k] * local[1] +
                  contact.frame[6 + k] * local[2]);
      f.force_world[static_cast<std::size_t>(k)] += force[static_cast<std::size_t>(k)];
    }
    const std::array<double, 3> r{contact.pos[0] - f.position[0], contact.pos[1] - f.position[1],
                                  contact.pos[2] - f.position[2]};
    f.torque_world[0] += r[1] * force[2] - r[2] * force[1];
    f.torque_world[1] += r[2] * force[0] - r[0] * force[2];
    f.torque_world[2] += r[0] * force[1] - r[1] * force[0];
    f.in_contact = true;
  }
  const double qx = t.base_quaternion[1], qy = t.base_quaternion[2];
  const double up_z = 1.0 - 2.0 * (qx * qx + qy * qy);  // world z of the base's z axis
  const double tilt = std::acos(std::clamp(up_z, -1.0, 1.0));
  const double* wrench = data_->xfrc_applied + 6 * base_body_;
  t.crane_force_n =
      std::sqrt(wrench[0] * wrench[0] + wrench[1] * wrench[1] + wrench[2] * wrench[2]);
  t.push_force_n =
      push_steps_left_ > 0
          ? std::sqrt(push_force_[0] * push_force_[0] + push_force_[1] * push_force_[1])
          : 0.0;
  // The fall rule, once the crane has let go; latched (reasons are set once, off the servo path
  // only in the sense that they are short literals and link names: no allocation beyond the
  // string's first capacity, reserved below).
  if (!t.fallen && crane_weight_ == 0.0) {
    const char* reason = nullptr;
    const char* link = nullptr;
    if (t.base_position[2] < options_.fall_height_m) {
      reason = "base below fall_height_m";
    } else if (tilt > options_.fall_tilt_rad) {
      reason = "base tilted beyond fall_tilt_rad";
    } else if (t.other_contact) {
      reason = "a link that is no contact body touches the world: ";
      link = other_link;
    } else if (active_contacts_ != 0) {
      for (std::size_t i = 0; i < t.feet.size() && i < 32; ++i) {
        double& since = unplanned_since_s_[i];
        const auto& f = t.feet[i].force_world;
        const double n = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
        if (((active_contacts_ >> i) & 1u) != 0 || n <= options_.unplanned_contact_force_n) {
          since = -1.0;
          continue;
        }
        if (since < 0.0) since = t.time_s;
        if (t.time_s - since > options_.unplanned_contact_grace_s) {
          reason = "a contact body not active in this phase presses on the world: ";
          link = t.feet[i].name.c_str();
          break;
        }
      }
    }
    if (reason != nullptr) {
      t.fallen = true;
      t.fall_reason = reason;
      if (link != nullptr) t.fall_reason += link;
    }
  }
  update_sensors();
}

void MujocoRobot::update_sensors() {
  // IMU: angular velocity of its link in the link frame; specific force a - g in the link frame,
  // a the link origin's acceleration averaged over the last period (its velocity's difference).
  mjtNum velocity[6];
  mj_objectVelocity(model_, data_, mjOBJ_BODY, imu_body_, velocity, 0);  // world frame
  const double* R = data_->xmat + 9 * imu_body_;
  std::array<double, 3> omega_world{velocity[0], velocity[1], velocity[2]};
  std::array<double, 3> accel_world{0.0, 0.0, 0.0};
  const double dt = data_->time - imu_time_prev_;
  if (imu_time_prev_ >= 0.0 && dt > 0.0) {
    for (std::size_t k = 0; k < 3; ++k) {
      accel_world[k] = (velocity[3 + k] - imu_velocity_prev_[k]) / dt;
    }
  }
  for (std::size_t k = 0; k < 3; ++k) imu_velocity_prev_[k] = velocity[3 + k];
  imu_time_prev_ = data_->time;
  accel_world[2] -= gravity_z;
  for (std::size_t i = 0; i < 3; ++i) {
    // R is row-major: R[3 * row + col], world_R_link; link vector = Rᵀ world vector.
    sensors_.imu.angular_velocity_rad_s[i] =
        R[i] * omega_world[0] + R[3 + i] * omega_world[1] + R[6 + i] * omega_world[2];
    sensors_.imu.linear_acceleration_m_s2[i] =
        R[i] * accel_world[0] + R[3 + i] * accel_world[1] + R[6 + i] * accel_world[2];
  }
  // Force sensors: the world's contact forces on the sensor's link, about its frame's origin,
  // in its frame (the sole's or palm's own weight and inertia are not in it).
  for (std::size_t s = 0; s < sensor_site_.size(); ++s) {
    std::array<double, 3> f{}, tau{};
    const int site = sensor_site_[s];
    const double* o = data_->site_xpos + 3 * site;
    for (int c = 0; c < data_->ncon; ++c) {
      const mjContact& contact = data_->contact[c];
      const int b1 = model_->geom_bodyid[contact.geom1];
      const int b2 = model_->geom_bodyid[contact.geom2];
      if ((b1 == 0) == (b2 == 0)) continue;
      const int robot_body = b1 == 0 ? b2 : b1;
      if (robot_body != sensor_body_[s]) continue;
      mjtNum local[6];
      mj_contactForce(model_, data_, c, local);
      const double sign = robot_body == b2 ? 1.0 : -1.0;
      std::array<double, 3> force{};
      for (int k = 0; k < 3; ++k) {
        force[static_cast<std::size_t>(k)] =
            sign * (contact.frame[k] * local[0] + contact.frame[3 + k] * local[1] +
                    contact.frame[6 + k] * local[2]);
      }
      const std::array<double, 3> r{contact.pos[0] - o[0], contact.pos[1] - o[1],
                                    contact.pos[2] - o[2]};
      for (std::size_t k = 0; k < 3; ++k) f[k] += force[k];
      tau[0] += r[1] * force[2] - r[2] * force[1];
      tau[1] += r[2] * force[0] - r[0] * force[2];
      tau[2] += r[0] * force[1] - r[1] * force[0];
    }
    const double* Rs = data_->site_xmat + 9 * site;
    WrenchSample& w = sensors_.wrenches[s];
    for (std::size_t i = 0; i < 3; ++i) {
      w.force_n[i] = Rs[i] * f[0] + Rs[3 + i] * f[1] + Rs[6 + i] * f[2];
      w.torque_nm[i] = Rs[i] * tau[0] + Rs[3 + i] * tau[1] + Rs[6 + i] * tau[2];
    }
  }
  sensors_.stamp_ns = static_cast<std::int64_t>(std::llround(data_->time * 1e9)) + 1;
}

void MujocoRobot::read_sensors(SensorState& state) const {
  state.stamp_ns = sensors_.stamp_ns;
  state.imu = sensors_.imu;
  const std::size_t n = std::min(state.wrenches.size(), sensors_.wrenches.size());
  for (std::size_t i = 0; i < n; ++i) state.wrenches[i] = sensors_.wrenches[i];
}

// ------------------------------------------------------------------------------------------------

MockBackend::MockBackend(const MockOptions& options)
    : options_(options), robot_(std::make_unique<MujocoRobot>(options)) {}

MockBackend::~MockBackend() = default;

void MockBackend::configure() {
  robot_->reset();
  targets_.assign(robot_->joint_count(), ServoTarget{});
  q_.assign(robot_->joint_count(), 0.0);
  v_.assign(robot_->joint_count(), 0.0);
  tau_.assign(robot_->joint_count(), 0.0);
  timer_.set_period(static_cast<std::uint64_t>(std::llround(1e9 / options_.rate_hz)));
  stamp_ns_ = 1;
  noise_rng_.seed(options_.noise.seed);
  unit_normal_.reset();
}

Result MockBackend::power(bool on) {
  powered_ = on;
  if (!on) {
    servo_on_ = false;
    for (auto& t : targets_) t.enabled = false;
  }
  return Result::ok;
}

Result MockBackend::servo(bool on) {
  if (!powered_) return Result::wrong_state;
  servo_on_ = on;
  stop_periods_left_ = 0;
  for (auto& t : targets_) {
    t.enabled = on;
    t.torque_ff_nm = 0.0;
    t.velocity_rad_s = 0.0;
  }
  if (on) servo_on_time_s_ = robot_->ground_truth().time_s;
  return Result::ok;
}

Result MockBackend::write(const JointCommand& command, const std::vector<PdGains>& gains) {
  if (!servo_on_) return Result::wrong_state;
  if (stop_periods_left_ > 0) return Result::alarm;
  const std::size_t n = targets_.size();
  if (command.position_rad.size() != n || gains.size() != n) return Result::invalid_command;
  for (std::size_t j = 0; j < n; ++j) {
    ServoTarget& t = targets_[j];
    t.position_rad = command.position_rad[j];
    t.velocity_rad_s = command.velocity_rad_s[j];
    t.torque_ff_nm = command.torque_ff_nm[j];
    t.kp = gains[j].kp;
    t.kd = gains[j].kd;
  }
  return alarms_ != alarm_none ? Result::alarm : Result::ok;
}

Result MockBackend::controlled_stop() {
  if (!servo_on_) return Result::ok;
  // Hold the measured angles with the gains in use and no feed-forward, then servo off.
  robot_->joint_state(q_, v_, tau_);
  for (std::size_t j = 0; j < targets_.size(); ++j) {
    targets_[j].position_rad = q_[j];
    targets_[j].velocity_rad_s = 0.0;
    targets_[j].torque_ff_nm = 0.0;
  }
  stop_periods_left_ = std::max(
      1, static_cast<int>(std::lround(robot_->servo_map().stop_hold_s * options_.rate_hz)));
  return Result::ok;
}

bool MockBackend::base_truth(BaseSample& sample) const {
  const GroundTruth& truth = robot_->ground_truth();
  sample.stamp_ns = stamp_ns_;
  sample.position_m = truth.base_position;
  sample.orientation_wxyz = truth.base_quaternion;
  sample.linear_velocity_m_s = truth.base_linear_velocity;
  sample.angular_velocity_rad_s = truth.base_angular_velocity;
  // Sized on the first call (configuration time); afterwards only numbers are copied.
  if (sample.contacts.size() != truth.feet.size()) {
    sample.contacts.resize(truth.feet.size());
    for (std::size_t i = 0; i < truth.feet.size(); ++i)
      sample.contacts[i].name = truth.feet[i].name;
  }
  for (std::size_t i = 0; i < truth.feet.size(); ++i) {
    sample.contacts[i].force_world_n = truth.feet[i].force_world;
    sample.contacts[i].torque_world_nm = truth.feet[i].torque_world;
    sample.contacts[i].position_world_m = truth.feet[i].position;
    sample.contacts[i].in_contact = truth.feet[i].in_contact;
  }
  return true;
}

Result MockBackend::read_sensors(SensorState& state) {
  if (!powered_) return Result::wrong_state;
  if (state.wrenches.size() != robot_->sensor_layout().force_sensors.size()) {
    return Result::invalid_command;
  }
  robot_->read_sensors(state);
  add_sensor_noise(options_.noise, noise_rng_, unit_normal_, state);
  return alarms_ != alarm_none ? Result::drive_fault : Result::ok;
}

void add_sensor_noise(const SensorNoise& n, std::mt19937_64& rng,
                      std::normal_distribution<double>& unit_normal, SensorState& state) {
  if (!n.enabled) return;
  for (std::size_t i = 0; i < 3; ++i) {
    state.imu.angular_velocity_rad_s[i] += n.gyro_bias_rad_s[i] + n.gyro_rad_s * unit_normal(rng);
    state.imu.linear_acceleration_m_s2[i] += n.accel_m_s2 * unit_normal(rng);
  }
  for (auto& w : state.wrenches) {
    for (std::size_t i = 0; i < 3; ++i) {
      w.force_n[i] += n.force_n * unit_normal(rng);
      w.torque_nm[i] += n.torque_nm * unit_normal(rng);
    }
  }
}

Result MockBackend::push_base(const std::array<double, 3>& force_world_n, double duration_s) {
  if (!powered_) return Result::wrong_state;
  if (!std::isfinite(force_world_n[0]) || !std::isfinite(force_world_n[1]) ||
      !std::isfinite(force_world_n[2]) || !(duration_s > 0.0)) {
    return Result::invalid_command;
  }
  robot_->push(force_world_n, duration_s);
  return Result::ok;
}

Result MockBackend::wait_for_period() {
  if (!powered_) return Result::wrong_state;
  const bool on_time = options_.realtime ? timer_.wait() : true;
  robot_->advance(targets_, 1.0 / options_.rate_hz);
  if (stop_periods_left_ > 0 && --stop_periods_left_ == 0) {
    servo_on_ = false;
    for (auto& t : targets_) t.enabled = false;
  }
  if (robot_->crane_engaged() && servo_on_ && servo_on_time_s_ >= 0.0 &&
      robot_->ground_truth().time_s >= servo_on_time_s_ + options_.crane_release_after_s) {
    robot_->release_crane();
  }
  if (!robot_->finite()) alarms_ |= alarm_drive_fault;
  return on_time ? Result::ok : Result::deadline_missed;
}

Result MockBackend::read(JointState& state) {
  if (!powered_) return Result::wrong_state;
  const std::size_t n = targets_.size();
  if (state.position_rad.size() != n) return Result::invalid_command;
  robot_->joint_state(state.position_rad, state.velocity_rad_s, state.torque_nm);
  if (options_.noise.enabled && options_.noise.encoder_rad > 0.0) {
    for (double& q : state.position_rad) q += options_.noise.encoder_rad * unit_normal_(noise_rng_);
  }
  if (frozen_periods_ > 0) {
    --frozen_periods_;
  } else {
    stamp_ns_ = static_cast<std::int64_t>(std::llround(robot_->ground_truth().time_s * 1e9)) + 1;
  }
  state.stamp_ns = stamp_ns_;
  return alarms_ != alarm_none ? Result::drive_fault : Result::ok;
}

void MujocoPlant::step(std::span<const can::DriveTarget> targets, double dt_s,
                       std::span<can::DriveMeasurement> measured) {
  const std::size_t n = robot_.joint_count();
  for (std::size_t j = 0; j < n && j < targets.size(); ++j) {
    targets_[j] = targets[j];
  }
  if (push_pending_.exchange(false, std::memory_order_acquire)) {
    robot_.push({push_x_.load(), push_y_.load(), 0.0}, push_duration_.load());
  }
  robot_.set_active_contacts(active_.load(std::memory_order_relaxed));
  if (crane_release_after_s_ >= 0.0) {
    bool all_enabled = n > 0;
    for (std::size_t j = 0; j < n; ++j) all_enabled = all_enabled && targets_[j].enabled;
    const double now = robot_.ground_truth().time_s;
    if (!all_enabled) {
      enabled_since_s_ = -1.0;
    } else if (enabled_since_s_ < 0.0) {
      enabled_since_s_ = now;
    }
    if (robot_.crane_engaged() && enabled_since_s_ >= 0.0 &&
        now >= enabled_since_s_ + crane_release_after_s_) {
      robot_.release_crane();
    }
  }
  robot_.advance(targets_, dt_s);
  fallen_.store(robot_.ground_truth().fallen, std::memory_order_relaxed);
  crane_gone_.store(robot_.crane_gone(), std::memory_order_relaxed);
  q_.resize(n);
  v_.resize(n);
  tau_.resize(n);
  robot_.joint_state(q_, v_, tau_);
  for (std::size_t j = 0; j < n && j < measured.size(); ++j) {
    measured[j] = can::DriveMeasurement{q_[j], v_[j], tau_[j]};
  }
}

}  // namespace mcpc::hardware::mock

namespace mcpc::hardware::mock {

void MujocoPlant::read_sensors(SensorState& state) {
  robot_.read_sensors(state);
  add_sensor_noise(noise_, rng_, unit_normal_, state);
}

void MujocoPlant::request_push(const std::array<double, 3>& force_world_n, double duration_s) {
  push_x_.store(force_world_n[0], std::memory_order_relaxed);
  push_y_.store(force_world_n[1], std::memory_order_relaxed);
  push_duration_.store(duration_s, std::memory_order_relaxed);
  push_pending_.store(true, std::memory_order_release);
}

}  // namespace mcpc::hardware::mock
