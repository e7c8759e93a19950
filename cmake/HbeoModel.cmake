# hbeo_add_model(TARGET <lib> WEIGHTS <file.hbw> NAME <name>)
#
# Runs hbeo-codegen at build time on WEIGHTS and builds the generated
# <name>_model.cpp into the static library <lib>, whose users include
# "<name>_model.h" (namespace hbeo::models::<name>_model: kModel, kArenaBytes).
# The tool is the in-tree target hbeo-codegen (run through the cross emulator
# when cross-compiling), or HBEO_CODEGEN_EXECUTABLE for an installed one.
function(hbeo_add_model)
  cmake_parse_arguments(M "" "TARGET;WEIGHTS;NAME" "" ${ARGN})
  if(NOT M_TARGET OR NOT M_WEIGHTS OR NOT M_NAME)
    message(FATAL_ERROR "hbeo_add_model: TARGET, WEIGHTS and NAME are required")
  endif()
  get_filename_component(_weights "${M_WEIGHTS}" ABSOLUTE)
  if(NOT EXISTS "${_weights}")
    message(FATAL_ERROR "hbeo_add_model: weights file ${_weights} not found")
  endif()
  if(HBEO_CODEGEN_EXECUTABLE)
    set(_tool "${HBEO_CODEGEN_EXECUTABLE}")
    set(_tool_dep "${HBEO_CODEGEN_EXECUTABLE}")
  elseif(TARGET hbeo-codegen)
    set(_tool hbeo-codegen)
    set(_tool_dep hbeo-codegen)
  else()
    find_program(_hbeo_codegen_prog hbeo-codegen REQUIRED)
    set(_tool "${_hbeo_codegen_prog}")
    set(_tool_dep "${_hbeo_codegen_prog}")
  endif()
  set(_out "${CMAKE_CURRENT_BINARY_DIR}/hbeo_models/${M_NAME}")
  set(_h "${_out}/${M_NAME}_model.h")
  set(_cpp "${_out}/${M_NAME}_model.cpp")
  add_custom_command(
    OUTPUT "${_h}" "${_cpp}"
    COMMAND ${CMAKE_COMMAND} -E make_directory "${_out}"
    COMMAND ${_tool} "${_weights}" --name ${M_NAME} --out "${_out}"
    DEPENDS ${_tool_dep} "${_weights}"
    COMMENT "hbeo-codegen: ${M_NAME} from ${M_WEIGHTS}"
    VERBATIM)
  add_library(${M_TARGET} STATIC "${_cpp}" "${_h}")
  # The generated file is constant data only: optimising it buys nothing and
  # costs a long compile.
  set_source_files_properties("${_cpp}" PROPERTIES COMPILE_OPTIONS "-O0")
  target_include_directories(${M_TARGET} PUBLIC "$<BUILD_INTERFACE:${_out}>")
  if(TARGET hbeo_runtime)
    target_link_libraries(${M_TARGET} PUBLIC hbeo_runtime)
  else()
    target_link_libraries(${M_TARGET} PUBLIC hbeo::runtime)
  endif()
endfunction()
