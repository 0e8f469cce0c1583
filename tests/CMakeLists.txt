# Test suites per layer, and the benchmarks. Each folder joins when it has a CMakeLists.txt.
# Each benchmark program reads its options with CLI11 as the mcpc commands do (app/cli_parse.hpp,
# header-only, so that a build without the app still builds the benchmarks).
find_package(CLI11 CONFIG REQUIRED)
add_library(mcpc_bench_support STATIC bench/bench_support.cpp)
target_include_directories(mcpc_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/bench
                                                     ${MCPC_SOURCE_DIR}/app)
target_link_libraries(mcpc_bench_support PUBLIC benchmark::benchmark nlohmann_json::nlohmann_json
                                                CLI11::CLI11 PRIVATE mcpc_warnings)
# The build flags every figure is printed with (bench_support.hpp: machine()).
string(TOUPPER "${CMAKE_BUILD_TYPE}" MCPC_BUILD_TYPE_UPPER)
target_compile_definitions(mcpc_bench_support PRIVATE
  MCPC_BUILD_FLAGS="${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS_${MCPC_BUILD_TYPE_UPPER}} ${CMAKE_CXX_FLAGS} MCPC_NATIVE=${MCPC_NATIVE} MCPC_SANITIZE=${MCPC_SANITIZE}")

# The allocation counter of the tests that check a path allocates nothing (tests/support).
add_library(mcpc_test_alloc_counter STATIC support/alloc_counter.cpp)
target_include_directories(mcpc_test_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(mcpc_test_alloc_counter PRIVATE mcpc_warnings)

# mcpc_add_bench(NAME SOURCES... LIBS ...) builds the Google Benchmark program mcpc_bench_NAME that
# `mcpc bench NAME` runs; it lands beside the mcpc executable.
function(mcpc_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(mcpc_bench_${name} ${ARG_SOURCES})
  target_link_libraries(mcpc_bench_${name} PRIVATE mcpc_bench_support mcpc_warnings ${ARG_LIBS})
  target_compile_definitions(mcpc_bench_${name} PRIVATE MCPC_CONFIG_DIR="${MCPC_CONFIG_DIR}")
  set_target_properties(mcpc_bench_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endfunction()

# mcpc_add_test(NAME SOURCES... LIBS ... [LABELS ...]) builds one GoogleTest program and registers
# its tests with ctest.
function(mcpc_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gmock GTest::gtest_main mcpc_warnings ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE MCPC_CONFIG_DIR="${MCPC_CONFIG_DIR}"
                                             MCPC_BINARY_DIR="${CMAKE_BINARY_DIR}")
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${ARG_TIMEOUT}
                       LABELS "${ARG_LABELS}")
endfunction()

foreach(suite model taylor planner mpc rt hardware bridge app viewer)
  mcpc_wanted(tests/${suite} wanted)
  if(wanted AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/CMakeLists.txt)
    add_subdirectory(${suite})
  endif()
endforeach()
