quadrics_add_library(quadric_core quadrics::core)
target_link_libraries(quadric_core PUBLIC Eigen3::Eigen quadrics_util)
# The packet kernel, one object per instruction set (intersect_packet.cpp checks the CPU for
# exactly these flags). -fno-math-errno lets the compiler emit vector square roots (no errno to
# set; no result changes). -Wno-psabi: its vectors are passed only between always-inlined
# functions, so GCC's note that their calling convention depends on -mavx512f does not apply.
# EIGEN_DONT_VECTORIZE: the kernel only reads Eigen 3-vectors (never vectorized, the same
# layout in every object), and Eigen's own SIMD set-up would demand -mfma with -mavx512f.
set(_packet_common "-fno-math-errno;-Wno-psabi;-DEIGEN_DONT_VECTORIZE")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/intersect_packet_baseline.cpp
  PROPERTIES COMPILE_OPTIONS "${_packet_common}")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/intersect_packet_avx2.cpp
  PROPERTIES COMPILE_OPTIONS "${_packet_common};-mavx2")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/intersect_packet_avx512.cpp
  PROPERTIES COMPILE_OPTIONS "${_packet_common};-mavx512f;-mavx512dq;-mavx512vl;-mavx512bw")
