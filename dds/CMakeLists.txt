# mcpc_dds: mcpc's DDS messages as plain C++ values, typed decoupled endpoints (Publisher,
# Subscriber), owners of Cyclone DDS handles and the control topics' QoS. The types themselves are
# idl/ (compiled by idlc into mcpc_idl). Both the robot-side bridge and the controller link it; it
# knows nothing of the hardware or of the bridge's loop (docs/layers.md).
find_package(CycloneDDS REQUIRED)

add_library(mcpc_dds STATIC
  src/entities.cpp
  src/endpoint.cpp
  src/log.cpp
  src/messages.cpp)
target_include_directories(mcpc_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcpc_dds PUBLIC mcpc_rt CycloneDDS::ddsc Threads::Threads
                               PRIVATE mcpc_idl mcpc_warnings)
