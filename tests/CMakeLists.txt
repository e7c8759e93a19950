# Catch2 v2, header-only everywhere (the packaged Catch2WithMain is amd64-only,
# TOOLCHAIN.md), one main per executable. Each folder is one executable; every
# *_test.cpp in it is picked up.
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(hbeo_test_main STATIC catch_main.cpp)
target_link_libraries(hbeo_test_main PUBLIC Catch2::Catch2)
target_include_directories(hbeo_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(hbeo_test_main PUBLIC
  HBEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HBEO_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
# Tests that would skip the XNNPACK backend when it is absent must run it
# when the build has it (HBEO_HAVE_XNNPACK, cmake/HbeoDeps.cmake).
if(TARGET hbeo_kernels_xnnpack)
  target_compile_definitions(hbeo_test_main PUBLIC HBEO_TEST_HAVE_XNNPACK=1)
endif()

# One executable per *_test.cpp (test_<dir>_<stem>), so a unit's test builds
# and fails on its own.
function(hbeo_test_suite dir)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  foreach(src IN LISTS _srcs)
    get_filename_component(stem ${src} NAME_WE)
    set(name test_${dir}_${stem})
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE hbeo_test_main ${ARGN})
    target_compile_options(${name} PRIVATE -ffp-contract=off)
    catch_discover_tests(${name} TEST_PREFIX "${dir}/${stem}/"
                         PROPERTIES TIMEOUT 900)
  endforeach()
endfunction()

hbeo_test_suite(kernels hbeo::kernels)

# Where the committed default model's inputs live, for the suites that link
# the generated model (hbeo::model_default, models/CMakeLists.txt) and
# codegen's library themselves: runtime and codegen.
add_library(hbeo_test_model_paths INTERFACE)
target_compile_definitions(hbeo_test_model_paths INTERFACE
  HBEO_DEFAULT_MODEL_HBW="${PROJECT_SOURCE_DIR}/models/default.hbw"
  HBEO_FRAMES_DIR="${PROJECT_SOURCE_DIR}/firmware_demo/frames")
if(NOT CMAKE_CROSSCOMPILING AND TARGET hbeo-codegen)
  target_compile_definitions(hbeo_test_model_paths INTERFACE
    HBEO_CODEGEN_EXE="$<TARGET_FILE:hbeo-codegen>")
endif()

if(TARGET hbeo_runtime AND TARGET hbeo_model_default)
  hbeo_test_suite(runtime hbeo::runtime hbeo::model_default hbeo_codegen_lib hbeo_test_model_paths)
endif()

if(TARGET hbeo_kernels_xnnpack)
  hbeo_test_suite(xnnpack hbeo::kernels hbeo::kernels_xnnpack)
endif()

if(HBEO_WITH_OPENCV_TESTS AND NOT CMAKE_CROSSCOMPILING)
  find_package(OpenCV 4 QUIET COMPONENTS core imgproc)
  if(OpenCV_FOUND)
    include_directories(${OpenCV_INCLUDE_DIRS})
    hbeo_test_suite(opencv hbeo::kernels ${OpenCV_LIBS})
  else()
    message(STATUS "hbeo: OpenCV not found, OpenCV comparison tests skipped")
  endif()
endif()

if(TARGET hbeo_training_data)
  hbeo_test_suite(training_data hbeo_training_data)
endif()
if(TARGET hbeo_training_learn)
  hbeo_test_suite(training_learn hbeo_training_learn)
endif()
if(TARGET hbeo_codegen_lib AND TARGET hbeo_model_default)
  hbeo_test_suite(codegen hbeo_codegen_lib hbeo::model_default hbeo_test_model_paths)
endif()
if(TARGET hbeo_training_eval_lib)
  hbeo_test_suite(training_eval hbeo_training_eval_lib)
endif()
if(TARGET hbeo_training_learn AND TARGET hbeo_runtime AND TARGET hbeo_codegen_lib)
  hbeo_test_suite(parity hbeo_training_learn hbeo::runtime hbeo_codegen_lib)
endif()

foreach(extra install symbols)  # installed-package consumer; symbol checks
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${extra}/CMakeLists.txt)
    add_subdirectory(${extra})
  endif()
endforeach()
add_subdirectory(estimate)  # hbeo-estimate: file formats and command line

# libFuzzer targets (clang): scripts/fuzz.
if(HBEO_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
