#include "mcpc/planner/state.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "mcpc/model/spatial.hpp"
#include "mcpc/planner/base_coordinates.hpp"

namespace mcpc::planner {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream stream(line);
  std::string cell;
  while (std::getline(stream, cell, ',')) {
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
    out.push_back(cell);
  }
  return out;
}

// The unit vectors ω is made of (base_coordinates.hpp): ω = φ̇ a_x + θ̇ a_y + ψ̇ a_z.
Eigen::Matrix3d rate_matrix(double pitch, double yaw) {
  Eigen::Matrix3d A;
  A.col(0) << std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch), -std::sin(pitch);
  A.col(1) << -std::sin(yaw), std::cos(yaw), 0.0;
  A.col(2) << 0.0, 0.0, 1.0;
  return A;
}

}  // namespace

State state_from_sample(const PlanSample& sample) {
  State state;
  state.t_s = sample.t_s;
  state.base = sample.base;
  state.q = sample.q();
  state.v = sample.v();
  state.a = sample.a();
  state.has_accelerations = true;
  return state;
}

State read_state_csv(const std::string& path, const Scenario& scenario) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the state");
  std::string header_line, row_line, extra;
  if (!std::getline(in, header_line)) throw std::runtime_error(path + ": empty, expected a header");
  if (!std::getline(in, row_line) || row_line.empty())
    throw std::runtime_error(path + ": line 2: expected one row of values after the header");
  while (std::getline(in, extra))
    if (!extra.empty() && extra != "\r")
      throw std::runtime_error(path + ": more than one row (a state is one instant)");
  const std::vector<std::string> header = split(header_line), row = split(row_line);
  if (row.size() != header.size())
    throw std::runtime_error(path + ": line 2: " + std::to_string(row.size()) + " values for " +
                             std::to_string(header.size()) + " columns");
  std::map<std::string, double> values;
  for (std::size_t i = 0; i < header.size(); ++i) {
    const std::string& text = row[i];
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !std::isfinite(value))
      throw std::runtime_error(path + ": line 2, column " + header[i] + ": '" + text +
                               "' is not a finite number");
    values[header[i]] = value;
  }
  const auto has = [&](const std::string& name) { return values.count(name) > 0; };
  const auto get = [&](const std::string& name) {
    const auto it = values.find(name);
    if (it == values.end()) throw std::runtime_error(path + ": column " + name + " missing");
    return it->second;
  };
  const std::vector<std::string> joints = scenario.robot.model.joint_names();
  const int n = static_cast<int>(joints.size());
  State state;
  state.t_s = get("t_s");
  state.base.p = {get("base_x"), get("base_y"), get("base_z")};
  Eigen::Quaterniond quaternion(get("base_qw"), get("base_qx"), get("base_qy"), get("base_qz"));
  if (std::abs(quaternion.norm() - 1.0) > 1e-6)
    throw std::runtime_error(path + ": base_qw..base_qz: not a unit quaternion (norm " +
                             std::to_string(quaternion.norm()) + ")");
  state.base.R = quaternion.normalized().toRotationMatrix();
  state.base.v = {get("base_vx"), get("base_vy"), get("base_vz")};
  state.base.w = {get("base_wx"), get("base_wy"), get("base_wz")};
  state.q.resize(n);
  state.v.resize(n);
  state.a = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    state.q(j) = get("q_" + joints[static_cast<std::size_t>(j)]);
    state.v(j) = get("v_" + joints[static_cast<std::size_t>(j)]);
  }
  std::vector<std::string> accelerations = {"base_ax",  "base_ay",  "base_az",
                                            "base_dwx", "base_dwy", "base_dwz"};
  for (const std::string& joint : joints) accelerations.push_back("a_" + joint);
  int given = 0;
  for (const std::string& name : accelerations) given += has(name);
  if (given != 0 && given != static_cast<int>(accelerations.size()))
    throw std::runtime_error(path +
                             ": accelerations: give all of base_ax..base_dwz and a_* or none");
  if (given) {
    state.has_accelerations = true;
    state.base.a = {get("base_ax"), get("base_ay"), get("base_az")};
    state.base.dw = {get("base_dwx"), get("base_dwy"), get("base_dwz")};
    for (int j = 0; j < n; ++j) state.a(j) = get("a_" + joints[static_cast<std::size_t>(j)]);
  }
  return state;
}

void state_coordinates(const State& state, const Eigen::VectorXd& reference, Eigen::VectorXd& x,
                       Eigen::VectorXd& dx, Eigen::VectorXd* ddx) {
  const int n = static_cast<int>(state.q.size());
  if (reference.size() != kBaseCoordinates + n)
    throw std::invalid_argument("state_coordinates: reference needs " +
                                std::to_string(kBaseCoordinates + n) + " coordinates");
  x.resize(kBaseCoordinates + n);
  dx.resize(kBaseCoordinates + n);
  x.head<3>() = state.base.p;
  Eigen::Vector3d rpy = model::rpy_from_matrix(state.base.R);
  for (int i = 0; i < 3; ++i) {
    const double two_pi = 2.0 * std::numbers::pi;
    rpy(i) += two_pi * std::round((reference(3 + i) - rpy(i)) / two_pi);
  }
  x.segment<3>(3) = rpy;
  x.tail(n) = state.q;
  const Eigen::Matrix3d A = rate_matrix(rpy(1), rpy(2));
  if (std::abs(std::cos(rpy(1))) < 1e-6)
    throw std::invalid_argument("state: base pitch at ±π/2, its roll and yaw rates are undefined");
  dx.head<3>() = state.base.v;
  dx.segment<3>(3) = A.partialPivLu().solve(state.base.w);
  dx.tail(n) = state.v;
  if (ddx == nullptr || !state.has_accelerations) return;
  // ω̇ = A r̈ + (terms in the rates, base_coordinates.hpp): take them from the forward map at
  // zero second derivatives and solve for r̈.
  ddx->resize(kBaseCoordinates + n);
  ddx->head<3>() = state.base.a;
  ddx->segment<3>(3).setZero();
  ddx->tail(n) = state.a;
  const model::BaseState drift = base_state_from_coordinates<double>(x, dx, *ddx);
  ddx->segment<3>(3) = A.partialPivLu().solve(state.base.dw - drift.dw);
}

}  // namespace mcpc::planner
