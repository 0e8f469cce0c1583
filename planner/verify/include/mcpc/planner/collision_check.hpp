// The verifier's collision distances: every member of every scenario collision pair
// (collision::ScenarioPairs) evaluated with FCL at the bodies' poses, independent of the
// optimiser's closed-form distances. Signed: FCL's distance when apart, minus the depth of FCL's
// collision test when they overlap (collision_check.cpp says which FCL paths and why).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "mcpc/collision/scenario_pairs.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {

class FclCollisionCheck {
 public:
  explicit FclCollisionCheck(const Scenario& scenario);
  ~FclCollisionCheck();
  FclCollisionCheck(const FclCollisionCheck&) = delete;
  FclCollisionCheck& operator=(const FclCollisionCheck&) = delete;

  std::size_t size() const;
  // Signed distance of every pair (the smallest over its members), m; `out` resized to size().
  // With `wanted`, only the pairs it marks (the others: NaN).
  void distances(const std::vector<Eigen::Matrix3d>& oR, const std::vector<Eigen::Vector3d>& oP,
                 std::vector<double>& out, const std::vector<bool>* wanted = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mcpc::planner
