# ctest cli_helper_commands: `quadrics` runs render and compare through the helper
# quadrics-render (cli/src/helper_command.cpp). Checks that `quadrics --help` lists every
# subcommand with the helper's own descriptions, that help, usage, --stats and errors read as
# from one executable, and that a `quadrics` without its helper says so in the usual format.
# -D QUADRICS=<exe> -D HELPER=<exe> -D WORK_DIR=<dir>
function(run expect_rc)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc STREQUAL "${expect_rc}")
    message(FATAL_ERROR "expected exit ${expect_rc}, got ${rc}: ${ARGN}\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
  set(err "${err}" PARENT_SCOPE)
endfunction()
function(expect text regex)
  if(NOT text MATCHES "${regex}")
    message(FATAL_ERROR "expected /${regex}/ in:\n${text}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

run(0 ${QUADRICS} --help)
set(main_help "${out}")
foreach(cmd sample normals reconstruct info mesh render compare view distance)
  expect("${main_help}" "\n  ${cmd} ")
endforeach()
run(0 ${HELPER} --help)
set(helper_help "${out}")
foreach(cmd render compare view)
  string(REGEX MATCH "\n  ${cmd} [^\n]*" line "${helper_help}")
  string(FIND "${main_help}" "${line}\n" at)
  if(line STREQUAL "" OR at EQUAL -1)
    message(FATAL_ERROR "`quadrics --help` and `quadrics-render --help` describe ${cmd} differently "
      "(cli/src/main.cpp vs cli/src/${cmd}_command.cpp):\n${main_help}\n${helper_help}")
  endif()
endforeach()

run(0 ${QUADRICS} render --help)
expect("${out}" "Usage: [^\n]*quadrics render \\[OPTIONS\\] input")
expect("${out}" "--output")
run(0 ${QUADRICS} compare --help)
expect("${out}" "Usage: [^\n]*quadrics compare \\[OPTIONS\\] a b")
run(0 ${QUADRICS} view --help)
expect("${out}" "Usage: [^\n]*quadrics view \\[OPTIONS\\] input")
run(0 ${QUADRICS} info --help)

# Errors: the one format and exit 1, from the helper as from quadrics itself.
run(1 ${QUADRICS} render ${WORK_DIR}/missing.qsm -o ${WORK_DIR}/x.png)
expect("${err}" "^quadrics: error: [^\n]*missing.qsm: ")
file(WRITE ${WORK_DIR}/bad.qsm "OFF\n")
run(1 ${QUADRICS} info ${WORK_DIR}/bad.qsm)
expect("${err}" "^quadrics: error: [^\n]*bad.qsm: ")

# A render and a compare through the helper: a tetrahedron, 16x12 pixels.
file(WRITE ${WORK_DIR}/tet.off "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n")
run(0 ${QUADRICS} render ${WORK_DIR}/tet.off -o ${WORK_DIR}/tet.png --width 16 --height 12 --spp 1 -q --stats)
expect("${out}" "\nload: [0-9.]+ s; BVH build")
if(NOT EXISTS ${WORK_DIR}/tet.png)
  message(FATAL_ERROR "render wrote no ${WORK_DIR}/tet.png")
endif()
run(0 ${QUADRICS} compare ${WORK_DIR}/tet.png ${WORK_DIR}/tet.png)
expect("${out}" "psnr: ")

# `quadrics` without its helper: other commands work, render says what is missing.
file(MAKE_DIRECTORY ${WORK_DIR}/alone)
file(COPY ${QUADRICS} DESTINATION ${WORK_DIR}/alone)
get_filename_component(name ${QUADRICS} NAME)
run(0 ${WORK_DIR}/alone/${name} info --help)
run(1 ${WORK_DIR}/alone/${name} render ${WORK_DIR}/tet.off -o ${WORK_DIR}/alone.png)
expect("${err}" "^quadrics: error: [^\n]*/alone/quadrics-render: cannot run: ")
