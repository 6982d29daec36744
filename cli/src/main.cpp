#include <exception>
#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"quadrics: point clouds to clipped-quadric implicit surfaces, ray traced in Embree"};
  app.require_subcommand(1);
  quadrics::cli::add_sample_command(app);
  quadrics::cli::add_normals_command(app);
  quadrics::cli::add_reconstruct_command(app);
  quadrics::cli::add_info_command(app);
  quadrics::cli::add_mesh_command(app);
  quadrics::cli::add_render_command(app);
  quadrics::cli::add_compare_command(app);
  quadrics::cli::add_distance_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "quadrics: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
