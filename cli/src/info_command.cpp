#include "commands.hpp"

namespace quadrics::cli {

// Placeholder until the info command lands.
void add_info_command(CLI::App& app) {
  app.add_subcommand("info", "(not implemented yet)")->callback([] {
    throw std::runtime_error("info: not implemented yet");
  });
}

}  // namespace quadrics::cli
