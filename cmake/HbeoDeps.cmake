# Finds the optional packages once, for every folder.

# XNNPACK ships no CMake config or .pc file (TOOLCHAIN.md): wrap it by hand.
set(HBEO_HAVE_XNNPACK OFF)
if(HBEO_WITH_XNNPACK)
  find_path(XNNPACK_INCLUDE_DIR xnnpack.h)
  find_path(PTHREADPOOL_INCLUDE_DIR pthreadpool.h)
  find_library(XNNPACK_LIBRARY XNNPACK)
  find_library(PTHREADPOOL_LIBRARY pthreadpool)
  if(XNNPACK_INCLUDE_DIR AND PTHREADPOOL_INCLUDE_DIR AND XNNPACK_LIBRARY AND PTHREADPOOL_LIBRARY)
    add_library(hbeo_xnnpack_imported INTERFACE IMPORTED GLOBAL)
    target_include_directories(hbeo_xnnpack_imported INTERFACE
      ${XNNPACK_INCLUDE_DIR} ${PTHREADPOOL_INCLUDE_DIR})
    target_link_libraries(hbeo_xnnpack_imported INTERFACE
      ${XNNPACK_LIBRARY} ${PTHREADPOOL_LIBRARY})
    set(HBEO_HAVE_XNNPACK ON)
  else()
    message(STATUS "hbeo: XNNPACK not found, XNNPACK backend disabled")
  endif()
endif()
