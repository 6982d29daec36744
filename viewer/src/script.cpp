// Viewer scripts (script.hpp).
#include "viewer/script.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "renderer/framebuffer.hpp"
#include "util/error.hpp"

namespace quadrics::viewer {

namespace {

struct Syntax {
  const char* name;
  ScriptCommand::Kind kind;
  int numbers;  // how many numbers follow (-1: not numbers)
};
constexpr Syntax kSyntax[] = {
    {"orbit", ScriptCommand::Kind::Orbit, 2},   {"pan", ScriptCommand::Kind::Pan, 2},
    {"zoom", ScriptCommand::Kind::Zoom, 1},     {"camera", ScriptCommand::Kind::Camera, 6},
    {"size", ScriptCommand::Kind::Size, 2},     {"key", ScriptCommand::Kind::Key, -1},
    {"frames", ScriptCommand::Kind::Frames, 1}, {"screenshot", ScriptCommand::Kind::Screenshot, -1},
    {"quit", ScriptCommand::Kind::Quit, 0},     {"spin", ScriptCommand::Kind::SpinBegin, 2},
};

std::vector<std::string> words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> w;
  for (std::string s; in >> s;) w.push_back(s);
  return w;
}

bool finite_number(const std::string& s, double& v) {
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(v);
}

}  // namespace

Script parse_script(const std::string& text, const std::string& name,
                    const std::filesystem::path& base_dir) {
  Script script;
  script.name = name;
  std::istringstream in(text);
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    const std::vector<std::string> w = words(line);
    if (w.empty()) continue;
    const std::string where = name + ": line " + std::to_string(number);
    const Syntax* syntax = nullptr;
    for (const Syntax& s : kSyntax)
      if (w[0] == s.name) syntax = &s;
    if (!syntax)
      fail(where, "unknown command '" + w[0] +
                      "' (expected orbit, pan, zoom, camera, size, key, frames, spin, screenshot "
                      "or quit)");
    ScriptCommand c;
    c.kind = syntax->kind;
    c.line = number;
    const std::size_t args = w.size() - 1;
    if (syntax->numbers >= 0) {
      if (args != std::size_t(syntax->numbers))
        fail(where, w[0] + " takes " + std::to_string(syntax->numbers) + " numbers, got " +
                        std::to_string(args) + " arguments");
      for (std::size_t i = 1; i < w.size(); ++i) {
        double v = 0;
        if (!finite_number(w[i], v)) fail(where, "expected a finite number, got '" + w[i] + "'");
        c.numbers.push_back(v);
      }
    } else if (args != 1) {
      fail(where, w[0] + " takes one argument, got " + std::to_string(args));
    }
    switch (c.kind) {
      case ScriptCommand::Kind::Zoom:
        if (!(c.numbers[0] > 0)) fail(where, "zoom: expected a factor > 0");
        break;
      case ScriptCommand::Kind::Size:
      case ScriptCommand::Kind::Frames:
        for (double v : c.numbers)
          if (v != std::floor(v) || v < (c.kind == ScriptCommand::Kind::Size ? 1 : 0) || v > 32768)
            fail(where, w[0] + ": expected whole numbers in [" +
                            (c.kind == ScriptCommand::Kind::Size ? "1" : "0") + ", 32768]");
        break;
      case ScriptCommand::Kind::SpinBegin: {
        const double n = c.numbers[0];
        if (n != std::floor(n) || n < 1 || n > 100000)
          fail(where, "spin: expected a whole frame count in [1, 100000]");
        script.commands.push_back(c);
        ScriptCommand orbit = c;
        orbit.kind = ScriptCommand::Kind::Orbit;
        orbit.numbers = {c.numbers[1], 0};
        for (int i = 0; i < int(n); ++i) script.commands.push_back(orbit);
        c.kind = ScriptCommand::Kind::SpinEnd;
        break;
      }
      case ScriptCommand::Kind::Key: {
        const auto action = action_for_key(w[1]);
        if (!action) fail(where, "unknown key '" + w[1] + "' (see the key list: `key h`)");
        c.action = *action;
        break;
      }
      case ScriptCommand::Kind::Screenshot: {
        c.file = w[1];
        renderer::check_image_path(c.file);
        if (c.file.is_relative() && !base_dir.empty()) c.file = base_dir / c.file;
        break;
      }
      default:
        break;
    }
    script.commands.push_back(std::move(c));
  }
  return script;
}

Script load_script(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file.string(), "cannot open the script");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) fail(file.string(), "cannot read the script");
  return parse_script(text.str(), file.string());
}

bool ScriptRunner::next(Session& session) {
  if (done_) return false;
  if (at_ >= script_.commands.size()) {
    done_ = true;
    return false;
  }
  const ScriptCommand& c = script_.commands[at_++];
  const std::string where = script_.name + ": line " + std::to_string(c.line);
  try {
    // Moves need the camera, so a world; keys, spins and screenshots wait for every load
    // (a level or the tracer they started, Embree after the reference's first frames).
    session.wait_loaded();
    const auto& n = c.numbers;
    switch (c.kind) {
      case ScriptCommand::Kind::Orbit:
        if (!spin_timing_ && at_ >= 2 &&
            script_.commands[at_ - 2].kind == ScriptCommand::Kind::SpinBegin) {
          spin_timing_ = true;  // from the first orbit: N orbits, each followed by one frame
          spin_start_ = std::chrono::steady_clock::now();
        }
        session.camera().orbit(n[0], n[1]);
        session.view_changed();
        break;
      case ScriptCommand::Kind::Pan:
        session.camera().pan(n[0], n[1]);
        session.view_changed();
        break;
      case ScriptCommand::Kind::Zoom:
        session.camera().zoom(n[0]);
        session.view_changed();
        break;
      case ScriptCommand::Kind::Camera: {
        renderer::CameraDesc d = session.camera().camera();
        d.eye = Vec3(n[0], n[1], n[2]);
        d.look_at = Vec3(n[3], n[4], n[5]);
        renderer::Camera check(d, session.width(), session.height());  // throws if degenerate
        session.camera().set(d);
        session.view_changed();
        break;
      }
      case ScriptCommand::Kind::Size:
        session.set_size(int(n[0]), int(n[1]));
        break;
      case ScriptCommand::Kind::Key:
        session.wait();
        if (!session.apply(c.action)) done_ = true;
        session.wait();
        break;
      case ScriptCommand::Kind::Frames:
        for (int i = 0; i < int(n[0]); ++i) session.step();
        break;
      case ScriptCommand::Kind::Screenshot: {
        const std::string command = session.screenshot(c.file);
        std::printf("view: wrote %s; the same image: %s\n", c.file.string().c_str(),
                    command.c_str());
        std::fflush(stdout);
        break;
      }
      case ScriptCommand::Kind::Quit:
        done_ = true;
        break;
      case ScriptCommand::Kind::SpinBegin:
        session.wait();
        spin_timing_ = false;
        break;
      case ScriptCommand::Kind::SpinEnd: {
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - spin_start_).count();
        const FrameStats& f = session.frame_stats();
        std::printf(
            "view: spin: %d frames in %.3f s: %.1f frames/s (last frame %dx%d, %.1f ms, %.1f "
            "Mrays/s)\n",
            int(n[0]), seconds, n[0] / seconds, f.width, f.height, f.seconds * 1e3, f.mrays);
        std::fflush(stdout);
        spin_timing_ = false;
        break;
      }
    }
  } catch (const std::runtime_error& e) {
    fail(where, e.what());
  }
  if (done_) return false;
  return true;
}

void run_headless(Session& session, Script script) {
  ScriptRunner runner(std::move(script));
  session.wait_loaded();
  while (runner.next(session)) session.step();
}

}  // namespace quadrics::viewer
