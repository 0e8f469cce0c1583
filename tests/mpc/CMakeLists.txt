# The mpc layer: the reference sampler (exact against planner::PlanSampler, plan switches at sample
# boundaries, stream gaps of a stalled sampler, no allocation in its cycle).
mcpc_add_test(mcpc_mpc_tests
  SOURCES test_reference_sampler.cpp
  LIBS mcpc_mpc mcpc_test_alloc_counter
  LABELS mpc
  TIMEOUT 120)
target_include_directories(mcpc_mpc_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/planner)
