// quadrics-render: the render, compare and view commands, the only ones that read or write images
// (OpenImageIO). `quadrics render|compare|view ...` execs it with its own argv, argv[0] included,
// so help and usage read "quadrics render"; see helper_command.cpp.
#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "quadrics-render: the image commands of quadrics; run them as `quadrics render|compare|view "
      "...`"};
  app.require_subcommand(1);
  quadrics::cli::add_render_command(app);
  quadrics::cli::add_compare_command(app);
  quadrics::cli::add_view_command(app);
  return quadrics::cli::run(app, argc, argv);
}
