#pragma once
// The viewer's window (GLFW, OpenGL through Mesa or any driver): shows the session's image as
// one texture, uploaded once per traced step, and turns the mouse and keys into the session's
// input. The only code of the project that touches GLFW or OpenGL; everything it shows comes
// from the Session (session.hpp).
#include <memory>
#include <optional>
#include <string>

#include "viewer/script.hpp"
#include "viewer/session.hpp"

namespace quadrics::viewer {

class Window {
 public:
  // Opens a window of that size. Throws quadrics::Error "display: ..." when none can be opened
  // (no X11 or Wayland display): open it before loading anything, so that fails at once.
  Window(int width, int height, const std::string& title);
  ~Window();
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  // Shows the session until the window is closed, `q`/Esc is pressed or, with a script, the
  // script ends (one script command per shown frame). Throws whatever the session throws for
  // bad input.
  void run(Session& session, std::optional<Script> script = std::nullopt);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quadrics::viewer
