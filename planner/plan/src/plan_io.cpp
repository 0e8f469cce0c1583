// plan.json (docs/plans.md): writing, reading with the field named in every error, and the checks
// of a plan against its scenario.
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>

#include "mcpc/planner/base_coordinates.hpp"
#include "mcpc/planner/plan.hpp"

namespace mcpc::planner {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "mcpc-plan";
constexpr int kVersion = 1;

const char* discretisation_name(Discretisation d) {
  return d == Discretisation::taylor ? "taylor" : "grid";
}

// JSON has no infinity: a margin of a family with nothing to check is written as null.
json number_or_null(double value) {
  return std::isfinite(value) ? json(value) : json(nullptr);
}

json write_verification(const VerificationSummary& v) {
  json out = {{"verified", v.verified}};
  if (!v.verified) return out;
  out["passed"] = v.passed;
  out["rate_hz"] = v.rate_hz;
  out["samples"] = v.samples;
  json families = json::array();
  for (const auto& f : v.families)
    families.push_back({{"name", f.name},
                        {"unit", f.unit},
                        {"worst_margin", number_or_null(f.worst_margin)},
                        {"where", f.where},
                        {"violations", f.violations}});
  out["families"] = families;
  return out;
}

// Reads the fields of one plan.json, naming the file and the field's path in every error.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw std::runtime_error(file_ + ": " + path + ": " + what);
  }

  const json& member(const json& object, const std::string& path, const char* key) const {
    const std::string field = path.empty() ? key : path + "." + key;
    if (!object.is_object()) fail(path, "expected an object");
    const auto it = object.find(key);
    if (it == object.end()) fail(field, "missing");
    return *it;
  }
  static std::string field(const std::string& path, const char* key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string item(const std::string& path, std::size_t index) {
    return path + "[" + std::to_string(index) + "]";
  }

  double number(const json& value, const std::string& path) const {
    if (!value.is_number()) fail(path, "expected a number");
    const double x = value.get<double>();
    if (!std::isfinite(x)) fail(path, "expected a finite number");
    return x;
  }
  // A margin: a number, or null for +infinity.
  double margin(const json& value, const std::string& path) const {
    if (value.is_null()) return std::numeric_limits<double>::infinity();
    return number(value, path);
  }
  long integer(const json& value, const std::string& path) const {
    if (!value.is_number_integer()) fail(path, "expected an integer");
    return value.get<long>();
  }
  bool boolean(const json& value, const std::string& path) const {
    if (!value.is_boolean()) fail(path, "expected true or false");
    return value.get<bool>();
  }
  std::string string(const json& value, const std::string& path) const {
    if (!value.is_string()) fail(path, "expected a string");
    return value.get<std::string>();
  }
  const json& array(const json& value, const std::string& path, long size = -1) const {
    if (!value.is_array()) fail(path, "expected an array");
    if (size >= 0 && static_cast<long>(value.size()) != size)
      fail(path,
           "expected " + std::to_string(size) + " entries, got " + std::to_string(value.size()));
    return value;
  }

  double number_at(const json& object, const std::string& path, const char* key) const {
    return number(member(object, path, key), field(path, key));
  }
  long integer_at(const json& object, const std::string& path, const char* key) const {
    return integer(member(object, path, key), field(path, key));
  }
  std::string string_at(const json& object, const std::string& path, const char* key) const {
    return string(member(object, path, key), field(path, key));
  }
  bool boolean_at(const json& object, const std::string& path, const char* key) const {
    return boolean(member(object, path, key), field(path, key));
  }
  std::vector<double> numbers_at(const json& object, const std::string& path, const char* key,
                                 long size = -1) const {
    const std::string at = field(path, key);
    const json& values = array(member(object, path, key), at, size);
    std::vector<double> out;
    for (std::size_t i = 0; i < values.size(); ++i) out.push_back(number(values[i], item(at, i)));
    return out;
  }

 private:
  std::string file_;
};

SolverReport read_solver(const Reader& r, const json& j, const std::string& path) {
  SolverReport s;
  s.status = r.string_at(j, path, "status");
  s.success = r.boolean_at(j, path, "success");
  s.iterations = static_cast<int>(r.integer_at(j, path, "iterations"));
  s.seconds = r.number_at(j, path, "seconds");
  s.variables = static_cast<int>(r.integer_at(j, path, "variables"));
  s.constraints = static_cast<int>(r.integer_at(j, path, "constraints"));
  s.cost = r.number_at(j, path, "cost");
  s.constraint_violation = r.number_at(j, path, "constraint_violation");
  s.margin_rounds = static_cast<int>(r.integer_at(j, path, "margin_rounds"));
  const std::string time = Reader::field(path, "time_s");
  const json& t = r.member(j, path, "time_s");
  s.interval_seconds = r.number_at(t, time, "interval_evaluation");
  s.nlp_seconds = r.number_at(t, time, "nlp");
  s.solver_seconds = r.number_at(t, time, "solver");
  return s;
}

VerificationSummary read_verification(const Reader& r, const json& j, const std::string& path) {
  VerificationSummary v;
  v.verified = r.boolean_at(j, path, "verified");
  if (!v.verified) return v;
  v.passed = r.boolean_at(j, path, "passed");
  v.rate_hz = r.number_at(j, path, "rate_hz");
  v.samples = r.integer_at(j, path, "samples");
  const std::string at = Reader::field(path, "families");
  const json& families = r.array(r.member(j, path, "families"), at);
  for (std::size_t i = 0; i < families.size(); ++i) {
    const std::string fp = Reader::item(at, i);
    VerificationSummary::Family f;
    f.name = r.string_at(families[i], fp, "name");
    f.unit = r.string_at(families[i], fp, "unit");
    f.worst_margin =
        r.margin(r.member(families[i], fp, "worst_margin"), Reader::field(fp, "worst_margin"));
    f.where = r.string_at(families[i], fp, "where");
    f.violations = r.integer_at(families[i], fp, "violations");
    v.families.push_back(f);
  }
  return v;
}

}  // namespace

std::vector<std::string> coordinate_names(const model::Model& model) {
  std::vector<std::string> names = {"base_x",    "base_y",     "base_z",
                                    "base_roll", "base_pitch", "base_yaw"};
  for (const auto& joint : model.joint_names()) names.push_back(joint);
  return names;
}

SplineTrajectory Plan::trajectory() const {
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> free_points;
  for (std::size_t k = 0; k < phases.size(); ++k) {
    durations.push_back(phases[k].duration_s);
    const Eigen::MatrixXd& points = phases[k].control_points;
    free_points.push_back(k == 0 ? points : points.rightCols(kFreeControlPointsAfterFirstPhase));
  }
  return SplineTrajectory(static_cast<int>(coordinate_names.size()), durations, free_points);
}

double Plan::duration() const {
  double total = 0.0;
  for (const auto& phase : phases) total += phase.duration_s;
  return total;
}

void write_plan(const Plan& plan, const std::string& path) {
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["scenario"] = {
      {"name", plan.scenario_name}, {"file", plan.scenario_file}, {"text", plan.scenario_text}};
  j["robot"] = {{"name", plan.robot}, {"file", plan.robot_file}};
  if (!plan.robot_digest.empty()) j["robot"]["digest"] = plan.robot_digest;
  j["discretisation"] = discretisation_name(plan.discretisation);
  j["taylor_order"] = plan.taylor_order;
  j["coordinates"] = plan.coordinate_names;
  json phases = json::array();
  for (const auto& phase : plan.phases) {
    json points = json::array();
    for (Eigen::Index c = 0; c < phase.control_points.rows(); ++c) {
      json row = json::array();
      for (Eigen::Index i = 0; i < phase.control_points.cols(); ++i)
        row.push_back(phase.control_points(c, i));
      points.push_back(row);
    }
    phases.push_back({{"duration_s", phase.duration_s},
                      {"control_points", points},
                      {"share_start", phase.share_start},
                      {"share_end", phase.share_end}});
  }
  j["phases"] = phases;
  json placements = json::array();
  for (const auto& pose : plan.placements)
    placements.push_back(json::array({pose(0), pose(1), pose(2), pose(3), pose(4), pose(5)}));
  j["placements"] = placements;
  const SolverReport& s = plan.solver;
  j["solver"] = {{"status", s.status},
                 {"success", s.success},
                 {"iterations", s.iterations},
                 {"seconds", s.seconds},
                 {"variables", s.variables},
                 {"constraints", s.constraints},
                 {"cost", s.cost},
                 {"constraint_violation", s.constraint_violation},
                 {"margin_rounds", s.margin_rounds},
                 {"time_s",
                  {{"interval_evaluation", s.interval_seconds},
                   {"nlp", s.nlp_seconds},
                   {"solver", s.solver_seconds}}}};
  j["verification"] = write_verification(plan.verification);
  if (plan.window.active) {
    const PlanWindow& w = plan.window;
    const auto vector = [](const Eigen::VectorXd& v) {
      return std::vector<double>(v.data(), v.data() + v.size());
    };
    j["window"] = {{"first_phase", w.first_phase},
                   {"phase_count", w.phase_count},
                   {"start_time_s", w.start_time_s},
                   {"elapsed_s", w.elapsed_s},
                   {"start", {{"x", vector(w.x)}, {"dx", vector(w.dx)}, {"ddx", vector(w.ddx)}}}};
    if (w.footstep_region_m > 0.0) j["window"]["footstep_region_m"] = w.footstep_region_m;
  }

  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  // dump() writes doubles with 17 significant digits: reading gives the same bits back.
  out << j.dump(1) << "\n";
  if (!out) throw std::runtime_error(path + ": write failed");
}

Plan read_plan(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the plan");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw std::runtime_error(path + ": not JSON: " + e.what());
  }
  const Reader r(path);
  if (!j.is_object()) r.fail("(top level)", "expected an object");
  if (r.string_at(j, "", "format") != kFormat)
    r.fail("format", std::string("expected \"") + kFormat + "\"");
  if (r.integer_at(j, "", "version") != kVersion)
    r.fail("version", "expected " + std::to_string(kVersion));

  Plan plan;
  const json& scenario = r.member(j, "", "scenario");
  plan.scenario_name = r.string_at(scenario, "scenario", "name");
  plan.scenario_file = r.string_at(scenario, "scenario", "file");
  plan.scenario_text = r.string_at(scenario, "scenario", "text");
  const json& robot = r.member(j, "", "robot");
  plan.robot = r.string_at(robot, "robot", "name");
  plan.robot_file = r.string_at(robot, "robot", "file");
  if (robot.contains("digest")) plan.robot_digest = r.string_at(robot, "robot", "digest");
  const std::string discretisation = r.string_at(j, "", "discretisation");
  if (discretisation == "taylor")
    plan.discretisation = Discretisation::taylor;
  else if (discretisation == "grid")
    plan.discretisation = Discretisation::grid;
  else
    r.fail("discretisation", "expected taylor or grid, got '" + discretisation + "'");
  plan.taylor_order = static_cast<int>(r.integer_at(j, "", "taylor_order"));

  const json& names = r.array(r.member(j, "", "coordinates"), "coordinates");
  if (names.size() < static_cast<std::size_t>(kBaseCoordinates))
    r.fail("coordinates", "expected the 6 base coordinates and the joints");
  for (std::size_t i = 0; i < names.size(); ++i)
    plan.coordinate_names.push_back(r.string(names[i], Reader::item("coordinates", i)));
  const long coordinates = static_cast<long>(names.size());

  const json& phases = r.array(r.member(j, "", "phases"), "phases");
  if (phases.empty()) r.fail("phases", "expected at least one phase");
  for (std::size_t k = 0; k < phases.size(); ++k) {
    const std::string at = Reader::item("phases", k);
    PlanPhase phase;
    phase.duration_s = r.number_at(phases[k], at, "duration_s");
    if (!(phase.duration_s > 0.0)) r.fail(at + ".duration_s", "expected a positive duration");
    const std::string points_at = at + ".control_points";
    const json& points = r.array(r.member(phases[k], at, "control_points"), points_at, coordinates);
    phase.control_points.resize(coordinates, kControlPointsPerPhase);
    for (long c = 0; c < coordinates; ++c) {
      const std::string row_at = Reader::item(points_at, static_cast<std::size_t>(c));
      const json& row =
          r.array(points[static_cast<std::size_t>(c)], row_at, kControlPointsPerPhase);
      for (int i = 0; i < kControlPointsPerPhase; ++i)
        phase.control_points(c, i) = r.number(row[static_cast<std::size_t>(i)],
                                              Reader::item(row_at, static_cast<std::size_t>(i)));
    }
    phase.share_start = r.numbers_at(phases[k], at, "share_start");
    phase.share_end =
        r.numbers_at(phases[k], at, "share_end", static_cast<long>(phase.share_start.size()));
    plan.phases.push_back(std::move(phase));
  }
  // The shared control points must be the ones continuity gives (plan.hpp), or the stored
  // trajectory and the resampled one would differ.
  const SplineTrajectory trajectory = plan.trajectory();
  for (int k = 1; k < trajectory.phase_count(); ++k) {
    const Eigen::MatrixXd& stored = plan.phases[static_cast<std::size_t>(k)].control_points;
    const Eigen::MatrixXd& computed = trajectory.control_points(k);
    for (Eigen::Index c = 0; c < stored.rows(); ++c)
      for (int i = 0; i < kSharedControlPoints; ++i)
        if (std::abs(stored(c, i) - computed(c, i)) > 1e-9 * (1.0 + std::abs(computed(c, i))))
          r.fail("phases[" + std::to_string(k) + "].control_points[" + std::to_string(c) + "][" +
                     std::to_string(i) + "]",
                 "shared control point differs from C² continuity with the previous phase");
  }

  const json& placements = r.array(r.member(j, "", "placements"), "placements");
  for (std::size_t p = 0; p < placements.size(); ++p) {
    const std::string at = Reader::item("placements", p);
    const json& pose = r.array(placements[p], at, 6);
    Eigen::Matrix<double, 6, 1> value;
    for (int c = 0; c < 6; ++c)
      value(c) = r.number(pose[static_cast<std::size_t>(c)],
                          Reader::item(at, static_cast<std::size_t>(c)));
    plan.placements.push_back(value);
  }
  plan.solver = read_solver(r, r.member(j, "", "solver"), "solver");
  plan.verification = read_verification(r, r.member(j, "", "verification"), "verification");
  if (j.contains("window")) {
    const json& w = r.member(j, "", "window");
    PlanWindow& window = plan.window;
    window.active = true;
    window.first_phase = static_cast<int>(r.integer_at(w, "window", "first_phase"));
    window.phase_count = static_cast<int>(r.integer_at(w, "window", "phase_count"));
    window.start_time_s = r.number_at(w, "window", "start_time_s");
    window.elapsed_s = r.number_at(w, "window", "elapsed_s");
    if (w.contains("footstep_region_m"))
      window.footstep_region_m = r.number_at(w, "window", "footstep_region_m");
    if (window.phase_count != static_cast<int>(plan.phases.size()))
      r.fail("window.phase_count",
             "expected the plan's " + std::to_string(plan.phases.size()) + " phases");
    const json& start = r.member(w, "window", "start");
    const auto vector = [&](const char* key) {
      const std::vector<double> v = r.numbers_at(start, "window.start", key, coordinates);
      return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), coordinates));
    };
    window.x = vector("x");
    window.dx = vector("dx");
    window.ddx = vector("ddx");
  }
  return plan;
}

void check_plan(const Plan& plan, const Scenario& scenario, const std::string& where) {
  const auto fail = [&](const std::string& field, const std::string& what) {
    throw std::runtime_error(where + ": " + field + ": " + what);
  };
  const std::vector<std::string> expected = coordinate_names(scenario.robot.model);
  if (plan.coordinate_names.size() != expected.size())
    fail("coordinates", "expected " + std::to_string(expected.size()) + " names (6 base and the " +
                            "joints of robot '" + scenario.robot.model.name + "'), got " +
                            std::to_string(plan.coordinate_names.size()));
  for (std::size_t i = 0; i < expected.size(); ++i)
    if (plan.coordinate_names[i] != expected[i])
      fail("coordinates[" + std::to_string(i) + "]",
           "expected '" + expected[i] + "', got '" + plan.coordinate_names[i] + "'");
  if (plan.phases.size() != scenario.phases.size())
    fail("phases", "expected " + std::to_string(scenario.phases.size()) +
                       " phases (the scenario's), got " + std::to_string(plan.phases.size()));
  const auto coordinates = static_cast<Eigen::Index>(expected.size());
  for (std::size_t k = 0; k < plan.phases.size(); ++k) {
    const std::string at = "phases[" + std::to_string(k) + "]";
    const PlanPhase& phase = plan.phases[k];
    if (!(phase.duration_s > 0.0) || !std::isfinite(phase.duration_s))
      fail(at + ".duration_s", "expected a positive duration");
    if (phase.control_points.rows() != coordinates ||
        phase.control_points.cols() != kControlPointsPerPhase)
      fail(at + ".control_points", "expected " + std::to_string(coordinates) + "x" +
                                       std::to_string(kControlPointsPerPhase) + " control points");
    if (!phase.control_points.allFinite()) fail(at + ".control_points", "expected finite values");
    const std::size_t active = scenario.phases[k].placements.size();
    for (const auto* shares : {&phase.share_start, &phase.share_end}) {
      const std::string field = at + (shares == &phase.share_start ? ".share_start" : ".share_end");
      if (shares->size() != active)
        fail(field, "expected " + std::to_string(active) +
                        " shares (one per active placement of the phase), got " +
                        std::to_string(shares->size()));
      for (std::size_t i = 0; i < active; ++i)
        if (!((*shares)[i] >= 0.0) || !std::isfinite((*shares)[i]))
          fail(field + "[" + std::to_string(i) + "]", "expected a finite share σ ≥ 0");
    }
  }
  if (plan.placements.size() != scenario.placements.size())
    fail("placements", "expected " + std::to_string(scenario.placements.size()) +
                           " poses (one per placement of the scenario), got " +
                           std::to_string(plan.placements.size()));
  for (std::size_t p = 0; p < plan.placements.size(); ++p)
    if (!plan.placements[p].allFinite())
      fail("placements[" + std::to_string(p) + "]", "expected finite values");
  if (!plan.robot.empty() && plan.robot != scenario.robot.model.name)
    fail("robot.name", "plan is for robot '" + plan.robot + "', the scenario's is '" +
                           scenario.robot.model.name + "'");
}

}  // namespace mcpc::planner
