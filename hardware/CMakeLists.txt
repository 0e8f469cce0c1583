# mcpc_hardware: the HardwareInterface lifecycle and safety wrapper, the HRP-2 SocketCAN CiA 402
# servo layer (can/), the drive simulator used by tests and benchmarks, and the MuJoCo mock
# robot (mock/, built when mcpc_model provides urdf_to_mjcf).
add_library(mcpc_hardware
  src/hardware_interface.cpp
  src/motion.cpp
  src/backends.cpp
  can/can_config.cpp
  can/can_backend.cpp
  can/drive_simulator.cpp
  can/socketcan.cpp)
target_include_directories(mcpc_hardware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcpc_hardware PUBLIC mcpc_rt Threads::Threads PRIVATE yaml-cpp mcpc_warnings)
target_compile_definitions(mcpc_hardware PRIVATE MCPC_CONFIG_DIR="${MCPC_CONFIG_DIR}")

# The mock robot needs the robot model's URDF -> MJCF writer and MuJoCo. The library is linked
# by name: the Debian package's CMake target lists a non-existent qhull include directory.
find_library(MCPC_MUJOCO_LIBRARY mujoco)
if(TARGET mcpc_model AND MCPC_MUJOCO_LIBRARY)
  target_sources(mcpc_hardware PRIVATE mock/mujoco_robot.cpp)
  target_link_libraries(mcpc_hardware PUBLIC mcpc_model PRIVATE ${MCPC_MUJOCO_LIBRARY})
  target_compile_definitions(mcpc_hardware PUBLIC MCPC_HARDWARE_HAS_MOCK=1)
  set_property(GLOBAL PROPERTY MCPC_HARDWARE_HAS_MOCK TRUE)
else()
  message(STATUS "mcpc_hardware: mock robot not built (needs mcpc_model and libmujoco)")
endif()
