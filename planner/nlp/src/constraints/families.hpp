// The families (one per file of this folder); families.cpp registers them in order.
// Private to planner/nlp.
#pragma once

#include <memory>

#include "constraint_family.hpp"
#include "layout_row_family.hpp"

namespace mcpc::planner::detail {

std::unique_ptr<RowFamily> make_torque_rows();
std::unique_ptr<RowFamily> make_normal_force_rows();
std::unique_ptr<RowFamily> make_friction_rows();
std::unique_ptr<RowFamily> make_contact_position_rows();
std::unique_ptr<RowFamily> make_contact_orientation_rows();
std::unique_ptr<RowFamily> make_swing_clearance_rows();
std::unique_ptr<RowFamily> make_collision_rows();

const LayoutRowFamily& joint_position_rows();
const LayoutRowFamily& joint_velocity_rows();
const LayoutRowFamily& final_rest_rows();
const LayoutRowFamily& share_sum_rows();

}  // namespace mcpc::planner::detail
