#include "mcpc/planner/shift.hpp"

#include <map>
#include <stdexcept>

namespace mcpc::planner {
namespace {

std::string describe(const VariableKey& key) {
  const char* const kinds[] = {"control point", "duration", "share at start", "share at end",
                               "placement component"};
  return std::string(kinds[key.kind]) + " (phase " + std::to_string(key.phase) + ", item " +
         std::to_string(key.item) + ", index " + std::to_string(key.index) + ")";
}

}  // namespace

WarmStart shift(const WarmStart& previous, const MotionProblem& from, const MotionProblem& to,
                const Eigen::VectorXd& tail, ShiftReport* report) {
  if (previous.z.size() != from.variable_count() ||
      previous.lambda.size() != from.constraint_count())
    throw std::invalid_argument("shift: the previous warm start is not a solution of `from`");
  if (tail.size() != to.variable_count())
    throw std::invalid_argument("shift: the tail needs " + std::to_string(to.variable_count()) +
                                " variables, got " + std::to_string(tail.size()));
  ShiftReport local;
  ShiftReport& out = report ? *report : local;
  out = {};
  const std::vector<VariableKey> from_vars = variable_keys(from), to_vars = variable_keys(to);
  std::map<VariableKey, int> from_var;
  for (std::size_t i = 0; i < from_vars.size(); ++i) from_var[from_vars[i]] = static_cast<int>(i);
  WarmStart warm;
  warm.z = tail;
  warm.z_lower = Eigen::VectorXd::Zero(tail.size());
  warm.z_upper = Eigen::VectorXd::Zero(tail.size());
  const bool has_bound_multipliers =
      previous.z_lower.size() == previous.z.size() && previous.z_upper.size() == previous.z.size();
  out.variables = static_cast<int>(to_vars.size());
  for (std::size_t i = 0; i < to_vars.size(); ++i) {
    const auto it = from_var.find(to_vars[i]);
    if (it == from_var.end()) {
      if (out.unmapped.size() < 8) out.unmapped.push_back("variable " + describe(to_vars[i]));
      continue;
    }
    const auto e = static_cast<Eigen::Index>(i);
    warm.z(e) = previous.z(it->second);
    if (has_bound_multipliers) {
      warm.z_lower(e) = previous.z_lower(it->second);
      warm.z_upper(e) = previous.z_upper(it->second);
    }
    ++out.variables_mapped;
  }
  const std::vector<RowKey> from_rows = row_keys(from), to_rows = row_keys(to);
  std::map<RowKey, int> from_row;
  for (std::size_t r = 0; r < from_rows.size(); ++r) from_row[from_rows[r]] = static_cast<int>(r);
  warm.lambda = Eigen::VectorXd::Zero(to.constraint_count());
  out.rows = static_cast<int>(to_rows.size());
  for (std::size_t r = 0; r < to_rows.size(); ++r) {
    const auto it = from_row.find(to_rows[r]);
    if (it == from_row.end()) {
      if (out.unmapped.size() < 16)
        out.unmapped.push_back("row " + to_rows[r].family + " phase " +
                               std::to_string(to_rows[r].phase) + " " + to_rows[r].what);
      continue;
    }
    warm.lambda(static_cast<Eigen::Index>(r)) = previous.lambda(it->second);
    ++out.rows_mapped;
  }
  return warm;
}

}  // namespace mcpc::planner
