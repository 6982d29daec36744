#include "commands.hpp"

namespace quadrics::cli {

// Placeholder until the normals command lands.
void add_normals_command(CLI::App& app) {
  app.add_subcommand("normals", "(not implemented yet)")->callback([] {
    throw std::runtime_error("normals: not implemented yet");
  });
}

}  // namespace quadrics::cli
