# ctest cli_no_openimageio: `quadrics` must not load OpenImageIO (its ~260 libraries cost every
# command ~0.2-0.4 s at start); only the helper quadrics-render may. ldd lists the whole closure,
# so an indirect dependency is caught too. -D QUADRICS=<exe> -D HELPER=<exe>
function(closure exe out)
  execute_process(COMMAND ldd ${exe} RESULT_VARIABLE rc OUTPUT_VARIABLE libs ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT libs MATCHES "libc\\.so")
    message(FATAL_ERROR "ldd ${exe} failed (${rc}):\n${libs}\n${err}")
  endif()
  set(${out} "${libs}" PARENT_SCOPE)
endfunction()

closure(${QUADRICS} main_libs)
if(main_libs MATCHES "libOpenImageIO")
  message(FATAL_ERROR "${QUADRICS} loads OpenImageIO; image code belongs in quadrics-render "
    "(cli/CMakeLists.txt, renderer/CMakeLists.txt):\n${main_libs}")
endif()
# The pattern above must match something: the helper does load OpenImageIO.
closure(${HELPER} helper_libs)
if(NOT helper_libs MATCHES "libOpenImageIO")
  message(FATAL_ERROR "${HELPER} should load libOpenImageIO:\n${helper_libs}")
endif()
string(REGEX MATCHALL "\n" main_lines "${main_libs}")
string(REGEX MATCHALL "\n" helper_lines "${helper_libs}")
list(LENGTH main_lines main_count)
list(LENGTH helper_lines helper_count)
message(STATUS "quadrics: ${main_count} shared libraries, quadrics-render: ${helper_count}")
