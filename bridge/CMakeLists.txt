# mcpc_bridge: the robot-side bridge process's loop: DDS references in (mcpc_dds), validated,
# driven into a hardware::HardwareInterface (mcpc_hardware) at the servo period, joint states and
# status out. The loopback backend is its in-process stand-in robot for tests and benchmarks.
add_library(mcpc_bridge STATIC
  src/bridge.cpp
  src/bridge_config.cpp
  src/loopback_backend.cpp
  src/reference_validator.cpp)
target_include_directories(mcpc_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcpc_bridge PUBLIC mcpc_dds mcpc_hardware mcpc_rt Threads::Threads
                                  PRIVATE yaml-cpp mcpc_warnings)
