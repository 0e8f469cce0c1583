# Bridge tests: primitives and validation; the bridge loop in one process; two processes over the
# loopback profile (this test process as the controller, the real `mcpc bridge` as the robot).
mcpc_add_test(test_bridge_realtime
  SOURCES test_reference_validator.cpp
  LIBS mcpc_bridge GTest::gtest_main
  TIMEOUT 60)

mcpc_add_test(test_bridge_config
  SOURCES test_bridge_config.cpp
  LIBS mcpc_bridge GTest::gtest_main
  TIMEOUT 60)

mcpc_add_test(test_bridge_inprocess
  SOURCES test_bridge_inprocess.cpp
  LIBS mcpc_bridge mcpc_test_alloc_counter
  TIMEOUT 60)

get_property(bridge_hardware_has_mock GLOBAL PROPERTY MCPC_HARDWARE_HAS_MOCK)
if(bridge_hardware_has_mock)
  mcpc_add_test(test_bridge_robot_side
    SOURCES test_robot_side.cpp
    LIBS mcpc_bridge GTest::gtest_main
    TIMEOUT 90)
endif()

if(TARGET mcpc AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_two_processes.cpp)
  mcpc_add_test(test_bridge_processes
    SOURCES test_two_processes.cpp
    LIBS mcpc_bridge nlohmann_json::nlohmann_json GTest::gtest_main
    TIMEOUT 90)
  add_dependencies(test_bridge_processes mcpc)
endif()

mcpc_add_bench(dds SOURCES ${CMAKE_SOURCE_DIR}/tests/bench/bench_dds.cpp
               LIBS mcpc_bridge nlohmann_json::nlohmann_json)
target_include_directories(mcpc_bench_dds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(TARGET mcpc)
  add_dependencies(mcpc_bench_dds mcpc)
endif()

# `mcpc replay` over DDS to `mcpc bridge --backend mock`: two real processes.
if(TARGET mcpc_hardware AND TARGET mcpc)
  add_test(NAME ReplayOverDds.MockRobotStaysStandingAndTracks
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/replay_over_dds.sh $<TARGET_FILE:mcpc> ${MCPC_CONFIG_DIR})
  set_tests_properties(ReplayOverDds.MockRobotStaysStandingAndTracks PROPERTIES TIMEOUT 120)
endif()

# The latency benchmark itself runs (numbers not judged).
if(TARGET mcpc)
  add_test(NAME BenchDds.EverySeriesMeasures
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_dds_smoke.sh $<TARGET_FILE:mcpc_bench_dds>)
  set_tests_properties(BenchDds.EverySeriesMeasures PROPERTIES TIMEOUT 120)
endif()

# The controller's end (mcpc_bridge_client) against a Bridge in this process.
mcpc_add_test(test_bridge_client
  SOURCES test_remote_replay.cpp
  LIBS mcpc_bridge mcpc_bridge_client GTest::gtest_main
  TIMEOUT 60)
