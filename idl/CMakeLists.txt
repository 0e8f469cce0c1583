# The DDS types (see docs/architecture.md, idl row): idlc compiles each .idl into C at build time and
# mcpc_idl is the static library of the generated code. Consumers include e.g. "mcpc_msgs.h".
find_package(CycloneDDS REQUIRED)

set(mcpc_idl_files
    ${CMAKE_CURRENT_SOURCE_DIR}/builtin_interfaces.idl
    ${CMAKE_CURRENT_SOURCE_DIR}/std_msgs.idl
    ${CMAKE_CURRENT_SOURCE_DIR}/geometry_msgs.idl
    ${CMAKE_CURRENT_SOURCE_DIR}/sensor_msgs.idl
    ${CMAKE_CURRENT_SOURCE_DIR}/mcpc_msgs.idl)

# idlc_generate() makes an INTERFACE target whose sources would be compiled into every consumer;
# it is linked PRIVATE into one static library instead so the generated C is compiled once.
# DEPENDS (passed through to idlc_generate_generic) re-runs idlc on every file when any file
# changes, since the files include each other.
idlc_generate(TARGET mcpc_idl_generated FILES ${mcpc_idl_files} INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}
              DEPENDS ${mcpc_idl_files})

add_library(mcpc_idl STATIC)
target_link_libraries(mcpc_idl PRIVATE mcpc_idl_generated PUBLIC CycloneDDS::ddsc)
target_include_directories(mcpc_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
set_target_properties(mcpc_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
