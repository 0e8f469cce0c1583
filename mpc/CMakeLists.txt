# mcpc_mpc: the controller side of a run. The preview controller (windows replanned warm under a
# deadline, checked, handed to the sampler) uses the solver (mcpc_ipopt) and the verifier; its
# status goes out on DDS. The reference sampler (the executing plan evaluated exactly at the servo
# period on its own thread, plans handed over through a lock-free slot) uses the plan layer and rt
# only; the run session streams it to a bridge over DDS through the
# controller's end of the bridge (mcpc_bridge_client), never the bridge's loop.
add_library(mcpc_mpc STATIC
  src/preview_controller.cpp
  src/reference_sampler.cpp
  src/run_session.cpp
  src/solution_file.cpp
  src/status_publisher.cpp
  src/tracking_error.cpp)
target_include_directories(mcpc_mpc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcpc_mpc PUBLIC mcpc_plan mcpc_ipopt mcpc_verify mcpc_rt mcpc_dds mcpc_bridge_client
                                      nlohmann_json::nlohmann_json Threads::Threads
                               PRIVATE mcpc_warnings)
