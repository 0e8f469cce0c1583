// Loading a URDF into a Model (urdfdom), with checks that name the file, line and element of
// whatever is wrong: malformed XML, missing or invalid inertia, a moving link without mass, a
// zero-length axis, a kinematic loop, an unknown joint type, a missing link.
#pragma once

#include <string>
#include <vector>

#include "mcpc/model/model.hpp"

namespace mcpc::model {

// What to do with a link whose principal moments miss the triangle inequality I1 + I2 >= I3 by a
// few percent (up to 10 % of I3), as CAD exports do: load it and warn once for all such links,
// refuse the file, or raise I3 to I1 + I2 (MuJoCo's balanceinertia) and warn. A larger
// violation, non-positive-definite inertia and bad masses are always errors.
enum class InertiaCheck { warn, error, balance };

// "warn" | "error" | "balance"; throws ConfigError naming `where` otherwise.
InertiaCheck parse_inertia_check(const std::string& text, const std::string& where);

struct LoadOptions {
  // A floating base (free-flyer root) or a base fixed to the world at the origin.
  bool floating_base = true;
  // Order of the actuated joints in q; empty: depth-first through the tree, children in the
  // order their joints appear in the file. A given order must name every actuated joint once and
  // keep every joint after the joints of its ancestors.
  std::vector<std::string> joint_order;
  InertiaCheck inertia = InertiaCheck::warn;
  // The warning about mesh collision geometry names every link, not only the first few.
  bool all_warnings = false;
};

// Throws ModelError naming the file, line and element on bad input.
Model load_urdf(const std::string& path, const LoadOptions& options = {});

// The same from URDF text; `source` names it in messages.
Model load_urdf_string(const std::string& xml, const std::string& source,
                       const LoadOptions& options = {});

// Warnings of the last load on this thread, one line per kind: links whose principal moments
// miss the triangle inequality (names and the size of each violation), links with mesh collision
// geometry that was not loaded.
const std::vector<std::string>& last_load_warnings();

}  // namespace mcpc::model
