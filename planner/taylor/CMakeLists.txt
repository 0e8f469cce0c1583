# mcpc_taylor: truncated Taylor polynomial scalar, Bernstein control-point bounds, exact integrals of
# squared polynomials, golden-section interval minimum. Header-only; it does not depend on the model.
add_library(mcpc_taylor INTERFACE)
target_include_directories(mcpc_taylor INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcpc_taylor INTERFACE Eigen3::Eigen)
