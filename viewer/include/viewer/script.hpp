#pragma once
// `quadrics view --script FILE`: camera moves and key presses replayed one line at a time, for
// tests and for users (README, "Viewer"). A line is a command and its arguments, blank lines
// and `#` comments are skipped:
//   orbit YAW PITCH      turn the camera (degrees: about the up axis, then up/down)
//   pan DX DY            move the view (view heights: right, up)
//   zoom F               scale the distance to the target (F < 1 comes closer)
//   camera EX EY EZ LX LY LZ   put the eye at E looking at L
//   size W H             the view's size in pixels
//   key K                a key as the window has it (K: a character of the key list, or esc,
//                        left, right, up, down)
//   frames N             N more steps of the progressive loop (every command is followed by one,
//                        as the window traces one frame between inputs)
//   spin N DEG           N frames of a moving view, each after an orbit of DEG degrees, then
//                        prints the frames per second (the figures in the README)
//   screenshot FILE      the view with all --spp samples to FILE (.png, .jpg or .exr); prints
//                        the `quadrics render` command that writes the same image
//   quit                 stop here
// Moves wait for a world to be shown; keys, spins and screenshots wait for every load (a level or
// tracer change loads before the next line).
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "viewer/keys.hpp"
#include "viewer/session.hpp"

namespace quadrics::viewer {

struct ScriptCommand {
  enum class Kind {
    Orbit,
    Pan,
    Zoom,
    Camera,
    Size,
    Key,
    Frames,
    Screenshot,
    Quit,
    SpinBegin,  // `spin N DEG` is SpinBegin, N orbits, SpinEnd
    SpinEnd,
  };
  Kind kind = Kind::Quit;
  int line = 0;                  // 1-based, for messages
  std::vector<double> numbers;   // orbit, pan, zoom, camera, size, frames
  Action action = Action::Quit;  // key
  std::filesystem::path file;    // screenshot
};

struct Script {
  std::string name;  // the file, for messages
  std::vector<ScriptCommand> commands;
};

// Parses script text; errors throw quadrics::Error "NAME: line L: problem". Screenshot paths are
// checked for a known image extension and resolved against `base_dir` when relative.
Script parse_script(const std::string& text, const std::string& name,
                    const std::filesystem::path& base_dir = {});
// Reads and parses a script file (relative screenshot paths stay relative to the current
// directory, as on the command line).
Script load_script(const std::filesystem::path& file);

// Runs a script's commands against a session, one per call to next(), so a window can show a
// frame between them.
class ScriptRunner {
 public:
  explicit ScriptRunner(Script script) : script_(std::move(script)) {}
  // Runs the next command (waiting for the session's load first). Returns false once the
  // script has ended or quit. Errors throw quadrics::Error naming the script and line.
  bool next(Session& session);
  bool done() const { return done_; }

 private:
  Script script_;
  std::size_t at_ = 0;
  bool done_ = false;
  std::chrono::steady_clock::time_point spin_start_;
  bool spin_timing_ = false;
};

// A whole script without a window: the session's frames are traced (one step after each
// command, as in the window), never shown.
void run_headless(Session& session, Script script);

}  // namespace quadrics::viewer
