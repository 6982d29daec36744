#pragma once
#include <CLI/CLI.hpp>

// Each subcommand lives in its own file and registers itself here. Callbacks throw
// std::exception on failure; main() catches once, prints "quadrics: error: ..." and exits 1.
namespace quadrics::cli {
void add_sample_command(CLI::App& app);
void add_reconstruct_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_normals_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_compare_command(CLI::App& app);
void add_mesh_command(CLI::App& app);
void add_distance_command(CLI::App& app);
}  // namespace quadrics::cli
