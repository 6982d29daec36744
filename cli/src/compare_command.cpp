#include "commands.hpp"

namespace quadrics::cli {

// Placeholder until the compare command lands.
void add_compare_command(CLI::App& app) {
  app.add_subcommand("compare", "(not implemented yet)")->callback([] {
    throw std::runtime_error("compare: not implemented yet");
  });
}

}  // namespace quadrics::cli
