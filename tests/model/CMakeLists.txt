find_package(mujoco REQUIRED)
mcpc_add_test(mcpc_model_tests
  SOURCES test_dynamics.cpp test_loading.cpp test_allocation.cpp
  LIBS mcpc_model mujoco::mujoco)
mcpc_add_bench(model SOURCES ${CMAKE_SOURCE_DIR}/tests/bench/bench_model.cpp LIBS mcpc_model)
