# mcpc_viewer: the data of the viewer page (motions, plans read and sampled with mcpc_plan, sampled
# plans, replays and runs, with the
# centre of mass and contact points from the model layer), the page itself (static/, with the
# vendored three.js, urdf-loader and plotly.js: vendor/update), report.html and the 127.0.0.1
# HTTP server of `mcpc view`.
if(NOT TARGET mcpc_model OR NOT TARGET mcpc_plan)
  message(STATUS "mcpc_viewer: not built (needs mcpc_model and mcpc_plan)")
  return()
endif()
add_library(mcpc_viewer src/view_data.cpp src/page.cpp src/http_server.cpp)
target_include_directories(mcpc_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcpc_viewer PUBLIC mcpc_model mcpc_plan nlohmann_json::nlohmann_json
                                  PRIVATE mcpc_warnings)
target_compile_definitions(mcpc_viewer PRIVATE MCPC_CONFIG_DIR="${MCPC_CONFIG_DIR}"
                                               MCPC_VIEWER_STATIC_DIR="${CMAKE_CURRENT_SOURCE_DIR}/static")
