# The committed default model(s), turned into static libraries at build time.
# default.hbw: the trained HBEO-MDN model (models/README.md, scripts/train-default).
include(HbeoModel)
hbeo_add_model(TARGET hbeo_model_default WEIGHTS ${CMAKE_CURRENT_SOURCE_DIR}/default.hbw NAME default)
add_library(hbeo::model_default ALIAS hbeo_model_default)

# The runtime and codegen test folders are generic (tests/CMakeLists.txt links
# hbeo::runtime / hbeo_codegen_lib only); they also need the generated default
# model, so link it once every test target exists.
function(_hbeo_link_default_model_into_tests)
  if(NOT EXISTS ${PROJECT_SOURCE_DIR}/tests/CMakeLists.txt OR NOT HBEO_BUILD_TESTS)
    return()
  endif()
  get_property(_targets DIRECTORY ${PROJECT_SOURCE_DIR}/tests PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t IN LISTS _targets)
    if(t MATCHES "^test_(runtime|codegen)_")
      target_link_libraries(${t} PRIVATE hbeo_model_default hbeo_codegen_lib)
      target_compile_definitions(${t} PRIVATE
        HBEO_DEFAULT_MODEL_HBW="${PROJECT_SOURCE_DIR}/models/default.hbw"
        HBEO_FRAMES_DIR="${PROJECT_SOURCE_DIR}/firmware_demo/frames")
      if(NOT CMAKE_CROSSCOMPILING)
        target_compile_definitions(${t} PRIVATE HBEO_CODEGEN_EXE="$<TARGET_FILE:hbeo-codegen>")
      endif()
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL _hbeo_link_default_model_into_tests)
