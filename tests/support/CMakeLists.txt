# Header-only helpers shared by the test folders (namespace quadrics::test), included as
# "test_support/<name>.hpp":
#   analytic_models.hpp  analytic quadric surfaces cut into kD-tree cells (sphere_model,
#                        two_surface_model, unit_sphere_model, ellipsoid, in_frame...)
#   solids.hpp           closed polyhedra with sharp edges and corners (cube, pyramid...)
#   io_util.hpp          PLY bodies, temp directories, EXPECT_ERROR_CONTAINS; its users also
#                        link quadrics_io and GoogleTest
add_library(quadrics_test_support INTERFACE)
target_include_directories(quadrics_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadrics_test_support INTERFACE quadric_core quadrics_io)
