# hbeo-estimate (firmware_demo/estimate): its file formats against OpenCV's
# writer and hand-written PFM / .npy bytes (formats_test, needs OpenCV
# imgcodecs), and the command line on the committed samples and on bad
# inputs (cli_test, runs the built tool).
if(NOT TARGET hbeo-estimate OR NOT TARGET hbeo_estimate_io)
  return()
endif()
set(_defs HBEO_ESTIMATE_EXE="$<TARGET_FILE:hbeo-estimate>"
          HBEO_ESTIMATE_SAMPLES="${PROJECT_SOURCE_DIR}/firmware_demo/estimate/samples"
          HBEO_DEFAULT_MODEL_HBW="${PROJECT_SOURCE_DIR}/models/default.hbw")

add_executable(test_estimate_cli cli_test.cpp)
target_link_libraries(test_estimate_cli PRIVATE hbeo_test_main hbeo_estimate_io hbeo_codegen_lib hbeo::kernels)
target_compile_definitions(test_estimate_cli PRIVATE ${_defs})
add_dependencies(test_estimate_cli hbeo-estimate)
catch_discover_tests(test_estimate_cli TEST_PREFIX "estimate/cli/" PROPERTIES TIMEOUT 900)

find_package(OpenCV 4 QUIET COMPONENTS core imgcodecs)
if(OpenCV_FOUND AND HBEO_WITH_OPENCV_TESTS)
  add_executable(test_estimate_formats formats_test.cpp)
  target_include_directories(test_estimate_formats PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(test_estimate_formats PRIVATE hbeo_test_main hbeo_estimate_io ${OpenCV_LIBS})
  catch_discover_tests(test_estimate_formats TEST_PREFIX "estimate/formats/" PROPERTIES TIMEOUT 900)
else()
  message(STATUS "hbeo: OpenCV imgcodecs not found, hbeo-estimate format tests skipped")
endif()
