#include "mcpc/planner/shift.hpp"

#include <algorithm>
#include <map>
#include <optional>
#include <stdexcept>

namespace mcpc::planner {
namespace {

std::string describe(const VariableKey& key) {
  const char* const kinds[] = {"control point", "duration", "share at start", "share at end",
                               "placement component"};
  return std::string(kinds[key.kind]) + " (phase " + std::to_string(key.phase) + ", item " +
         std::to_string(key.item) + ", index " + std::to_string(key.index) + ")";
}

// A force share evolves linearly over its phase (docs/planner.md), so the share at the start of
// a window that starts later in the same phase is the previous solution's start and end shares
// interpolated at its start time. `from_start_s` is the time the keys of `from`'s first phase
// carry (first_phase_key_time). Empty when `key`
// is not such a share, or `from` does not start inside the same phase earlier.
std::optional<double> interpolated_share(const VariableKey& key, double from_start_s,
                                         const WarmStart& previous,
                                         const std::map<VariableKey, int>& from_var) {
  if (key.kind != VariableKey::share_start || !(from_start_s > 0.0) ||
      from_start_s >= key.start_time_s)
    return std::nullopt;
  VariableKey start = key, end = key, duration;
  start.start_time_s = from_start_s;
  end.kind = VariableKey::share_end;
  end.start_time_s = 0.0;
  duration.kind = VariableKey::duration;
  duration.phase = key.phase;
  duration.start_time_s = from_start_s;
  const auto a = from_var.find(start), b = from_var.find(end), d = from_var.find(duration);
  if (a == from_var.end() || b == from_var.end() || d == from_var.end()) return std::nullopt;
  const double T = previous.z(d->second);
  if (!(T > 0.0)) return std::nullopt;
  const double s = std::clamp((key.start_time_s - from_start_s) / T, 0.0, 1.0);
  return previous.z(a->second) + s * (previous.z(b->second) - previous.z(a->second));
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
  const double from_start_s = first_phase_key_time(from.scenario());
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
      if (const auto share = interpolated_share(to_vars[i], from_start_s, previous, from_var)) {
        warm.z(static_cast<Eigen::Index>(i)) = *share;
        ++out.shares_interpolated;
      }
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
