#include "commands.hpp"

namespace quadrics::cli {

// Placeholder until the reconstruct command lands.
void add_reconstruct_command(CLI::App& app) {
  app.add_subcommand("reconstruct", "(not implemented yet)")->callback([] {
    throw std::runtime_error("reconstruct: not implemented yet");
  });
}

}  // namespace quadrics::cli
