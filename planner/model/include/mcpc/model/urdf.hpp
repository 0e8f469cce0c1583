// Loading a URDF into a Model (urdfdom), with checks that name the file, line and element of
// whatever is wrong: malformed XML, missing or invalid inertia, a moving link without mass, a
// zero-length axis, a kinematic loop, an unknown joint type, a missing link.
#pragma once

#include <string>
#include <vector>

#include "mcpc/model/model.hpp"

namespace mcpc::model {

struct LoadOptions {
  // A floating base (free-flyer root) or a base fixed to the world at the origin.
  bool floating_base = true;
  // Order of the actuated joints in q; empty: depth-first through the tree, children in the
  // order their joints appear in the file. A given order must name every actuated joint once and
  // keep every joint after the joints of its ancestors.
  std::vector<std::string> joint_order;
};

// Throws ModelError naming the file, line and element on bad input.
Model load_urdf(const std::string& path, const LoadOptions& options = {});

// The same from URDF text; `source` names it in messages.
Model load_urdf_string(const std::string& xml, const std::string& source,
                       const LoadOptions& options = {});

// Warnings of the last load on this thread (e.g. mesh collision geometry that was not loaded).
const std::vector<std::string>& last_load_warnings();

}  // namespace mcpc::model
