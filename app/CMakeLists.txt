# The one program, mcpc. Every app/cmd_*.cpp registers a subcommand (command.hpp: CLI11 parses
# every one); a layer's commands link it.
# A command joins only when the layer it needs is part of this build (see MCPC_ONLY).
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
set(command_layer_model mcpc_model)
set(command_layer_bridge mcpc_bridge)
set(command_layer_replay mcpc_hardware)
set(command_layer_plan mcpc_ipopt)
set(command_layer_sample mcpc_plan)
set(command_layer_verify mcpc_verify)
set(command_layer_run mcpc_mpc)
set(command_layer_view mcpc_viewer)
set(command_layer_report mcpc_viewer)
foreach(source ${command_sources})
  get_filename_component(command ${source} NAME_WE)
  string(REPLACE "cmd_" "" command ${command})
  if(DEFINED command_layer_${command} AND NOT TARGET ${command_layer_${command}})
    list(REMOVE_ITEM command_sources ${source})
  endif()
endforeach()
add_executable(mcpc main.cpp ${command_sources})
if(TARGET mcpc_hardware)
  target_sources(mcpc PRIVATE replay_report.cpp)
endif()
# Replay over DDS (mcpc_bridge_client) measures the mock robot's ground truth and reads its fall
# criteria from the mock's configuration: it needs the mock (hardware/mock/, built only with the
# model layer and MuJoCo).
get_property(hardware_has_mock GLOBAL PROPERTY MCPC_HARDWARE_HAS_MOCK)
if(TARGET mcpc_bridge_client AND hardware_has_mock)
  target_compile_definitions(mcpc PRIVATE MCPC_HAVE_BRIDGE=1)
endif()
target_include_directories(mcpc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(CLI11 CONFIG REQUIRED)
target_link_libraries(mcpc PRIVATE mcpc_warnings nlohmann_json::nlohmann_json CLI11::CLI11
                                   Threads::Threads)
foreach(layer mcpc_model mcpc_taylor mcpc_scenario mcpc_plan mcpc_verify mcpc_planner mcpc_ipopt
              mcpc_mpc mcpc_rt mcpc_hardware mcpc_dds mcpc_bridge mcpc_bridge_client
              mcpc_viewer)
  if(TARGET ${layer})
    target_link_libraries(mcpc PRIVATE ${layer})
  endif()
endforeach()
# The commands that write outputs (replay, later plan and run) write report.html with the viewer.
if(TARGET mcpc_viewer)
  target_compile_definitions(mcpc PRIVATE MCPC_HAVE_VIEWER=1)
endif()
target_compile_definitions(mcpc PRIVATE MCPC_CONFIG_DIR="${MCPC_CONFIG_DIR}")
set_target_properties(mcpc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
