// `mcpc run --inject-fault` (app/cmd_run.cpp): which cycles of the preview controller get an
// unsolvable window. Header-only, so that its test (tests/mpc/test_fault_injection.cpp) needs no
// app library.
#pragma once

#include <cstdint>
#include <limits>
#include <regex>
#include <stdexcept>
#include <string>

namespace mcpc::app {

// Test hook (--inject-fault, docs/run.md): the windows of some cycles made unsolvable. Their
// placements (all of them, the stance ones included) are moved 0.4 m forward after the window is
// built: the measured feet are then 0.4 m from where the window's contacts must be, and the solver
// ends without a solution (infeasible, or stopped infeasible at its deadline). The controller
// must drop the window, keep the executing plan and recover once the windows are solvable again.
//   all-replans          every cycle's window
//   unreachable@T0-T1    the cycles whose measured state's motion time t is in [T0, T1)
//   unreachable#N0-N1    cycles N0 to N1 (1 is the run's first cycle), both included
struct FaultInjection {
  bool active = false;
  bool by_cycle = false;
  double from = 0.0, to = 0.0;  // motion time [from, to), or cycle numbers [from, to]

  bool applies(double t_s, std::uint64_t cycle) const {
    if (!active) return false;
    if (by_cycle) return static_cast<double>(cycle) >= from && static_cast<double>(cycle) <= to;
    return t_s >= from && t_s < to;
  }
  static constexpr double kShift_m = 0.4;
};

inline FaultInjection parse_fault(const std::string& text) {
  FaultInjection f;
  if (text.empty()) return f;
  f.active = true;
  if (text == "all-replans") {
    f.from = -std::numeric_limits<double>::infinity();
    f.to = std::numeric_limits<double>::infinity();
    return f;
  }
  static const std::regex form(R"(^unreachable([@#])([0-9]+(\.[0-9]*)?)-([0-9]+(\.[0-9]*)?)$)");
  std::smatch m;
  if (!std::regex_match(text, m, form)) {
    throw std::invalid_argument("--inject-fault " + text +
                                ": expected all-replans, unreachable@T0-T1 (motion time, s) or "
                                "unreachable#N0-N1 (cycle numbers, from 1)");
  }
  f.by_cycle = m[1] == "#";
  f.from = std::stod(m[2]);
  f.to = std::stod(m[4]);
  if (f.by_cycle && (m[3].matched || m[5].matched || f.from < 1.0))
    throw std::invalid_argument("--inject-fault " + text +
                                ": cycle numbers are whole numbers from 1");
  if (f.to < f.from)
    throw std::invalid_argument("--inject-fault " + text + ": the range ends before it starts");
  return f;
}

}  // namespace mcpc::app
