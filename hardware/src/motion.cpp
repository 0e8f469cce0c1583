#include "mcpc/hardware/motion.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace mcpc::hardware {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) {
    const auto begin = cell.find_first_not_of(" \t\r");
    const auto end = cell.find_last_not_of(" \t\r");
    cells.push_back(begin == std::string::npos ? "" : cell.substr(begin, end - begin + 1));
  }
  return cells;
}

double interpolate(const std::vector<double>& t, const std::vector<double>& x, double time) {
  if (time <= t.front()) return x.front();
  if (time >= t.back()) return x.back();
  const auto upper = std::upper_bound(t.begin(), t.end(), time);
  const auto i = static_cast<std::size_t>(upper - t.begin());
  const double s = (time - t[i - 1]) / (t[i] - t[i - 1]);
  return x[i - 1] + s * (x[i] - x[i - 1]);
}

}  // namespace

Motion load_motion(const std::string& path, const std::vector<std::string>& joints) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error(path + ": cannot open the motion file");
  Motion motion;
  motion.source = path;
  std::string line;
  int line_number = 0;
  std::vector<std::pair<std::vector<Motion::Channel>*, std::size_t>> columns;  // per column > 0
  // (null: an ignored column)
  bool have_header = false;
  while (std::getline(file, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos)
      continue;
    const auto cells = split(line);
    const std::string where = path + ":" + std::to_string(line_number);
    if (!have_header) {
      if (cells.empty() || cells[0] != "t_s")
        throw std::runtime_error(where + ": first column must be t_s");
      for (std::size_t c = 1; c < cells.size(); ++c) {
        const std::string& name = cells[c];
        std::vector<Motion::Channel>* kind = nullptr;
        std::string joint;
        if (name.rfind("q_", 0) == 0) {
          kind = &motion.position;
          joint = name.substr(2);
        } else if (name.rfind("v_", 0) == 0) {
          kind = &motion.velocity;
          joint = name.substr(2);
        } else if (name.rfind("tau_", 0) == 0) {
          kind = &motion.torque;
          joint = name.substr(4);
        } else {
          // Any other column (`mcpc sample`'s base, a_, phase, contact columns) is ignored.
          columns.emplace_back(nullptr, 0);
          continue;
        }
        const auto it = std::find(joints.begin(), joints.end(), joint);
        if (it == joints.end()) throw std::runtime_error(where + ": unknown joint '" + joint + "'");
        kind->push_back(Motion::Channel{static_cast<std::size_t>(it - joints.begin()), {}});
        columns.emplace_back(kind, kind->size() - 1);
      }
      have_header = true;
      continue;
    }
    if (cells.size() != columns.size() + 1) {
      throw std::runtime_error(where + ": " + std::to_string(cells.size()) +
                               " values, header has " + std::to_string(columns.size() + 1));
    }
    std::vector<double> values;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      std::size_t used = 0;
      double value = 0.0;
      try {
        value = std::stod(cells[c], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != cells[c].size() || cells[c].empty() || !std::isfinite(value)) {
        throw std::runtime_error(where + ": column " + std::to_string(c + 1) + ": '" + cells[c] +
                                 "' is not a finite number");
      }
      values.push_back(value);
    }
    if (motion.t_s.empty() ? values[0] != 0.0 : values[0] <= motion.t_s.back()) {
      throw std::runtime_error(where + ": t_s must start at 0 and increase strictly");
    }
    motion.t_s.push_back(values[0]);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (columns[c].first != nullptr)
        (*columns[c].first)[columns[c].second].samples.push_back(values[c + 1]);
    }
  }
  if (motion.t_s.empty()) throw std::runtime_error(path + ": no samples");
  return motion;
}

void sample_motion(const Motion& motion, double t_s, std::span<double> q, std::span<double> v,
                   std::span<double> tau) {
  std::fill(v.begin(), v.end(), 0.0);
  std::fill(tau.begin(), tau.end(), 0.0);
  for (const auto& c : motion.position) q[c.joint] = interpolate(motion.t_s, c.samples, t_s);
  for (const auto& c : motion.velocity) v[c.joint] = interpolate(motion.t_s, c.samples, t_s);
  for (const auto& c : motion.torque) tau[c.joint] = interpolate(motion.t_s, c.samples, t_s);
}

}  // namespace mcpc::hardware
