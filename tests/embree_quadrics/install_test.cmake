# ctest driver: installs the embree_quadrics component into a fresh prefix, configures and
# builds the installed example as a separate project against it, and runs it on a model.
# -D BUILD_DIR, WORK_DIR, MODEL, CXX_COMPILER, EXTRA_FLAGS (sanitizer flags of this build).
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --component embree_quadrics --prefix ${prefix})
foreach(f include/embree_quadrics/embree_quadrics.hpp include/quadric_core/intersect.hpp
          share/embree_quadrics/example/main.cpp)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()
run(${CMAKE_COMMAND} -S ${prefix}/share/embree_quadrics/example -B ${WORK_DIR}/example
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
    "-DCMAKE_CXX_FLAGS=${EXTRA_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${EXTRA_FLAGS}")
run(${CMAKE_COMMAND} --build ${WORK_DIR}/example)
run(${WORK_DIR}/example/quadrics_example ${MODEL})
message(STATUS "${last_output}")
if(NOT last_output MATCHES "ray \\+0: model")
  message(FATAL_ERROR "the example's center ray should hit the model:\n${last_output}")
endif()
