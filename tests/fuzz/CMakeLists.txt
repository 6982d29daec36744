# libFuzzer targets (configure with clang++ and -DQUADRICS_FUZZ=ON). Corpora live beside the
# sources in corpus/<name>/.
function(add_quadrics_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

add_quadrics_fuzzer(fuzz_ply fuzz_ply.cpp quadrics_io)
add_quadrics_fuzzer(fuzz_xyz fuzz_xyz.cpp quadrics_io)
add_quadrics_fuzzer(fuzz_model fuzz_model.cpp quadric_core)
add_quadrics_fuzzer(fuzz_off fuzz_off.cpp quadrics_io)
add_quadrics_fuzzer(fuzz_scene fuzz_scene.cpp quadrics_renderer)
