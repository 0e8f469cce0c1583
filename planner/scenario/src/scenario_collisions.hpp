// The scenario's `collisions:` section (docs/scenarios.md), read after the phases (the pairs'
// touching phases come from the placements). Internal to planner/scenario.
#pragma once

#include <optional>

#include "mcpc/model/config.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {

// Fills scenario.collision_pairs; throws ConfigError naming the entry (unknown link or obstacle, a
// link without collision primitives, a parent–child or excluded self pair, a cylinder obstacle).
void read_collisions(const std::optional<model::config::Node>& section, Scenario& scenario);

}  // namespace mcpc::planner
