#pragma once
// The subcommands' registration functions and the one entry point both executables share.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "quadric_core/model.hpp"
#include "quadric_core/surface_check.hpp"
#include "util/error.hpp"

// Each subcommand lives in its own file and registers itself here. Callbacks throw
// std::exception on failure; run() catches once, prints "quadrics: error: ..." and exits 1.
namespace quadrics::cli {
void add_sample_command(CLI::App& app);
void add_reconstruct_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_normals_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_compare_command(CLI::App& app);
void add_view_command(CLI::App& app);
void add_mesh_command(CLI::App& app);
void add_distance_command(CLI::App& app);

// Option checks with plain messages ("--threads: expected 0 (all cores) or a positive count,
// got -1"), instead of CLI11's range checks, which print DBL_MAX digit by digit.
inline CLI::Validator integer_at_least(long long least, const std::string& what) {
  return CLI::Validator(
      [least, what](std::string& text) -> std::string {
        std::size_t used = 0;
        long long value = 0;
        try {
          value = std::stoll(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == text.size() && used > 0 && value >= least) return "";
        return "expected " + what + ", got " + text;
      },
      what);
}
inline CLI::Validator positive_count() { return integer_at_least(1, "a count > 0"); }
inline CLI::Validator thread_count() {
  return integer_at_least(0, "0 (all cores) or a positive count");
}

// Every floating-point option is checked by one of these: NaN and infinities are refused
// everywhere (CLI11's ranges let NaN through, as NaN compares false both ways), and `what`
// says the accepted range ("--noise: expected a finite number >= 0, got nan").
inline CLI::Validator finite_number_where(const std::string& what, bool (*in_range)(double)) {
  return CLI::Validator(
      [what, in_range](std::string& text) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (!text.empty() && end == text.c_str() + text.size() && std::isfinite(value) &&
            in_range(value))
          return "";
        return "expected " + what + ", got " + text;
      },
      what);
}
inline CLI::Validator finite_number() {
  return finite_number_where("a finite number", [](double) { return true; });
}
inline CLI::Validator non_negative_number() {
  return finite_number_where("a finite number >= 0", [](double v) { return v >= 0; });
}
inline CLI::Validator positive_number() {
  return finite_number_where("a finite number > 0", [](double v) { return v > 0; });
}
// --blend-margin of render and mesh: a fraction in (0, 0.5) (core::Blend).
inline CLI::Validator blend_margin_fraction() {
  return finite_number_where("a fraction in (0, 0.5)", [](double v) { return v > 0 && v < 0.5; });
}

// Runs `step` with `file` put in front of its errors: the libraries' messages ("sample: the mesh
// has no area") cannot name the file, which every error must (README). Only std::runtime_error
// (quadrics::Error among them): bad_alloc and logic errors pass through unchanged.
// The camera options of render and view: --eye, --look-at, --up (x,y,z each) and --fov.
inline void add_camera_options(CLI::App* cmd, std::vector<double>& eye,
                               std::vector<double>& look_at, std::vector<double>& up,
                               std::optional<double>& fov) {
  for (auto [name, value, text] :
       {std::tuple{"--eye", &eye, "Camera position x,y,z"},
        std::tuple{"--look-at", &look_at, "Camera target x,y,z"},
        std::tuple{"--up", &up, "Camera up vector x,y,z (default 0,1,0)"}})
    cmd->add_option(name, *value, text)->expected(3)->delimiter(',')->check(finite_number());
  cmd->add_option("--fov", fov, "Vertical field of view, degrees (default 40)")
      ->check(finite_number_where("degrees in [0.01, 179]",
                                  [](double v) { return v >= 0.01 && v <= 179; }));
}

template <class Step>
auto naming_file(const std::string& file, Step&& step) -> decltype(step()) {
  try {
    return step();
  } catch (const std::runtime_error& e) {
    fail(file, e.what());
  }
}

// info, mesh and render of a model whose cut at `level` has no zero inside any cell (e.g.
// `reconstruct --max-depth 0` of a shape no single quadric fits) say so, instead of printing a
// function count and writing a blank image or an empty mesh without a word.
inline void warn_if_no_surface(const core::Model& model, double level, const std::string& file) {
  if (core::any_cell_has_surface(model.cells(level))) return;
  std::fprintf(stderr,
               "quadrics: warning: %s: the model has no surface inside its box: no function of "
               "the cut at error %g is zero inside its cell (it renders blank and meshes to "
               "nothing; reconstruct with a larger --max-depth or a smaller --error)\n",
               file.c_str(), level);
}

// render, compare and view (render_command.cpp, compare_command.cpp, view_command.cpp) are linked
// into the helper executable kImageHelper, not into `quadrics`, which registers for each a stub
// that execs the helper with argv (helper_command.cpp, render_main.cpp).
inline constexpr const char* kImageHelper = "quadrics-render";
void add_helper_command(CLI::App& app, const std::string& name, const std::string& description,
                        char** argv);

inline int run(CLI::App& app, int argc, char** argv) {
  // A first word that is no command is a mistyped one: name it (CLI11 would only say that a
  // subcommand is required).
  if (argc > 1 && argv[1][0] != '-' &&
      app.get_subcommands([&](const CLI::App* s) { return s->get_name() == argv[1]; }).empty()) {
    std::cerr << "quadrics: error: " << argv[1] << ": unknown command (see quadrics --help)\n";
    return 1;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are "errors" with exit code 0: CLI11 prints them. Real parse errors
    // take the one format and status of every other failure.
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "quadrics: error: " << e.what() << "\nRun with --help for more information.\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "quadrics: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
}  // namespace quadrics::cli
