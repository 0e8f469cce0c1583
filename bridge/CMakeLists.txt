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

# mcpc_bridge_client: the controller's end of a running bridge (BridgeClient: its states in, the
# references out) and the replay session through it (`mcpc replay` over DDS). Apart from
# mcpc_bridge so that a controller (mpc/) links it without the robot-side loop.
add_library(mcpc_bridge_client STATIC
  client/bridge_client.cpp
  client/remote_replay.cpp)
target_include_directories(mcpc_bridge_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcpc_bridge_client PUBLIC mcpc_dds mcpc_hardware mcpc_rt
                                         PRIVATE mcpc_warnings)
