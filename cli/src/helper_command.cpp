// `quadrics render` and `quadrics compare` run the helper executable quadrics-render, found
// beside this one (/proc/self/exe), with the unchanged command line.
//
// Why: those two are the only commands that read or write images, through OpenImageIO, and
// OpenImageIO pulls in ~260 shared libraries (GDAL, DICOM, OpenCV, ffmpeg...) whose loading and
// symbol resolution cost every command ~0.2-0.4 s at start, `--help` included. `quadrics` does
// not link OpenImageIO at all (ctest cli_no_openimageio checks it) and starts in a few ms.
//
// Why a helper executable rather than a dlopen()ed module: quadrics-render is the render and
// compare code exactly as before, linked as before, one ordinary process that loads
// OpenImageIO at start, so render's --stats "load" time measures what it measured. A module
// would need an exported C entry point and a search path, and would carry its own copy of the
// statically linked quadric_core, embree_quadrics and renderer code and their globals beside
// the executable's. The helper costs one execve() (~1-3 ms) in commands that take 0.2 s or more.
//
// The stubs below exist so that `quadrics --help` lists render and compare; they parse
// nothing (no help flag, prefix command), and the helper parses argv itself with the real
// definitions, so help, usage lines, errors and exit codes read exactly as before.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>

#include "commands.hpp"
#include "util/error.hpp"

namespace quadrics::cli {

namespace {

// Replaces this process by the helper beside it; returns only by throwing. Output buffered so far
// is flushed first, or execv would discard it.
[[noreturn]] void exec_helper(char** argv) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) fail("/proc/self/exe", ec.message());
  const std::string helper = (self.parent_path() / kImageHelper).string();
  std::cout.flush();
  std::fflush(nullptr);
  ::execv(helper.c_str(), argv);
  const int exec_errno = errno;  // before anything else can change it
  fail(helper, std::string("cannot run: ") + std::strerror(exec_errno) + " (" + kImageHelper +
                   " belongs beside quadrics)");
}

}  // namespace

void add_helper_command(CLI::App& app, const std::string& name, const std::string& description,
                        char** argv) {
  CLI::App* cmd = app.add_subcommand(name, description);
  cmd->set_help_flag();
  cmd->prefix_command();
  // At the end of this subcommand's parse, before the top level handles its own -h: so
  // `quadrics -h render` also shows render's help (the helper's).
  cmd->parse_complete_callback([argv] { exec_helper(argv); });
}

}  // namespace quadrics::cli
