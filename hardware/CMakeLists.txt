# mcpc_hardware: the HardwareInterface lifecycle and safety wrapper, the HRP-2 SocketCAN CiA 402
# servo layer (can/), the drive simulator used by tests and benchmarks, and the MuJoCo mock
# robot (mock/, built when libmujoco is found). It uses mcpc_model (joint limits and gains, the
# configuration reader, the robot description) and mcpc_rt.
add_library(mcpc_hardware
  src/hardware_interface.cpp
  src/motion.cpp
  src/backends.cpp
  estimation/base_estimator.cpp
  can/can_config.cpp
  can/can_backend.cpp
  can/drive_simulator.cpp
  can/simulated_bus.cpp
  session/replay.cpp
  can/socketcan.cpp)
target_include_directories(mcpc_hardware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcpc_hardware PUBLIC mcpc_model mcpc_rt Threads::Threads PRIVATE mcpc_warnings)
target_compile_definitions(mcpc_hardware PRIVATE MCPC_CONFIG_DIR="${MCPC_CONFIG_DIR}")

# The mock robot needs MuJoCo. The library is linked by name: the Debian package's CMake target
# lists a non-existent qhull include directory.
find_library(MCPC_MUJOCO_LIBRARY mujoco)
if(MCPC_MUJOCO_LIBRARY)
  target_sources(mcpc_hardware PRIVATE mock/mujoco_robot.cpp session/replay_session.cpp)
  target_link_libraries(mcpc_hardware PRIVATE ${MCPC_MUJOCO_LIBRARY})
  target_compile_definitions(mcpc_hardware PUBLIC MCPC_HARDWARE_HAS_MOCK=1)
  set_property(GLOBAL PROPERTY MCPC_HARDWARE_HAS_MOCK TRUE)
else()
  message(STATUS "mcpc_hardware: mock robot not built (needs libmujoco)")
endif()
