# mcpc_planner: B-spline trajectories and phases, Taylor-interval constraint evaluation with exact
# Jacobians, NLP assembly. planner/model (mcpc_model) and planner/taylor (mcpc_taylor) are added by
# the top-level CMakeLists before this folder.
add_library(mcpc_planner STATIC
  src/bspline.cpp
  src/interval_dynamics.cpp)
target_include_directories(mcpc_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcpc_planner PUBLIC mcpc_model mcpc_taylor Eigen3::Eigen PRIVATE mcpc_warnings)
