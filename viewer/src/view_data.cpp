#include "mcpc/viewer/view_data.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::viewer {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// CSV: one header row, '#' comment lines, numbers (a cell that is not a number reads as NaN).

struct Csv {
  std::string source;
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  // columns[c][row]
  std::vector<int> lines;                    // file line of each row

  std::size_t rows() const { return lines.size(); }
  int find(const std::string& name) const {
    const auto it = std::find(names.begin(), names.end(), name);
    return it == names.end() ? -1 : static_cast<int>(it - names.begin());
  }
  const std::vector<double>* column(const std::string& name) const {
    const int c = find(name);
    return c < 0 ? nullptr : &columns[static_cast<std::size_t>(c)];
  }
};

std::string trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  return s.substr(begin, s.find_last_not_of(" \t\r") - begin + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) cells.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

double parse_number(const std::string& cell) {
  if (cell.empty()) return nan;
  if (cell == "true") return 1.0;  // active_<c> may be written as a boolean
  if (cell == "false") return 0.0;
  char* end = nullptr;
  const double value = std::strtod(cell.c_str(), &end);
  return *end == '\0' ? value : nan;
}

Csv read_csv(std::istream& in, const std::string& source) {
  Csv csv;
  csv.source = source;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#' || trim(line).empty()) continue;
    auto cells = split(line);
    const std::string where = source + ":" + std::to_string(line_number);
    if (csv.names.empty()) {
      csv.names = cells;
      csv.columns.resize(cells.size());
      std::set<std::string> seen;
      for (const auto& name : cells) {
        if (!seen.insert(name).second) throw ViewerError(where + ": column " + name + " twice");
      }
      continue;
    }
    if (cells.size() != csv.names.size()) {
      throw ViewerError(where + ": " + std::to_string(cells.size()) + " values, the header has " +
                        std::to_string(csv.names.size()) + " columns");
    }
    for (std::size_t c = 0; c < cells.size(); ++c) csv.columns[c].push_back(parse_number(cells[c]));
    csv.lines.push_back(line_number);
  }
  if (csv.names.empty()) throw ViewerError(source + ": no header row (an empty file?)");
  if (csv.rows() == 0) throw ViewerError(source + ": no data rows");
  const auto* t = csv.column("t_s");
  if (t == nullptr) throw ViewerError(source + ": no t_s column (time in seconds)");
  for (std::size_t r = 0; r < csv.rows(); ++r) {
    const std::string where = source + ":" + std::to_string(csv.lines[r]);
    if (std::isnan((*t)[r])) throw ViewerError(where + ": t_s is not a number");
    if (r > 0 && !((*t)[r] > (*t)[r - 1])) throw ViewerError(where + ": t_s does not increase");
  }
  return csv;
}

Csv read_csv_file(const fs::path& path) {
  std::ifstream file(path);
  if (!file) throw ViewerError(path.string() + ": cannot open the file");
  return read_csv(file, path.string());
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Linear interpolation of x(t) at `time`, holding the ends.
double interpolate(const std::vector<double>& t, const std::vector<double>& x, double time) {
  if (time <= t.front()) return x.front();
  if (time >= t.back()) return x.back();
  const auto i = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), time) - t.begin());
  const double s = (time - t[i - 1]) / (t[i] - t[i - 1]);
  return x[i - 1] + s * (x[i] - x[i - 1]);
}

// Numbers rounded to 1e-6 (µm, µrad, mN) so that the page's data stays small; NaN becomes null.
json rounded(const std::vector<double>& values) {
  json out = json::array();
  for (const double v : values) {
    if (std::isfinite(v)) {
      out.push_back(std::round(v * 1e6) / 1e6);
    } else {
      out.push_back(nullptr);
    }
  }
  return out;
}

json finite_or_null(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

// ---------------------------------------------------------------------------------------------
// The robot.

fs::path repository_root() {
  return fs::path(MCPC_CONFIG_DIR).parent_path();
}

std::string default_robot() {
  return std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.yaml";
}

// A path as given, else relative to `base_dir`, else to the repository root.
std::optional<fs::path> resolve(const std::string& path, const fs::path& base_dir) {
  if (path.empty()) return std::nullopt;
  const fs::path p(path);
  for (const fs::path& candidate :
       {p, base_dir / p, repository_root() / p, fs::path(MCPC_CONFIG_DIR) / p}) {
    std::error_code ec;
    if (fs::exists(candidate, ec)) return candidate;
    if (p.is_absolute()) break;
  }
  return std::nullopt;
}

struct ViewRobot {
  model::Robot robot;
  std::string path;
  std::string urdf_text;
};

ViewRobot load_view_robot(const std::string& path) {
  ViewRobot r;
  r.path = path;
  if (!fs::exists(path)) throw ViewerError("robot " + path + ": no such file");
  try {
    r.robot = ends_with(path, ".urdf") ? model::robot_from_urdf(path) : model::load_robot(path);
  } catch (const std::exception& error) {
    throw ViewerError("robot " + path + " does not load: " + error.what());
  }
  std::ifstream urdf(r.robot.model.source);
  if (!urdf) throw ViewerError("robot " + path + ": cannot read its URDF " + r.robot.model.source);
  std::stringstream text;
  text << urdf.rdbuf();
  r.urdf_text = text.str();
  return r;
}

json robot_json(const ViewRobot& r) {
  const model::Model& m = r.robot.model;
  json joints = json::array();
  for (int j = 0; j < m.joint_count(); ++j) {
    const auto& limit = m.limits[static_cast<std::size_t>(j)];
    joints.push_back({{"name", m.bodies[static_cast<std::size_t>(j) + 1].joint_name},
                      {"lower", finite_or_null(limit.position_min)},
                      {"upper", finite_or_null(limit.position_max)},
                      {"velocity", finite_or_null(limit.velocity_max)},
                      {"effort", finite_or_null(limit.effort_max)}});
  }
  return {{"name", m.name},           {"config", r.path}, {"urdf_path", m.source},
          {"urdf", r.urdf_text},      {"joints", joints}, {"floating_base", m.floating_base},
          {"mass_kg", m.total_mass()}};
}

// ---------------------------------------------------------------------------------------------
// The time line the page plays, before it becomes JSON.

struct PointTrack {
  std::string name;
  std::array<std::vector<double>, 3> p, f;  // world position and force on the robot
};

struct ContactTrack {
  std::string name;
  std::string type = "point";
  double friction = 0.5;
  int surface = -1;  // index into Robot::contacts, −1 when the robot has no such surface
  std::vector<double> active;
  std::vector<PointTrack> points;
  std::array<std::vector<double>, 3> normal;  // world unit normal (frame z of a planar surface)
  bool has_forces = false;
  bool positions_given = false;   // by the file; otherwise from kinematics
  bool forces_estimated = false;  // by estimate_torques, not from the file
};

struct Track {
  std::string kind, title;
  std::vector<double> t;
  std::vector<std::vector<double>> q;           // [joint][sample], model order
  std::vector<std::vector<double>> q_measured;  // empty, or like q (NaN where not given)
  std::vector<std::vector<double>> tau;         // empty, or like q (NaN where not given)
  std::string tau_source = "file";              // or "inverse dynamics" (estimate_torques)
  std::array<std::vector<double>, 3> base_p;
  std::array<std::vector<double>, 4> base_quat;  // w, x, y, z
  bool base_given = false;
  std::vector<ContactTrack> contacts;
  bool contacts_given = false;
  json series = json::array();  // {group, name, unit, values}
  json warnings = json::array();
  json summary = json::object();
  json obstacles = json::array();
};

void add_series(Track& track, const std::string& group, const std::string& name,
                const std::string& unit, const std::vector<double>& values) {
  track.series.push_back(
      {{"group", group}, {"name", name}, {"unit", unit}, {"values", rounded(values)}});
}

std::string joint_list(const model::Model& m) {
  std::string list;
  for (const auto& name : m.joint_names()) list += (list.empty() ? "" : ", ") + name;
  return list;
}

// Per-joint channels of a CSV (`prefix` + joint name) in model order; an error for a column that
// names no joint of the robot. Joints without a column get `fill` (NaN: not given).
std::vector<std::vector<double>> joint_channels(const Csv& csv, const std::string& prefix,
                                                const ViewRobot& robot,
                                                const std::vector<std::string>& other_prefixes,
                                                const Eigen::VectorXd* fill, int* found) {
  const model::Model& m = robot.robot.model;
  std::vector<std::vector<double>> out(static_cast<std::size_t>(m.joint_count()));
  *found = 0;
  for (std::size_t c = 0; c < csv.names.size(); ++c) {
    const std::string& name = csv.names[c];
    if (!starts_with(name, prefix)) continue;
    bool longer = false;  // "q_measured_X" is not the joint "measured_X" of "q_"
    for (const auto& other : other_prefixes) longer = longer || starts_with(name, other);
    if (longer) continue;
    const std::string joint = name.substr(prefix.size());
    const int j = m.joint_index(joint);
    if (j < 0) {
      throw ViewerError(csv.source + ": column " + name + ": the robot " + robot.path +
                        " has no joint " + joint + " (its joints: " + joint_list(m) + ")");
    }
    if (prefix == "q_") {  // a joint angle must be a number on every row
      for (std::size_t r = 0; r < csv.rows(); ++r) {
        if (std::isnan(csv.columns[c][r]))
          throw ViewerError(csv.source + ":" + std::to_string(csv.lines[r]) + ": " + name +
                            " is not a number");
      }
    }
    out[static_cast<std::size_t>(j)] = csv.columns[c];
    ++*found;
  }
  for (std::size_t j = 0; j < out.size(); ++j) {
    if (out[j].empty())
      out[j].assign(csv.rows(), fill ? (*fill)(static_cast<Eigen::Index>(j)) : nan);
  }
  return out;
}

Eigen::VectorXd start_posture(const ViewRobot& robot) {
  const Eigen::VectorXd& hs = robot.robot.half_sitting;
  return hs.size() == robot.robot.model.joint_count()
             ? hs
             : Eigen::VectorXd::Zero(robot.robot.model.joint_count());
}

// A motion CSV (t_s, q_<joint>, v_<joint>, tau_<joint>): joints it does not list hold the robot's
// half-sitting angle, as in `mcpc replay` from the settled posture.
Track motion_track(const Csv& csv, const ViewRobot& robot) {
  Track track;
  track.kind = "motion";
  track.t = *csv.column("t_s");
  const Eigen::VectorXd hold = start_posture(robot);
  int found = 0;
  track.q = joint_channels(csv, "q_", robot, {}, &hold, &found);
  if (found == 0) throw ViewerError(csv.source + ": no q_<joint> column");
  int unused = 0;
  (void)joint_channels(csv, "v_", robot, {}, nullptr, &unused);
  track.tau = joint_channels(csv, "tau_", robot, {}, nullptr, &found);
  if (found == 0) track.tau.clear();
  for (const auto& name : csv.names) {
    if (name != "t_s" && !starts_with(name, "q_") && !starts_with(name, "v_") &&
        !starts_with(name, "tau_")) {
      throw ViewerError(csv.source + ": column " + name +
                        " is not one of t_s, q_<joint>, v_<joint>, tau_<joint> (a motion, "
                        "config/motions/README.md) nor a sampled plan (base_x ... base_qz)");
    }
  }
  return track;
}

// The planner's sampled columns (`mcpc sample`, the README's table): t_s, phase, base_x..base_qz,
// base velocities and accelerations, q_/v_/a_/tau_<joint>, active_<c>, p_<c>_<k>_x/y/z,
// f_<c>_<k>_x/y/z; also q_measured_<joint> (a run's measured angles) and dist_<pair> /
// distance_<pair> (collision distances, m).
Track sample_track(const Csv& csv, const ViewRobot& robot, const std::string& kind) {
  Track track;
  track.kind = kind;
  track.t = *csv.column("t_s");
  const Eigen::VectorXd hold = start_posture(robot);
  int found = 0;
  track.q = joint_channels(csv, "q_", robot, {"q_measured_"}, &hold, &found);
  if (found == 0) throw ViewerError(csv.source + ": no q_<joint> column");
  if (found < robot.robot.model.joint_count()) {
    track.warnings.push_back(csv.source + ": " + std::to_string(found) + " of the robot's " +
                             std::to_string(robot.robot.model.joint_count()) +
                             " joints have a q_ column; the others are shown at half-sitting");
  }
  track.tau = joint_channels(csv, "tau_", robot, {}, nullptr, &found);
  if (found == 0) track.tau.clear();
  track.q_measured = joint_channels(csv, "q_measured_", robot, {}, nullptr, &found);
  if (found == 0) track.q_measured.clear();
  for (const char* prefix : {"v_", "a_"}) {
    int unused = 0;
    (void)joint_channels(csv, prefix, robot, {}, nullptr, &unused);
  }

  const std::array<const char*, 7> base_names = {"base_x",  "base_y",  "base_z", "base_qw",
                                                 "base_qx", "base_qy", "base_qz"};
  int base_found = 0;
  for (const char* name : base_names) base_found += csv.find(name) >= 0 ? 1 : 0;
  if (base_found == 7) {
    track.base_given = true;
    for (int k = 0; k < 3; ++k)
      track.base_p[static_cast<std::size_t>(k)] = *csv.column(base_names[k]);
    for (int k = 0; k < 4; ++k)
      track.base_quat[static_cast<std::size_t>(k)] = *csv.column(base_names[k + 3]);
  } else if (base_found > 0) {
    throw ViewerError(csv.source +
                      ": the base pose needs all of base_x base_y base_z base_qw "
                      "base_qx base_qy base_qz");
  }

  std::set<std::string> used = {"t_s", "phase"};
  for (const auto& name : csv.names) {
    if (starts_with(name, "q_") || starts_with(name, "v_") || starts_with(name, "a_") ||
        starts_with(name, "tau_") || starts_with(name, "base_"))
      used.insert(name);
  }
  // Contacts: the names come from the active_<c> columns, the points from p_<c>_<k>_x.
  for (const auto& name : csv.names) {
    if (!starts_with(name, "active_")) continue;
    used.insert(name);
    ContactTrack contact;
    contact.name = name.substr(7);
    contact.active = *csv.column(name);
    for (std::size_t s = 0; s < robot.robot.contacts.size(); ++s) {
      const auto& surface = robot.robot.contacts[s];
      if (surface.name != contact.name) continue;
      contact.surface = static_cast<int>(s);
      contact.friction = surface.friction;
      contact.type = surface.type == model::ContactType::planar ? "planar" : "point";
    }
    const std::string p_prefix = "p_" + contact.name + "_";
    for (const auto& column : csv.names) {
      if (!starts_with(column, p_prefix) || !ends_with(column, "_x")) continue;
      const std::string point = column.substr(p_prefix.size(), column.size() - p_prefix.size() - 2);
      PointTrack track_point;
      track_point.name = point;
      for (int k = 0; k < 3; ++k) {
        const std::string axis(1, "xyz"[k]);
        const std::string p_name = p_prefix + point + "_" + axis;
        const std::string f_name = "f_" + contact.name + "_" + point + "_" + axis;
        const auto* p = csv.column(p_name);
        const auto* f = csv.column(f_name);
        if (p == nullptr || f == nullptr) {
          throw ViewerError(csv.source + ": contact " + contact.name + " point " + point +
                            " needs the columns " + p_name + " and " + f_name);
        }
        used.insert(p_name);
        used.insert(f_name);
        track_point.p[static_cast<std::size_t>(k)] = *p;
        track_point.f[static_cast<std::size_t>(k)] = *f;
      }
      contact.points.push_back(std::move(track_point));
    }
    contact.positions_given = contact.has_forces = !contact.points.empty();
    track.contacts.push_back(std::move(contact));
  }
  track.contacts_given = !track.contacts.empty();
  for (const auto& name : csv.names) {
    for (const char* prefix : {"dist_", "distance_"}) {
      if (starts_with(name, prefix)) {
        add_series(track, "Collision distances", name.substr(std::string(prefix).size()), "m",
                   *csv.column(name));
        used.insert(name);
      }
    }
  }
  std::string ignored;
  for (const auto& name : csv.names) {
    if (!used.count(name)) ignored += (ignored.empty() ? "" : ", ") + name;
  }
  if (!ignored.empty()) track.warnings.push_back(csv.source + ": columns not shown: " + ignored);
  return track;
}

// Whether a CSV is a sampled plan (`mcpc sample`'s columns) rather than a motion.
bool sampled_plan(const Csv& csv) {
  return csv.find("base_qw") >= 0 || csv.find("phase") >= 0 ||
         std::any_of(csv.names.begin(), csv.names.end(),
                     [](const std::string& n) { return starts_with(n, "active_"); });
}

// `mcpc replay`'s directory: replay.csv (measured base position, foot forces, tracking error) and
// replay.json (the motion streamed, the blend before it). The joint angles shown are the
// references the replay streamed: the motion's, after the blend from half-sitting.
Track replay_track(const fs::path& dir, const ViewRobot& robot) {
  const Csv csv = read_csv_file(dir / "replay.csv");
  Track track;
  track.kind = "replay";
  track.t = *csv.column("t_s");
  std::ifstream summary_file(dir / "replay.json");
  if (summary_file) {
    try {
      track.summary = json::parse(summary_file);
    } catch (const json::exception& error) {
      throw ViewerError((dir / "replay.json").string() + ": " + error.what());
    }
  }
  const double blend_s = track.summary.value("blend_s", 0.0);
  const std::string motion_path = track.summary.value("motion", "");
  const Eigen::VectorXd hold = start_posture(robot);
  const std::size_t n = static_cast<std::size_t>(robot.robot.model.joint_count());
  track.q.assign(n, std::vector<double>(csv.rows()));
  std::optional<Track> motion;
  if (const auto path = resolve(motion_path, dir)) {
    const Csv motion_csv = read_csv_file(*path);  // a motion, or a plan sampled by `mcpc sample`
    motion = sampled_plan(motion_csv) ? sample_track(motion_csv, robot, "sample")
                                      : motion_track(motion_csv, robot);
  } else {
    track.warnings.push_back("replay.json names the motion '" + motion_path +
                             "', which is not found: the joints are shown at half-sitting");
  }
  for (std::size_t i = 0; i < csv.rows(); ++i) {
    const double t = track.t[i];
    for (std::size_t j = 0; j < n; ++j) {
      const double h = hold(static_cast<Eigen::Index>(j));
      if (!motion) {
        track.q[j][i] = h;
      } else if (t < blend_s) {  // the replay's cosine blend to the first sample
        const double s = 0.5 * (1.0 - std::cos(std::numbers::pi * t / blend_s));
        track.q[j][i] = h + s * (motion->q[j].front() - h);
      } else {
        track.q[j][i] = interpolate(motion->t, motion->q[j], t - blend_s);
      }
    }
  }
  const std::array<const char*, 3> base_names = {"base_x_m", "base_y_m", "base_z_m"};
  for (std::size_t k = 0; k < 3; ++k) {
    const auto* column = csv.column(base_names[k]);
    if (column == nullptr) throw ViewerError(csv.source + ": no " + base_names[k] + " column");
    track.base_p[k] = *column;
  }
  // replay.csv records the base tilt, not its orientation: the base is drawn upright.
  track.base_quat = {std::vector<double>(csv.rows(), 1.0), std::vector<double>(csv.rows(), 0.0),
                     std::vector<double>(csv.rows(), 0.0), std::vector<double>(csv.rows(), 0.0)};
  track.base_given = true;
  // The two feet: the vertical force at the sole centre (the mock measures no more).
  for (const char* foot : {"right_foot", "left_foot"}) {
    const auto* fz = csv.column(std::string(foot) + "_fz_n");
    if (fz == nullptr) continue;
    ContactTrack contact;
    contact.name = foot;
    for (std::size_t s = 0; s < robot.robot.contacts.size(); ++s) {
      if (robot.robot.contacts[s].name != foot) continue;
      contact.surface = static_cast<int>(s);
      contact.friction = robot.robot.contacts[s].friction;
      contact.type = "planar";
    }
    if (contact.surface < 0) continue;
    PointTrack centre;
    centre.name = "centre";
    centre.f = {std::vector<double>(csv.rows(), 0.0), std::vector<double>(csv.rows(), 0.0), *fz};
    contact.points.push_back(std::move(centre));
    for (const double f : *fz) contact.active.push_back(f > 1.0 ? 1.0 : 0.0);
    contact.has_forces = true;
    track.contacts.push_back(std::move(contact));
  }
  if (const auto* e = csv.column("tracking_error_rad"))
    add_series(track, "Tracking error", "worst joint |q_ref − q|", "rad", *e);
  if (const auto* d = csv.column("base_drift_m"))
    add_series(track, "Base drift and foot slip", "base drift", "m", *d);
  for (const char* foot : {"right_foot", "left_foot"}) {
    if (const auto* s = csv.column(std::string(foot) + "_slip_m"))
      add_series(track, "Base drift and foot slip", std::string(foot) + " slip", "m", *s);
  }
  if (const auto* tilt = csv.column("base_tilt_rad"))
    add_series(track, "Base tilt", "base tilt", "rad", *tilt);
  return track;
}

// ---------------------------------------------------------------------------------------------
// Kinematics with the model layer: the base placed on the floor when the file has no base pose,
// the centre of mass, contact points and normals where the file does not give them.

void complete_with_kinematics(Track& track, const ViewRobot& view_robot, json& com_out) {
  const model::Robot& robot = view_robot.robot;
  const model::Model& m = robot.model;
  model::Data data(m);
  const std::size_t samples = track.t.size();
  const std::size_t n = static_cast<std::size_t>(m.joint_count());
  Eigen::VectorXd q(m.joint_count());
  auto posture = [&](std::size_t i) {
    for (std::size_t j = 0; j < n; ++j) q(static_cast<Eigen::Index>(j)) = track.q[j][i];
  };

  // Contacts a motion does not give: every surface of the robot that touches the floor
  // (within 5 mm) at some sample, active while it does.
  const bool infer_contacts = !track.contacts_given && track.contacts.empty();
  if (infer_contacts) {
    for (std::size_t s = 0; s < robot.contacts.size(); ++s) {
      ContactTrack contact;
      contact.name = robot.contacts[s].name;
      contact.surface = static_cast<int>(s);
      contact.friction = robot.contacts[s].friction;
      contact.type = robot.contacts[s].type == model::ContactType::planar ? "planar" : "point";
      track.contacts.push_back(std::move(contact));
    }
  }
  // Points positioned by kinematics: the surface's frames (or its centre for replay's feet).
  for (auto& contact : track.contacts) {
    if (contact.surface < 0 || !contact.points.empty()) continue;
    for (const int frame : robot.contacts[static_cast<std::size_t>(contact.surface)].points) {
      PointTrack point;
      point.name = m.frames[static_cast<std::size_t>(frame)].name;
      contact.points.push_back(std::move(point));
    }
  }

  // Feet for placing a base the file does not give: the surfaces named *foot*.
  std::vector<int> sole_frames;
  for (const auto& surface : robot.contacts) {
    if (surface.name.find("foot") == std::string::npos) continue;
    sole_frames.insert(sole_frames.end(), surface.points.begin(), surface.points.end());
  }
  if (!track.base_given && sole_frames.empty()) {
    track.warnings.push_back("the robot " + view_robot.path +
                             " has no contact surface named *foot* to stand on: its base is drawn "
                             "at its half-sitting pose (a robot YAML gives one)");
  }
  if (!track.base_given) {
    for (auto& channel : track.base_p) channel.resize(samples);
    for (auto& channel : track.base_quat) channel.assign(samples, 0.0);
    track.base_quat[0].assign(samples, 1.0);
  }

  std::array<std::vector<double>, 3> com;
  for (auto& c : com) c.resize(samples);
  Eigen::Matrix3d oRf;
  Eigen::Vector3d oPf;
  for (std::size_t i = 0; i < samples; ++i) {
    posture(i);
    model::BaseState base;
    if (track.base_given) {
      Eigen::Quaterniond quat(track.base_quat[0][i], track.base_quat[1][i], track.base_quat[2][i],
                              track.base_quat[3][i]);
      if (!(quat.norm() > 1e-9)) {
        throw ViewerError(track.title + ": the base quaternion at t = " +
                          std::to_string(track.t[i]) + " s is zero");
      }
      base.R = quat.normalized().toRotationMatrix();
      base.p = {track.base_p[0][i], track.base_p[1][i], track.base_p[2][i]};
    } else {
      // Upright base above the half-sitting origin, lowered until the lowest sole point is on
      // the floor (z = 0).
      base.p = robot.half_sitting_base.p;
      base.R = robot.half_sitting_base.R;
      model::forward_kinematics(m, data, base, q);
      double lowest = std::numeric_limits<double>::infinity();
      for (const int frame : sole_frames) {
        model::frame_pose(m, data, frame, oRf, oPf);
        lowest = std::min(lowest, oPf.z());
      }
      if (std::isfinite(lowest)) base.p.z() -= lowest;
      const Eigen::Quaterniond quat(base.R);
      for (int k = 0; k < 3; ++k) track.base_p[static_cast<std::size_t>(k)][i] = base.p(k);
      track.base_quat[0][i] = quat.w();
      track.base_quat[1][i] = quat.x();
      track.base_quat[2][i] = quat.y();
      track.base_quat[3][i] = quat.z();
    }
    model::forward_kinematics(m, data, base, q);
    const Eigen::Vector3d& c = model::center_of_mass(m, data);
    for (int k = 0; k < 3; ++k) com[static_cast<std::size_t>(k)][i] = c(k);

    for (auto& contact : track.contacts) {
      for (auto& channel : contact.normal) channel.resize(samples, 0.0);
      contact.normal[2][i] = 1.0;
      if (contact.surface < 0) continue;
      const auto& surface = robot.contacts[static_cast<std::size_t>(contact.surface)];
      if (surface.type == model::ContactType::planar) {
        model::frame_pose(m, data, surface.frame, oRf, oPf);
        for (int k = 0; k < 3; ++k) contact.normal[static_cast<std::size_t>(k)][i] = oRf(k, 2);
      }
      if (contact.positions_given) continue;
      // Positions from kinematics (the file gives none).
      bool on_floor = true;
      for (std::size_t p = 0; p < contact.points.size(); ++p) {
        const int frame = contact.points.size() == surface.points.size()
                              ? surface.points[p]
                              : surface.frame;  // replay: one point at the sole centre
        model::frame_pose(m, data, frame, oRf, oPf);
        auto& point = contact.points[p];
        for (int k = 0; k < 3; ++k) {
          point.p[static_cast<std::size_t>(k)].resize(samples);
          point.p[static_cast<std::size_t>(k)][i] = oPf(k);
        }
        on_floor = on_floor && std::abs(oPf.z()) < 5e-3;
      }
      if (infer_contacts) contact.active.push_back(on_floor ? 1.0 : 0.0);
    }
  }
  if (infer_contacts) {
    std::erase_if(track.contacts, [](const ContactTrack& c) {
      return std::none_of(c.active.begin(), c.active.end(), [](double a) { return a > 0.5; });
    });
  }
  com_out = {rounded(com[0]), rounded(com[1]), rounded(com[2])};
}

// Joint torques a file does not give (a motion, a replay's references), by inverse dynamics of
// the motion as drawn: velocities and accelerations of the joints and the base position by finite
// differences (the base does not turn: motions and replays draw it upright), the wrench the base
// needs (RNEA) supplied by the active contacts' points through the paper's analytic distribution
// (appendix A, β = 1 per contact), then RNEA with those forces. A motion without forces gets the
// distributed forces too. Samples with no active contact, or points on one line, stay NaN.
void estimate_torques(Track& track, const model::Robot& robot) {
  const model::Model& m = robot.model;
  const std::size_t samples = track.t.size();
  const std::size_t n = static_cast<std::size_t>(m.joint_count());
  if (!track.tau.empty() || !m.floating_base || samples < 3) return;
  const bool give_forces = std::none_of(track.contacts.begin(), track.contacts.end(),
                                        [](const ContactTrack& c) { return c.has_forces; });
  for (auto& contact : track.contacts) {
    if (!give_forces || contact.surface < 0) continue;
    const auto& surface = robot.contacts[static_cast<std::size_t>(contact.surface)];
    if (contact.points.size() != surface.points.size()) continue;
    contact.has_forces = contact.forces_estimated = true;
    for (auto& point : contact.points)
      for (auto& channel : point.f) channel.assign(samples, 0.0);
  }
  track.tau.assign(n, std::vector<double>(samples, nan));
  track.tau_source = "inverse dynamics";

  const auto& t = track.t;
  // d/dt and d²/dt² of x at sample i: central differences over ±h, h = 20 ms or the spacing of
  // the samples if wider. A replay samples at 5 ms a motion given at 20 ms and interpolated
  // linearly: narrower differences would see its corners as spikes of acceleration.
  auto step = [&](std::size_t i) {
    double h = 0.02;
    if (i > 0) h = std::max(h, t[i] - t[i - 1]);
    if (i + 1 < samples) h = std::max(h, t[i + 1] - t[i]);
    return h;
  };
  auto rate = [&](const std::vector<double>& x, std::size_t i) {
    const double h = step(i);
    return (interpolate(t, x, t[i] + h) - interpolate(t, x, t[i] - h)) / (2.0 * h);
  };
  auto curvature = [&](const std::vector<double>& x, std::size_t i) {
    const double h = step(i);
    return (interpolate(t, x, t[i] + h) - 2.0 * x[i] + interpolate(t, x, t[i] - h)) / (h * h);
  };

  model::Data data(m);
  Eigen::VectorXd q(m.joint_count()), dq(m.joint_count()), ddq(m.joint_count());
  std::vector<model::ContactPoint> points;
  std::vector<std::pair<std::size_t, std::size_t>> owners;  // (contact, point) of each point
  std::vector<int> frames;
  std::vector<Eigen::Vector3d> forces_local;
  std::vector<model::PointForce> external;
  Eigen::Matrix3d oRf;
  Eigen::Vector3d oPf;
  for (std::size_t i = 0; i < samples; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const auto k = static_cast<Eigen::Index>(j);
      q(k) = track.q[j][i];
      dq(k) = rate(track.q[j], i);
      ddq(k) = curvature(track.q[j], i);
    }
    model::BaseState base;
    base.R = Eigen::Quaterniond(track.base_quat[0][i], track.base_quat[1][i], track.base_quat[2][i],
                                track.base_quat[3][i])
                 .normalized()
                 .toRotationMatrix();
    for (int k = 0; k < 3; ++k) {
      const auto& channel = track.base_p[static_cast<std::size_t>(k)];
      base.p(k) = channel[i];
      base.v(k) = rate(channel, i);
      base.a(k) = curvature(channel, i);
    }
    model::rnea(m, data, base, q, dq, ddq);
    const Eigen::Vector3d force = data.base_force_world, moment = data.base_moment_world;
    points.clear();
    owners.clear();
    frames.clear();
    for (std::size_t c = 0; c < track.contacts.size(); ++c) {
      const auto& contact = track.contacts[c];
      if (contact.surface < 0 || contact.active.size() <= i || !(contact.active[i] > 0.5)) continue;
      const auto& surface = robot.contacts[static_cast<std::size_t>(contact.surface)];
      for (std::size_t k = 0; k < surface.points.size(); ++k) {
        model::frame_pose(m, data, surface.points[k], oRf, oPf);
        model::ContactPoint point;
        point.p_world = oPf;
        if (surface.type == model::ContactType::planar) point.R_world = oRf;
        points.push_back(point);
        owners.emplace_back(c, k);
        frames.push_back(surface.points[k]);
      }
    }
    forces_local.assign(points.size(), Eigen::Vector3d::Zero());
    if (points.empty() ||
        !model::distribute_contact_forces<double>(points, base.p, force, moment, forces_local))
      continue;
    external.clear();
    for (std::size_t p = 0; p < points.size(); ++p) {
      const Eigen::Vector3d f_world = points[p].R_world * forces_local[p];
      external.push_back({frames[p], f_world});
      auto& contact = track.contacts[owners[p].first];
      if (give_forces && contact.has_forces) {
        for (int k = 0; k < 3; ++k)
          contact.points[owners[p].second].f[static_cast<std::size_t>(k)][i] = f_world(k);
      }
    }
    model::rnea(m, data, base, q, dq, ddq, external);
    for (std::size_t j = 0; j < n; ++j) track.tau[j][i] = data.tau(static_cast<Eigen::Index>(j));
  }
}

// ---------------------------------------------------------------------------------------------
// plan.json, read as mcpc reads it (planner::read_plan: the embedded scenario, checked against the
// plan): its robot with the scenario's contact frames and limit overrides, the scenario's
// obstacles, and its samples from planner::PlanSampler in this process.

// The viewer's robot from the scenario's: its URDF text read from the file the model came from.
ViewRobot scenario_view_robot(const model::Robot& robot) {
  ViewRobot r;
  r.robot = robot;
  r.path = robot.config_path;
  std::ifstream urdf(robot.model.source);
  if (!urdf) throw ViewerError("robot " + r.path + ": cannot read its URDF " + robot.model.source);
  std::stringstream text;
  text << urdf.rdbuf();
  r.urdf_text = text.str();
  return r;
}

// {name, type: box|cylinder|plane, size: box (x, y, z) | cylinder (radius, length) | plane [],
// position, quaternion (w x y z)}: what the page draws.
json obstacle_json(const planner::Obstacle& obstacle) {
  json size = json::array();
  std::string type = "plane";
  if (obstacle.type == planner::ObstacleType::box) {
    type = "box";
    size = {obstacle.size.x(), obstacle.size.y(), obstacle.size.z()};
  } else if (obstacle.type == planner::ObstacleType::cylinder) {
    type = "cylinder";
    size = {obstacle.size(0), obstacle.size(1)};
  }
  const Eigen::Quaterniond q(obstacle.R_world);
  return {{"name", obstacle.name},
          {"type", type},
          {"size", size},
          {"position", {obstacle.p_world.x(), obstacle.p_world.y(), obstacle.p_world.z()}},
          {"quaternion", {q.w(), q.x(), q.y(), q.z()}}};
}

// The page's rate for a plan (Hz): fine enough to play, small enough to embed.
constexpr double kPlanViewRate_hz = 100.0;

// `samples_path`: the CSV to show instead of the plan's own samples (a run's run.csv).
Track plan_track(const fs::path& plan_path, const ViewOptions& options, ViewRobot& robot_out,
                 const fs::path& samples_path = {}) {
  planner::Scenario scenario;
  planner::Plan plan;
  try {
    plan = planner::read_plan(plan_path.string(), scenario);
  } catch (const std::exception& error) {  // its message names the file and the field
    throw ViewerError(error.what());
  }
  robot_out =
      options.robot.empty() ? scenario_view_robot(scenario.robot) : load_view_robot(options.robot);
  Csv csv;
  if (samples_path.empty()) {
    std::ostringstream samples;
    try {
      planner::write_samples_csv(samples, plan, scenario, kPlanViewRate_hz);
    } catch (const std::exception& error) {
      throw ViewerError(plan_path.string() + ": cannot be sampled: " + error.what());
    }
    std::istringstream in(samples.str());
    csv = read_csv(in, plan_path.string() + " (sampled at 100 Hz)");
  } else {
    csv = read_csv_file(samples_path);
  }
  Track track = sample_track(csv, robot_out, samples_path.empty() ? "plan" : "run");
  for (const auto& obstacle : scenario.obstacles)
    track.obstacles.push_back(obstacle_json(obstacle));
  track.summary["scenario"] = plan.scenario_name;
  track.summary["duration_s"] = plan.duration();
  // The plan's other top-level scalars and its solver and verification summaries, as written.
  std::ifstream file(plan_path);
  const json document = json::parse(file, nullptr, false);
  if (document.is_object()) {
    for (const auto& [key, value] : document.items()) {
      if (value.is_primitive()) track.summary[key] = value;
    }
    for (const char* key : {"solver", "verification", "statistics"}) {
      if (document.contains(key) && document[key].is_object()) {
        for (const auto& [k, v] : document[key].items())
          if (v.is_primitive()) track.summary[std::string(key) + "." + k] = v;
      }
    }
  }
  return track;
}

json to_json(Track& track, const ViewRobot& robot, const fs::path& input) {
  json data;
  data["title"] = track.title;
  data["kind"] = track.kind;
  data["source"] = input.string();
  data["robot"] = robot_json(robot);
  json com;
  complete_with_kinematics(track, robot, com);
  estimate_torques(track, robot.robot);
  data["t"] = rounded(track.t);
  const auto names = robot.robot.model.joint_names();
  auto channels = [&](const std::vector<std::vector<double>>& per_joint) {
    json out = json::object();
    for (std::size_t j = 0; j < per_joint.size(); ++j) {
      if (std::all_of(per_joint[j].begin(), per_joint[j].end(),
                      [](double v) { return std::isnan(v); }))
        continue;
      out[names[j]] = rounded(per_joint[j]);
    }
    return out;
  };
  data["q"] = channels(track.q);
  data["q_measured"] = channels(track.q_measured);
  data["tau"] = channels(track.tau);
  data["tau_source"] = track.tau_source;
  data["base"] = {
      {"position", {rounded(track.base_p[0]), rounded(track.base_p[1]), rounded(track.base_p[2])}},
      {"quaternion",
       {rounded(track.base_quat[0]), rounded(track.base_quat[1]), rounded(track.base_quat[2]),
        rounded(track.base_quat[3])}},
      {"given", track.base_given}};
  data["com"] = com;
  json contacts = json::array();
  for (const auto& contact : track.contacts) {
    json points = json::array();
    for (const auto& point : contact.points) {
      json p = {{"name", point.name},
                {"p", {rounded(point.p[0]), rounded(point.p[1]), rounded(point.p[2])}}};
      if (contact.has_forces)
        p["f"] = {rounded(point.f[0]), rounded(point.f[1]), rounded(point.f[2])};
      points.push_back(p);
    }
    contacts.push_back(
        {{"name", contact.name},
         {"type", contact.type},
         {"friction", contact.friction},
         {"active", rounded(contact.active)},
         {"normal",
          {rounded(contact.normal[0]), rounded(contact.normal[1]), rounded(contact.normal[2])}},
         {"points", points},
         {"has_forces", contact.has_forces},
         {"forces_source", contact.forces_estimated ? "inverse dynamics" : "file"}});
  }
  data["contacts"] = contacts;
  data["obstacles"] = track.obstacles;
  data["series"] = track.series;
  data["summary"] = track.summary;
  data["warnings"] = track.warnings;
  data["error"] = nullptr;
  return data;
}

std::string robot_for(const ViewOptions& options) {
  return options.robot.empty() ? default_robot() : options.robot;
}

json load_view_data_or_throw(const fs::path& input, const ViewOptions& options) {
  std::error_code ec;
  if (!fs::exists(input, ec)) throw ViewerError(input.string() + ": no such file or directory");
  Track track;
  ViewRobot robot;
  if (fs::is_directory(input)) {
    if (fs::exists(input / "run.csv")) {
      // A run: its samples (planned and measured), with the robot and the obstacles of the plan
      // it ran when plan.json is beside it.
      if (fs::exists(input / "plan.json")) {
        track = plan_track(input / "plan.json", options, robot, input / "run.csv");
      } else {
        robot = load_view_robot(robot_for(options));
        track = sample_track(read_csv_file(input / "run.csv"), robot, "run");
      }
      std::ifstream summary(input / "run.json");
      const json run = summary ? json::parse(summary, nullptr, false) : json::object();
      if (run.is_object()) {
        for (const auto& [key, value] : run.items())
          if (value.is_primitive()) track.summary["run." + key] = value;
      }
    } else if (fs::exists(input / "plan.json")) {
      track = plan_track(input / "plan.json", options, robot);
    } else if (fs::exists(input / "replay.csv")) {
      robot = load_view_robot(robot_for(options));
      track = replay_track(input, robot);
    } else {
      throw ViewerError(input.string() +
                        ": a directory without plan.json, replay.csv or run.csv (not an output of "
                        "mcpc plan, replay or run)");
    }
  } else if (input.extension() == ".json") {
    track = plan_track(input, options, robot);
  } else {
    robot = load_view_robot(robot_for(options));
    const Csv csv = read_csv_file(input);
    const bool sampled = sampled_plan(csv);
    if (csv.find("tracking_error_rad") >= 0) {
      track =
          replay_track(input.parent_path().empty() ? fs::path(".") : input.parent_path(), robot);
    } else {
      track = sampled ? sample_track(csv, robot, "sample") : motion_track(csv, robot);
    }
  }
  track.title = input.filename().empty() ? input.parent_path().filename().string()
                                         : input.filename().string();
  return to_json(track, robot, input);
}

}  // namespace

json load_view_data(const fs::path& input, const ViewOptions& options) {
  try {
    return load_view_data_or_throw(input, options);
  } catch (const json::exception& error) {  // a plan.json field of the wrong type
    throw ViewerError(input.string() + ": " + error.what());
  }
}

json error_view_data(const fs::path& input, const std::string& message) {
  return {{"title", input.filename().string()},
          {"kind", "error"},
          {"source", input.string()},
          {"error", message}};
}

}  // namespace mcpc::viewer
