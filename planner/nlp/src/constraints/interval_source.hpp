// The interval sources a constraint row takes its terms from: per interval, each evaluates its
// outputs as order-N polynomials over the interval (their Bernstein control points ρ, or the
// knot's value on the grid), with ∂ρ/∂(interval parameters), its dependence structure and its
// truncation margins. The problem holds one evaluator of each source per phase and thread and
// chains their derivatives into the interval's local variables the same way for all.
//   dynamics:    IntervalEvaluator (interval_dynamics.hpp): joint torques, contact forces;
//   kinematics:  IntervalKinematics (interval_kinematics.hpp): frame positions, orientations;
//   collision:   IntervalCollisions (collision_source.hpp): per scenario collision pair its least
//                signed distance over the interval, from the kinematics' frame poses.
// A new source (the signed distances of planner/interval/interval_collision.hpp) is one more
// enumerator, evaluated beside these in motion_problem_impl.hpp. Private to planner/nlp.
#pragma once

namespace mcpc::planner::detail {

enum class IntervalSource : int { dynamics = 0, kinematics = 1, collision = 2 };
inline constexpr int kIntervalSources = 3;

inline constexpr int source_index(IntervalSource s) {
  return static_cast<int>(s);
}

}  // namespace mcpc::planner::detail
