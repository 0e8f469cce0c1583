cmake_minimum_required(VERSION 3.25)
project(mcpc VERSION 0.1.0 LANGUAGES C CXX)

# Layers (see docs/architecture.md); each is one library target and may only use the layers listed
# before it: mcpc_model -> mcpc_taylor -> mcpc_planner -> mcpc_mpc; mcpc_hardware; mcpc_bridge.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(MCPC_WERROR "Treat warnings as errors" ON)
option(MCPC_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
if(MCPC_SANITIZE)
  # -O1 keeps sanitizer builds of the template-heavy planner quick to compile and readable.
  set(CMAKE_CXX_FLAGS_RELEASE "-O1 -DNDEBUG")
else()
  set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
endif()
# Code generation for the build machine's CPU (AVX2/AVX-512 for the Taylor and dual kernels). ON
# by default: CI builds and runs on the same machine. Turn it OFF for binaries that must run on
# other CPUs.
option(MCPC_NATIVE "Compile for the build machine's CPU (-march=native)" ON)
if(MCPC_NATIVE)
  add_compile_options(-march=native -ffp-contract=off)
  # GCC 12 reports false -W(maybe-)uninitialized inside its own AVX-512 intrinsics
  # (_mm256_undefined_pd in avx512fintrin.h, GCC PR 105593, fixed in GCC 13) wherever Eigen's
  # AVX-512 paths are inlined; it cannot be silenced locally.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
endif()

add_library(mcpc_warnings INTERFACE)
target_compile_options(mcpc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                               -Wnon-virtual-dtor -Wconversion-null)
if(MCPC_WERROR)
  target_compile_options(mcpc_warnings INTERFACE -Werror)
endif()
if(MCPC_SANITIZE)
  target_compile_options(mcpc_warnings INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(mcpc_warnings INTERFACE -fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

set(MCPC_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(MCPC_CONFIG_DIR ${CMAKE_CURRENT_SOURCE_DIR}/config)

enable_testing()
include(GoogleTest)

# Layers in dependency order; a folder joins the build as soon as it has a CMakeLists.txt.
# MCPC_ONLY (a list of folders, e.g. "planner/model;app;tests/model") limits a developer's build.
set(MCPC_ONLY "" CACHE STRING "Build only these folders (empty: everything)")
function(mcpc_wanted folder result)
  if(MCPC_ONLY STREQUAL "" OR folder IN_LIST MCPC_ONLY)
    set(${result} TRUE PARENT_SCOPE)
  else()
    set(${result} FALSE PARENT_SCOPE)
  endif()
endfunction()
foreach(layer planner/model planner/taylor planner rt hardware idl dds bridge mpc viewer app)
  mcpc_wanted(${layer} wanted)
  if(wanted AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()

add_subdirectory(tests)
