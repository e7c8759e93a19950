# The target path calls no libm and allocates nothing from the heap: the
# static libraries' undefined symbols must not name a libm function, malloc,
# operator new or an exception routine.
set(_libs $<TARGET_FILE:hbeo_kernels>)
if(TARGET hbeo_runtime)
  list(APPEND _libs $<TARGET_FILE:hbeo_runtime>)
endif()
add_test(NAME symbols/no_libm_no_heap
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} "-DLIBS=${_libs}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)
