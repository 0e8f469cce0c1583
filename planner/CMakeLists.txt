# mcpc_planner: the planner's parts, one folder each (ARCHITECTURE.md):
#   trajectory/  B-spline phases and their continuity (paper section 4.2, appendix B)
#   interval/    whole-body dynamics on one Taylor interval and its exact Jacobian
# planner/model (mcpc_model) and planner/taylor (mcpc_taylor) are added by the top-level
# CMakeLists before this folder.
add_library(mcpc_planner STATIC
  trajectory/src/bspline.cpp
  interval/src/interval_dynamics.cpp)
target_include_directories(mcpc_planner PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/trajectory/include
  ${CMAKE_CURRENT_SOURCE_DIR}/interval/include)
target_link_libraries(mcpc_planner PUBLIC mcpc_model mcpc_taylor Eigen3::Eigen PRIVATE mcpc_warnings)
