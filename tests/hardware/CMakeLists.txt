# Hardware layer: lifecycle and safety rules on both backends, CiA 402 framing, configuration,
# fault injection through the drive simulator, allocation-free cycle, and the bridge benchmark.
mcpc_add_test(test_hardware_can
  SOURCES test_canopen.cpp test_can_backend.cpp test_realtime.cpp
  LIBS mcpc_hardware yaml-cpp GTest::gtest_main
  TIMEOUT 120)
target_include_directories(test_hardware_can PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

mcpc_add_test(test_hardware_alloc
  SOURCES test_alloc.cpp
  LIBS mcpc_hardware mcpc_test_alloc_counter
  TIMEOUT 60)
target_include_directories(test_hardware_alloc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

mcpc_add_bench(bridge SOURCES ${MCPC_SOURCE_DIR}/tests/bench/bench_bridge.cpp LIBS mcpc_hardware)
target_include_directories(mcpc_bench_bridge PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

if(TARGET mcpc_model)
  mcpc_add_test(test_hardware_mock
    SOURCES test_mock.cpp test_estimator.cpp test_mock_world.cpp
    LIBS mcpc_hardware yaml-cpp GTest::gtest_main
    TIMEOUT 120)
  target_include_directories(test_hardware_mock PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# The mock's world from a shipped scenario, through the app's conversion (app/scenario_world.hpp).
if(TARGET mcpc_model AND TARGET mcpc_scenario)
  mcpc_add_test(test_hardware_scenario_world
    SOURCES test_scenario_world.cpp
    LIBS mcpc_hardware mcpc_scenario GTest::gtest_main
    TIMEOUT 60)
  target_include_directories(test_hardware_scenario_world PRIVATE ${MCPC_SOURCE_DIR}/app)
endif()

mcpc_add_test(test_hardware_motion
  SOURCES test_motion_replay.cpp
  LIBS mcpc_hardware nlohmann_json::nlohmann_json GTest::gtest_main
  TIMEOUT 120)
if(TARGET mcpc)
  add_dependencies(test_hardware_motion mcpc)
endif()
