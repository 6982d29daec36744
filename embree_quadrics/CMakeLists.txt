quadrics_add_library(embree_quadrics embree_quadrics::embree_quadrics)
target_link_libraries(embree_quadrics PUBLIC quadric_core embree)

# Install: the library, the core library its public header includes, both header trees and a
# CMake package, so another program does
#   find_package(embree_quadrics REQUIRED)
#   target_link_libraries(app PRIVATE embree_quadrics::embree_quadrics)
# Everything is in the `embree_quadrics` component: `cmake --install build --component
# embree_quadrics --prefix /opt/quadrics` installs only this (not the CLI or the tests).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(EMBREE_QUADRICS_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/embree_quadrics)
install(TARGETS embree_quadrics quadric_core quadrics_util EXPORT embree_quadricsTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT embree_quadrics
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT embree_quadrics
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ ${PROJECT_SOURCE_DIR}/quadric_core/include/
  ${PROJECT_SOURCE_DIR}/util/include/
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT embree_quadrics)
install(EXPORT embree_quadricsTargets NAMESPACE embree_quadrics::
  DESTINATION ${EMBREE_QUADRICS_CMAKE_DIR} COMPONENT embree_quadrics)
configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/cmake/embree_quadricsConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/embree_quadricsConfig.cmake
  INSTALL_DESTINATION ${EMBREE_QUADRICS_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/embree_quadricsConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/embree_quadricsConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/embree_quadricsConfigVersion.cmake
  DESTINATION ${EMBREE_QUADRICS_CMAKE_DIR} COMPONENT embree_quadrics)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/example/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/example/CMakeLists.txt
  DESTINATION ${CMAKE_INSTALL_DATADIR}/embree_quadrics/example COMPONENT embree_quadrics)
