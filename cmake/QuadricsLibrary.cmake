# quadrics_add_library(NAME ALIAS): one static library per folder, from the folder's src/*.cpp
# (globbed, so several authors can add files without editing a shared list), public headers under
# the folder's include/ (installed under include/ for the targets that are exported).
function(quadrics_add_library name alias)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  add_library(${name} STATIC ${sources})
  add_library(${alias} ALIAS ${name})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
endfunction()
