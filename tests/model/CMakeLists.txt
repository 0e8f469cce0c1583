find_package(mujoco REQUIRED)
mcpc_add_test(mcpc_model_tests
  SOURCES test_dynamics.cpp test_loading.cpp test_published_urdf.cpp
  LIBS mcpc_model mujoco::mujoco)
# Its own program: it counts allocations (tests/support/alloc_counter.hpp).
mcpc_add_test(mcpc_model_allocation_tests SOURCES test_allocation.cpp LIBS mcpc_model mcpc_test_alloc_counter)
mcpc_add_bench(model SOURCES ${CMAKE_SOURCE_DIR}/tests/bench/bench_model.cpp LIBS mcpc_model)
# The configuration reader (planner/model/include/mcpc/model/config.hpp).
mcpc_add_test(mcpc_config_tests SOURCES test_config.cpp LIBS mcpc_model)
