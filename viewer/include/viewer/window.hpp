#pragma once
// The viewer's window (GLFW, OpenGL through Mesa or any driver): shows the session's image as
// one texture, uploaded once per traced step, and turns the mouse and keys into the session's
// input. The only code of the project that touches GLFW or OpenGL; everything it shows comes
// from the Session (session.hpp).
#include <optional>

#include "viewer/script.hpp"
#include "viewer/session.hpp"

namespace quadrics::viewer {

// Opens a window of the session's size and runs until it is closed, `q`/Esc is pressed or, with
// a script, the script ends (one script command per shown frame). Throws quadrics::Error
// "display: ..." when no window can be opened (no X11 or Wayland display), and whatever the
// session throws for bad input.
void run_window(Session& session, std::optional<Script> script = std::nullopt);

}  // namespace quadrics::viewer
