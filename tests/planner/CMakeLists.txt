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

# The NLP: derivatives against finite differences, and the small shipped scenarios planned cold
# and verified (the tests named *Solves* are left out of the sanitizer stage: minutes at -O1).
mcpc_add_test(mcpc_nlp_tests
  SOURCES test_motion_problem.cpp test_kkt_late_iterations.cpp
  LIBS mcpc_ipopt mcpc_verify
  LABELS planner
  TIMEOUT 900)
# The collision family inside the NLP: its rows, Jacobian, pruning, and the weight shift planned
# with it and verified (docs/collisions.md).
mcpc_add_test(mcpc_collision_family_tests
  SOURCES test_collision_family.cpp
  LIBS mcpc_ipopt mcpc_verify
  LABELS planner
  TIMEOUT 900)
# The finite-difference Hessian of the Lagrangian (a reference): against central differences.
mcpc_add_test(mcpc_hessian_tests
  SOURCES test_finite_difference_hessian.cpp
  LIBS mcpc_planner
  LABELS planner
  TIMEOUT 300)
# Windows of the preview controller: their derivatives, the weight shift's windows planned warm
# and cold and verified (docs/windows.md; the WeightShiftWindowSolves tests, like every *Solves*
# test, are left out of the sanitizer stage).
mcpc_add_test(mcpc_window_tests
  SOURCES test_windows.cpp
  LIBS mcpc_ipopt mcpc_verify
  LABELS planner
  TIMEOUT 900)
# The preview controller's own interior-point solver (planner/solver/online_solver.hpp): the weight
# shift's windows cold against IPOPT, warm from a shifted solution, a deadline stop, a failure.
# (Named *Solves*: left out of the sanitizer stage, like every IPOPT solve there.)
mcpc_add_test(mcpc_online_solver_tests
  SOURCES test_online_solver.cpp
  LIBS mcpc_ipopt mcpc_verify
  LABELS planner
  TIMEOUT 600)
# mcpc's KKT solver (planner/solver) against dense references.
mcpc_add_test(mcpc_kkt_tests SOURCES test_condensed_kkt.cpp LIBS mcpc_ipopt LABELS planner)
# Its MA57 entry points called as IPOPT calls them, through IPOPT's loader (ma57_entry_points.hpp).
mcpc_add_test(mcpc_ma57_entry_point_tests
  SOURCES test_ma57_entry_points.cpp
  LIBS mcpc_ipopt
  LABELS planner)
# The walk and the kick planned and verified: only with MCPC_LONG_TESTS=1 (minutes each).
mcpc_add_test(mcpc_long_plan_tests
  SOURCES test_long_plans.cpp
  LIBS mcpc_ipopt mcpc_verify
  LABELS planner
  TIMEOUT 7200)
# Scenario files (planner/scenario): the shipped ones and every error.
mcpc_add_test(mcpc_scenario_tests SOURCES test_scenario.cpp LIBS mcpc_scenario LABELS planner)
mcpc_add_test(mcpc_initial_guess_tests
  SOURCES test_initial_guess.cpp
  LIBS mcpc_planner
  LABELS planner
  TIMEOUT 120)

# plan.json, the sampler and the verifier link only their own targets (never mcpc_planner), as
# the verifier must stay independent of the optimiser's evaluation code.
mcpc_add_test(mcpc_plan_tests
  SOURCES test_plan.cpp
  LIBS mcpc_plan
  LABELS planner
  TIMEOUT 120)

mcpc_add_test(mcpc_verify_tests
  SOURCES test_verify.cpp test_verify_collisions.cpp
  LIBS mcpc_verify
  LABELS planner
  TIMEOUT 120)

# `mcpc verify`, `mcpc sample` and `mcpc plan` (a window --from a plan with --state) as programs
# (exit status, JSON report, CSV header).
if(TARGET mcpc)
  mcpc_add_test(mcpc_plan_command_tests
    SOURCES test_verify_command.cpp
    LIBS mcpc_plan nlohmann_json::nlohmann_json
    LABELS planner
    TIMEOUT 120)
  add_dependencies(mcpc_plan_command_tests mcpc)
  # `mcpc report` exists where the viewer is built (not in the sanitizer stage's MCPC_ONLY).
  if(TARGET mcpc_viewer)
    target_compile_definitions(mcpc_plan_command_tests PRIVATE MCPC_TEST_HAVE_REPORT=1)
  endif()
endif()

# A separate program: it counts allocations (tests/support/alloc_counter.hpp).
mcpc_add_test(mcpc_plan_allocation_tests
  SOURCES test_plan_allocation.cpp
  LIBS mcpc_plan mcpc_test_alloc_counter
  LABELS planner
  TIMEOUT 60)

# `mcpc bench plan`: cold solves of the shipped scenarios and the walk's evaluation on 1 and all
# threads (tests/bench/bench_plan.cpp).
mcpc_add_bench(plan SOURCES ${CMAKE_SOURCE_DIR}/tests/bench/bench_plan.cpp LIBS mcpc_ipopt)
# `mcpc bench plan --json` as a program: its JSON's shape on the stand, each row's figures
# against the same plan made in the test.
if(TARGET mcpc)
  mcpc_add_test(mcpc_bench_plan_command_tests
    SOURCES test_bench_plan_command.cpp
    LIBS mcpc_ipopt nlohmann_json::nlohmann_json
    LABELS planner
    TIMEOUT 300)
  add_dependencies(mcpc_bench_plan_command_tests mcpc mcpc_bench_plan)
endif()

# Closed-form primitive distances (planner/collision) against FCL, their gradients against finite
# differences, on double, dual and Taylor scalars; the HRP-2 collision geometry; the minimum
# distance over an interval (planner/interval).
mcpc_add_test(mcpc_collision_tests
  SOURCES test_collision_distance.cpp test_robot_geometry.cpp test_interval_collision.cpp
  LIBS mcpc_collision mcpc_planner fcl
  LABELS planner collision
  TIMEOUT 120)
# The scenario's collision pairs (planner/scenario) and their primitives (planner/collision).
mcpc_add_test(mcpc_scenario_collision_tests
  SOURCES test_scenario_collisions.cpp
  LIBS mcpc_collision
  LABELS planner collision
  TIMEOUT 120)
# A separate program: it counts allocations (tests/support/alloc_counter.hpp).
mcpc_add_test(mcpc_window_allocation_tests
  SOURCES test_window_allocation.cpp
  LIBS mcpc_ipopt mcpc_test_alloc_counter
  LABELS planner
  TIMEOUT 120)
