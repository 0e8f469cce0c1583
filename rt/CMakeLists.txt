# mcpc_rt: what every real-time thread needs and nothing of ours: the monotonic clock,
# absolute-deadline periodic timer, lock-free hand-off between two threads, and thread pinning
# and priority. The hardware, bridge and mpc layers use it (docs/layers.md).
add_library(mcpc_rt STATIC
  src/clock.cpp
  src/periodic_timer.cpp
  src/handoff.cpp
  src/latency_histogram.cpp
  src/thread.cpp)
target_include_directories(mcpc_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcpc_rt PUBLIC Threads::Threads PRIVATE mcpc_warnings)
set_target_properties(mcpc_rt PROPERTIES POSITION_INDEPENDENT_CODE ON)
