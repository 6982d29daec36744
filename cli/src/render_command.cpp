#include "commands.hpp"

namespace quadrics::cli {

// Placeholder until the render command lands.
void add_render_command(CLI::App& app) {
  app.add_subcommand("render", "(not implemented yet)")->callback([] {
    throw std::runtime_error("render: not implemented yet");
  });
}

}  // namespace quadrics::cli
