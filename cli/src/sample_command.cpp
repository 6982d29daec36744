#include "commands.hpp"

namespace quadrics::cli {

// Placeholder until the sample command lands.
void add_sample_command(CLI::App& app) {
  app.add_subcommand("sample", "(not implemented yet)")->callback([] {
    throw std::runtime_error("sample: not implemented yet");
  });
}

}  // namespace quadrics::cli
