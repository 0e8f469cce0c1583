# The planner, one folder per part (docs/architecture.md, docs/layers.md); planner/model (mcpc_model)
# and planner/taylor (mcpc_taylor) are added by the top-level CMakeLists before this folder.
#
#   target           folders                 uses
#   mcpc_trajectory  trajectory/             Eigen: B-spline phases, base coordinates
#   mcpc_scenario    scenario/               mcpc_model: scenario files
#   mcpc_collision   collision/              mcpc_scenario: closed-form primitive distances on any
#                                            scalar (header templates), the robot's primitives and
#                                            the scenario's collision pairs resolved into them
#   mcpc_plan        plan/                   mcpc_scenario, mcpc_trajectory, mcpc_collision:
#                                            plan.json, the sampler (its distance columns)
#   mcpc_verify      verify/                 mcpc_plan, mcpc_collision's pair list, FCL: the dense
#                                            verifier; never the Taylor or NLP code, so the build
#                                            keeps it independent of them
#   mcpc_planner     interval/, nlp/         all of the above and mcpc_taylor: the NLP
#   mcpc_ipopt       solver/                 mcpc_planner and IPOPT: the TNLP adapter, the margin
#                                            rounds and the condensed KKT solver (LAPACK)
# Each part's sources are the .cpp files of its src/ folder and its subfolders.
function(mcpc_planner_part target)
  cmake_parse_arguments(ARG "" "" "FOLDERS;LIBS" ${ARGN})
  set(sources "")
  set(includes "")
  foreach(folder ${ARG_FOLDERS})
    file(GLOB_RECURSE part_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/src/*.cpp)
    list(APPEND sources ${part_sources})
    list(APPEND includes ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/include)
  endforeach()
  if(sources)
    add_library(${target} STATIC ${sources})
    target_include_directories(${target} PUBLIC ${includes})
    target_link_libraries(${target} PUBLIC ${ARG_LIBS} PRIVATE mcpc_warnings)
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${includes})
    target_link_libraries(${target} INTERFACE ${ARG_LIBS})
  endif()
endfunction()

mcpc_planner_part(mcpc_trajectory FOLDERS trajectory LIBS mcpc_model Eigen3::Eigen)
mcpc_planner_part(mcpc_scenario FOLDERS scenario LIBS mcpc_model Eigen3::Eigen)
find_package(fcl REQUIRED)
mcpc_planner_part(mcpc_collision FOLDERS collision LIBS mcpc_scenario Eigen3::Eigen)
mcpc_planner_part(mcpc_plan FOLDERS plan
                  LIBS mcpc_scenario mcpc_trajectory mcpc_collision nlohmann_json::nlohmann_json)
mcpc_planner_part(mcpc_verify FOLDERS verify LIBS mcpc_plan mcpc_collision fcl)
mcpc_planner_part(mcpc_planner FOLDERS interval nlp
                  LIBS mcpc_plan mcpc_trajectory mcpc_scenario mcpc_taylor mcpc_collision
                       Threads::Threads)

find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT IMPORTED_TARGET ipopt)
if(NOT IPOPT_FOUND)
  message(FATAL_ERROR "mcpc: IPOPT not found through pkg-config (ipopt.pc): install coinor-libipopt-dev "
                      "(scripts/setup-deps) or set PKG_CONFIG_PATH to the directory of ipopt.pc")
endif()
# The oldest IPOPT mcpc has been built and tested with (Debian 12's coinor-libipopt-dev).
set(MCPC_IPOPT_MINIMUM 3.11.9)
if(IPOPT_VERSION VERSION_LESS MCPC_IPOPT_MINIMUM)
  message(FATAL_ERROR "mcpc: IPOPT ${IPOPT_VERSION} found (${IPOPT_PREFIX}), ${MCPC_IPOPT_MINIMUM} or "
                      "newer needed")
endif()
# mcpc's condensed KKT solver stands in for HSL's MA57 through IPOPT's HSL loader
# (condensed_kkt.cpp: LSL_setMA57); an IPOPT built without the loader cannot take it.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_INCLUDES ${IPOPT_INCLUDE_DIRS})
set(CMAKE_REQUIRED_DEFINITIONS ${IPOPT_CFLAGS_OTHER})
set(CMAKE_REQUIRED_LIBRARIES ${IPOPT_LINK_LIBRARIES})
check_cxx_source_compiles([=[
#include <coin/HSLLoader.h>
int main() { LSL_setMA57(nullptr, nullptr, nullptr, nullptr, nullptr); return 0; }
]=] MCPC_IPOPT_HAS_LSL_SETMA57)
unset(CMAKE_REQUIRED_INCLUDES)
unset(CMAKE_REQUIRED_DEFINITIONS)
unset(CMAKE_REQUIRED_LIBRARIES)
if(NOT MCPC_IPOPT_HAS_LSL_SETMA57)
  message(FATAL_ERROR "mcpc: IPOPT ${IPOPT_VERSION} (${IPOPT_PREFIX}) does not link LSL_setMA57 from "
                      "<coin/HSLLoader.h>: mcpc's condensed KKT solver needs IPOPT's HSL loader "
                      "(IPOPT configured with --enable-linear-solver-loader, Debian's default)")
endif()
# The condensed solver calls LAPACK itself (dpotrf, dsytrf, dsytrs), not only through IPOPT: the
# reference interface (-llapack, as IPOPT's ipopt.pc links it) unless BLA_VENDOR says otherwise.
if(NOT DEFINED BLA_VENDOR)
  set(BLA_VENDOR Generic)
endif()
find_package(LAPACK)
if(NOT LAPACK_FOUND)
  message(FATAL_ERROR "mcpc: LAPACK not found (the condensed KKT solver calls dpotrf and dsytrf): "
                      "install liblapack-dev")
endif()
mcpc_planner_part(mcpc_ipopt FOLDERS solver LIBS mcpc_planner PkgConfig::IPOPT LAPACK::LAPACK)
