mcpc_add_test(mcpc_taylor_tests
  SOURCES test_taylor_scalar.cpp test_bernstein.cpp test_integrals_golden.cpp
  LIBS mcpc_taylor
  LABELS taylor
  TIMEOUT 120)

# `mcpc bench taylor`: Taylor RNEA and interval Jacobian on HRP-2 (needs the planner library).
if(TARGET mcpc_planner)
  mcpc_add_bench(taylor SOURCES ${CMAKE_SOURCE_DIR}/tests/bench/bench_taylor.cpp LIBS mcpc_planner)
endif()
