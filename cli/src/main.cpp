// quadrics: every subcommand but render, compare and view runs in this process; those two are stubs
// that exec the quadrics-render helper (helper_command.cpp), so this binary never loads
// OpenImageIO.
#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"quadrics " QUADRICS_VERSION
               ": point clouds to clipped-quadric implicit surfaces, ray traced in Embree"};
  app.set_version_flag("--version", "quadrics " QUADRICS_VERSION);
  app.require_subcommand(1);
  quadrics::cli::add_sample_command(app);
  quadrics::cli::add_normals_command(app);
  quadrics::cli::add_reconstruct_command(app);
  quadrics::cli::add_info_command(app);
  quadrics::cli::add_mesh_command(app);
  // Same descriptions as render_command.cpp, compare_command.cpp and view_command.cpp (ctest
  // cli_helper_commands).
  quadrics::cli::add_helper_command(
      app, "render", "Ray trace a scene (.json), a model (.qsm) or a mesh (.off/.ply/.obj)", argv);
  quadrics::cli::add_helper_command(
      app, "compare", "Compare two renders of the same view (B is the reference)", argv);
  quadrics::cli::add_helper_command(
      app, "view", "Interactive progressive viewer of a model (.qsm), a mesh or a scene (.json)",
      argv);
  quadrics::cli::add_distance_command(app);
  return quadrics::cli::run(app, argc, argv);
}
