# The mpc layer: the reference sampler (exact against planner::PlanSampler, plan switches at sample
# boundaries, stream gaps of a stalled sampler, no allocation in its cycle).
mcpc_add_test(mcpc_mpc_tests
  SOURCES test_reference_sampler.cpp
  LIBS mcpc_mpc mcpc_test_alloc_counter
  LABELS mpc
  TIMEOUT 120)
target_include_directories(mcpc_mpc_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/planner)

# The preview controller along the weight shift (windows accepted and verified, warm against cold,
# an unsolvable window dropped and recovered from) and the offline tail of a walk window.
mcpc_add_test(mcpc_controller_tests
  SOURCES test_preview_controller.cpp
  LIBS mcpc_mpc
  LABELS mpc
  TIMEOUT 300)
target_include_directories(mcpc_controller_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/planner)

# `mcpc run --inject-fault`: its forms and the cycles each breaks (app/fault_injection.hpp).
mcpc_add_test(mcpc_fault_injection_tests
  SOURCES test_fault_injection.cpp
  LIBS
  LABELS mpc
  TIMEOUT 60)
target_include_directories(mcpc_fault_injection_tests PRIVATE ${CMAKE_SOURCE_DIR}/app)

# The measurement behind mpc::mock_servo_errors (tests/mpc/tracking_errors.py) on a synthetic run
# with known errors and a stream gap.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME TrackingErrors.synthetic
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_tracking_errors.py
                 ${CMAKE_CURRENT_SOURCE_DIR}/tracking_errors.py)
set_tests_properties(TrackingErrors.synthetic PROPERTIES LABELS mpc TIMEOUT 60)

# `mcpc run` as a program (tests/mpc/run_command.sh): the weight shift planned and streamed with
# the bridge in the process (CI), the same plan through the CAN layer (hrp2-sim), the weight shift
# in closed loop with the preview controller (CI), the refusals; the walk over DDS and the kick
# with MCPC_LONG_TESTS=1.
if(TARGET mcpc AND TARGET mcpc_hardware)
  set(run_work ${CMAKE_CURRENT_BINARY_DIR}/run_command)
  set(run_script ${CMAKE_CURRENT_SOURCE_DIR}/run_command.sh)
  # The closed loop's faults (CI): the controller process killed mid-run (the bridge's watchdog),
  # every replan failing, a solver fault injected and recovered from; `mcpc bench latency`'s JSON
  # on the weight shift (CI); the walk (over DDS) and the kick in closed loop (long).
  foreach(mode weight-shift-inproc weight-shift-hrp2sim weight-shift-preview
               weight-shift-preview-own refusals walk-dds kick
               fault-killed fault-all-replans fault-recover bench-latency walk-preview-dds
               kick-preview)
    add_test(NAME RunCommand.${mode}
             COMMAND ${run_script} ${mode} $<TARGET_FILE:mcpc> ${MCPC_CONFIG_DIR} ${run_work})
    # RUN_SERIAL: a run streams in real time; nothing else of the suite runs beside it.
    set_tests_properties(RunCommand.${mode} PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
                                                       LABELS mpc RUN_SERIAL TRUE)
  endforeach()
  set_tests_properties(RunCommand.weight-shift-inproc PROPERTIES FIXTURES_SETUP run_weight_shift)
  # The tracking-error measurement (tests/mpc/tracking_errors.py) on the open-loop weight shift.
  add_test(NAME TrackingErrors.weight-shift-run
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_tracking_errors.py
                   ${CMAKE_CURRENT_SOURCE_DIR}/tracking_errors.py ${run_work}/weight_shift)
  set_tests_properties(TrackingErrors.weight-shift-run PROPERTIES FIXTURES_REQUIRED run_weight_shift
                                                                LABELS mpc TIMEOUT 60)
  set_tests_properties(RunCommand.weight-shift-hrp2sim PROPERTIES FIXTURES_REQUIRED run_weight_shift)
  set_tests_properties(RunCommand.walk-dds RunCommand.kick RunCommand.walk-preview-dds
                       RunCommand.kick-preview PROPERTIES TIMEOUT 1800)
endif()

# `mcpc bench latency`: the closed loop's latency over a `mcpc run --controller preview` through
# DDS (tests/bench/bench_latency.cpp; it runs the mcpc beside it).
mcpc_add_bench(latency SOURCES ${CMAKE_SOURCE_DIR}/tests/bench/bench_latency.cpp)
if(TARGET mcpc)
  add_dependencies(mcpc_bench_latency mcpc)
endif()

# `mcpc bench warmstart`: the controller's replans warm against cold on the same windows
# (tests/bench/bench_warmstart.cpp), and a test of its JSON on a tiny run.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MCPC_BENCH_IPOPT REQUIRED ipopt)
mcpc_add_bench(warmstart SOURCES ${CMAKE_SOURCE_DIR}/tests/bench/bench_warmstart.cpp LIBS mcpc_mpc)
target_compile_definitions(mcpc_bench_warmstart PRIVATE
                           MCPC_IPOPT_VERSION="${MCPC_BENCH_IPOPT_VERSION}")
mcpc_add_test(mcpc_bench_warmstart_tests
  SOURCES test_bench_warmstart.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS mpc
  TIMEOUT 300)
add_dependencies(mcpc_bench_warmstart_tests mcpc_bench_warmstart)

# The controller along the walk, with MCPC_LONG_TESTS=1 (skipped otherwise; tens of minutes).
mcpc_add_test(mcpc_controller_long_tests
  SOURCES test_preview_controller_long.cpp
  LIBS mcpc_mpc
  LABELS mpc
  TIMEOUT 7200)
target_include_directories(mcpc_controller_long_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/planner)
