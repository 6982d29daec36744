#include "commands.hpp"

namespace quadrics::cli {

// Placeholder until the mesh command lands.
void add_mesh_command(CLI::App& app) {
  app.add_subcommand("mesh", "(not implemented yet)")->callback([] {
    throw std::runtime_error("mesh: not implemented yet");
  });
}

}  // namespace quadrics::cli
