# mcpc_bridge: typed Cyclone DDS endpoints, QoS, the reference validator and the robot-side bridge
# loop (see ARCHITECTURE.md). It drives any mcpc::hardware::HardwareBackend; LoopbackBackend is
# its in-process stand-in until the hardware layer's backends exist.
find_package(CycloneDDS REQUIRED)

add_library(mcpc_bridge STATIC
  src/bridge.cpp
  src/bridge_config.cpp
  src/dds.cpp
  src/endpoint.cpp
  src/log.cpp
  src/loopback_backend.cpp
  src/messages.cpp
  src/realtime.cpp
  src/reference_validator.cpp)
target_include_directories(mcpc_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcpc_bridge PUBLIC CycloneDDS::ddsc Threads::Threads
                                  PRIVATE mcpc_idl yaml-cpp mcpc_warnings)
if(TARGET mcpc_hardware)
  target_link_libraries(mcpc_bridge PUBLIC mcpc_hardware)
  # Tells `mcpc bridge` that the hardware layer's backends (hrp2 over SocketCAN) are linked.
  target_compile_definitions(mcpc_bridge PUBLIC MCPC_HAVE_HARDWARE=1)
  target_sources(mcpc_bridge PRIVATE src/guarded_backend.cpp)
else()
  target_include_directories(mcpc_bridge PUBLIC ${CMAKE_SOURCE_DIR}/hardware/include)
endif()
