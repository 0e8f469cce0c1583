#include "mcpc/mpc/solution_file.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

namespace mcpc::mpc {

void write_solution_file(const planner::WarmStart& solution, const std::string& path) {
  const auto list = [](const Eigen::VectorXd& v) {
    return std::vector<double>(v.data(), v.data() + v.size());
  };
  const nlohmann::json j = {{"z", list(solution.z)},
                            {"z_lower", list(solution.z_lower)},
                            {"z_upper", list(solution.z_upper)},
                            {"lambda", list(solution.lambda)}};
  std::ofstream out(path);
  out << j.dump() << "\n";
  if (!out) throw std::runtime_error(path + ": cannot write the solution");
}

planner::WarmStart read_solution_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read the solution");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    throw std::runtime_error(path + ": not a solution.json (not a JSON object)");
  const auto vector = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_array())
      throw std::runtime_error(path + ": not a solution.json (no list '" + key + "')");
    std::vector<double> v;
    try {
      v = j[key].get<std::vector<double>>();
    } catch (const nlohmann::json::exception&) {
      throw std::runtime_error(path + ": '" + key + "' is not a list of numbers");
    }
    return Eigen::VectorXd(
        Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  };
  planner::WarmStart w;
  w.z = vector("z");
  w.z_lower = vector("z_lower");
  w.z_upper = vector("z_upper");
  w.lambda = vector("lambda");
  if (w.z_lower.size() != w.z.size() || w.z_upper.size() != w.z.size())
    throw std::runtime_error(path + ": its bound multipliers do not match its " +
                             std::to_string(w.z.size()) + " variables");
  return w;
}

}  // namespace mcpc::mpc
