mcpc_add_test(mcpc_planner_tests
  SOURCES test_bspline.cpp test_interval_dynamics.cpp test_interval_jacobian.cpp test_truncation.cpp
          test_rnea_derivatives.cpp
  LIBS mcpc_planner
  LABELS planner
  TIMEOUT 180)

# A separate program: it counts allocations (tests/support/alloc_counter.hpp).
mcpc_add_test(mcpc_planner_allocation_tests
  SOURCES test_planner_allocation.cpp
  LIBS mcpc_planner mcpc_test_alloc_counter
  LABELS planner
  TIMEOUT 60)
