# `mcpc view` and `mcpc report`: command-line errors, and the page in headless Chromium (skipped,
# exit 77, where Chromium and chromedriver are not installed). Python 3 standard library only.
if(NOT TARGET mcpc_viewer)
  return()
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter)
foreach(part cli browser)
  add_test(NAME viewer_${part}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_viewer.py
                   $<TARGET_FILE:mcpc> ${MCPC_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/out ${part})
  set_tests_properties(viewer_${part} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 LABELS viewer)
endforeach()
