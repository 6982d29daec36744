# Google Benchmark executables: every bench_*.cpp here becomes bin/<name>.
find_package(benchmark REQUIRED)
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source ${BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE quadrics_reconstruct quadrics_mesh quadrics_renderer embree_quadrics
    quadric_core quadrics_test_support benchmark::benchmark TBB::tbb)
  target_compile_definitions(${name} PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
endforeach()
