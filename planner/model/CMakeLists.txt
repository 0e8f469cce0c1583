# mcpc_model: URDF → immutable Model, per-thread Data, templated rigid-body algorithms, the one
# configuration reader (config.hpp, on yaml-cpp: public, its header names YAML::Node).
find_package(PkgConfig REQUIRED)
pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)

add_library(mcpc_model STATIC
  src/model.cpp
  src/urdf.cpp
  src/robot.cpp
  src/config.cpp
  src/mjcf.cpp
  src/algorithms.cpp)
target_include_directories(mcpc_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(mcpc_model SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(mcpc_model
  PUBLIC Eigen3::Eigen yaml-cpp
  PRIVATE mcpc_warnings ${urdfdom_LIBRARIES} PkgConfig::TINYXML2)
