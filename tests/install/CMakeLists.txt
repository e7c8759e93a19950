# Installs hbeo into a scratch prefix and builds a tiny consumer against the
# installed package with find_package(hbeo) (native builds only).
if(CMAKE_CROSSCOMPILING)
  return()
endif()
add_test(NAME install/find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DHBEO_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SRC=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-work
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(install/find_package_consumer PROPERTIES TIMEOUT 600)
