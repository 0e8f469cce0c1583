// Window problems kept by shape and re-used (docs/windows.md): the preview controller's windows
// of one shape — the same scenario phases from the same kind of start (inside its first phase or
// at its boundary), the same placements and rows — differ only in data (the start state, the
// remainder, measured placements), so a problem built for one takes the next by
// MotionProblem::rebase: no rebuild of its structure, evaluators, workspaces or threads, and its
// truncation margins carried interval by interval (option). The problems of one shape share one
// ProblemShape (MotionProblem::shape), built by the first.
//
// A problem handed out is the caller's until it drops its std::shared_ptr; the cache then hands
// it out again. A shape whose problems are all held gets one more (two are usual: the executing
// window's, from which the next is shifted, and the candidate's). Not thread-safe: one caller.
#pragma once

#include <map>
#include <memory>
#include <tuple>
#include <vector>

#include "mcpc/planner/motion_problem.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {

class ProblemCache {
 public:
  explicit ProblemCache(ProblemOptions options, bool keep_margins = true)
      : options_(options), keep_margins_(keep_margins) {}

  // A problem for `scenario` (a window cut, or a whole scenario): a free one of its shape rebased
  // onto it, else a new one (kept for later). Throws as MotionProblem::create does.
  std::shared_ptr<MotionProblem> acquire(const Scenario& scenario);

  struct Counts {
    long built = 0;    // problems created
    long rebased = 0;  // hand-outs that re-used one
  };
  Counts counts() const { return counts_; }
  int size() const;  // problems kept
  const ProblemOptions& options() const { return options_; }

 private:
  // first phase, phase count, started inside the phase; the rest is checked by rebase().
  using Key = std::tuple<int, int, bool>;
  static Key key_of(const Scenario& scenario);

  ProblemOptions options_;
  bool keep_margins_;
  std::map<Key, std::vector<std::shared_ptr<MotionProblem>>> problems_;
  Counts counts_;
};

}  // namespace mcpc::planner
