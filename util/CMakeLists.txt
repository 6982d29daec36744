# Errors, text conversions, the progress bar and the memory probe: used by every library, and
# depending on nothing but the standard library.
file(GLOB UTIL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(quadrics_util STATIC ${UTIL_SOURCES})
add_library(quadrics::util ALIAS quadrics_util)
target_include_directories(quadrics_util PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
