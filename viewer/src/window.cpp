// The GLFW window (window.hpp). OpenGL 1.1 only, through the fixed-function pipeline: one
// texture the size of the traced image, drawn as a quad over the window; while the first world
// loads, a progress bar made of two scissored clears. No GL beyond that, so any GL driver
// (Mesa's software llvmpipe under Xvfb included) runs it.
#include "viewer/window.hpp"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "util/error.hpp"

namespace quadrics::viewer {

namespace {

using Clock = std::chrono::steady_clock;

// glfwInit and glfwTerminate as one scope.
class Glfw {
 public:
  Glfw() {
    if (!glfwInit()) {
      const char* description = nullptr;
      glfwGetError(&description);
      fail("display", std::string("cannot open a window (") +
                          (description ? description : "GLFW could not start") +
                          "); `quadrics view --script FILE` renders without one");
    }
  }
  ~Glfw() { glfwTerminate(); }
  Glfw(const Glfw&) = delete;
  Glfw& operator=(const Glfw&) = delete;
};

// What the callbacks need, reached through the window's user pointer (no global state).
struct WindowState {
  explicit WindowState(Session& s) : session(s) {}
  Session& session;
  bool quit = false;
  bool dragging = false, panning = false;
  double last_x = 0, last_y = 0;
  int window_height = 1;
};

WindowState& state_of(GLFWwindow* w) {
  return *static_cast<WindowState*>(glfwGetWindowUserPointer(w));
}

void apply(WindowState& s, Action a) {
  // Nothing may leave a GLFW callback by an exception (it would unwind through C): a failed
  // screenshot or load is reported and the view goes on.
  try {
    if (!s.session.apply(a)) s.quit = true;
  } catch (const std::exception& e) {
    std::cerr << "quadrics: error: " << e.what() << "\n";
  }
}

void on_key(GLFWwindow* w, int key, int, int action, int) {
  if (action != GLFW_PRESS && action != GLFW_REPEAT) return;
  WindowState& s = state_of(w);
  const char* name = nullptr;
  switch (key) {
    case GLFW_KEY_ESCAPE:
      name = "esc";
      break;
    case GLFW_KEY_LEFT:
      name = "left";
      break;
    case GLFW_KEY_RIGHT:
      name = "right";
      break;
    case GLFW_KEY_UP:
      name = "up";
      break;
    case GLFW_KEY_DOWN:
      name = "down";
      break;
    default:
      return;  // printable keys arrive as characters (on_char), in the keyboard's layout
  }
  if (const auto a = action_for_key(name)) apply(s, *a);
}

void on_char(GLFWwindow* w, unsigned int codepoint) {
  if (codepoint >= 128) return;
  const char c = char(codepoint);
  if (const auto a = action_for_key(std::string_view(&c, 1))) apply(state_of(w), *a);
}

void on_button(GLFWwindow* w, int button, int action, int mods) {
  WindowState& s = state_of(w);
  glfwGetCursorPos(w, &s.last_x, &s.last_y);
  const bool down = action == GLFW_PRESS;
  if (button == GLFW_MOUSE_BUTTON_LEFT && !(mods & GLFW_MOD_SHIFT)) s.dragging = down;
  if (button == GLFW_MOUSE_BUTTON_RIGHT || button == GLFW_MOUSE_BUTTON_MIDDLE ||
      (button == GLFW_MOUSE_BUTTON_LEFT && (mods & GLFW_MOD_SHIFT)))
    s.panning = down;
  if (!down) s.dragging = s.panning = false;
}

// A drag across the window's height orbits 180 degrees; a pan follows the cursor.
void on_cursor(GLFWwindow* w, double x, double y) {
  WindowState& s = state_of(w);
  const double dx = x - s.last_x, dy = y - s.last_y;
  s.last_x = x, s.last_y = y;
  if ((!s.dragging && !s.panning) || !s.session.has_world()) return;
  const double h = std::max(s.window_height, 1);
  if (s.dragging)
    s.session.camera().orbit(-180 * dx / h, 180 * dy / h);
  else
    s.session.camera().pan(dx / h, -dy / h);
  s.session.view_changed();
}

void on_scroll(GLFWwindow* w, double, double dy) {
  WindowState& s = state_of(w);
  if (!s.session.has_world()) return;
  s.session.camera().zoom(std::pow(0.9, dy));
  s.session.view_changed();
}

void on_resize(GLFWwindow* w, int width, int height) {
  if (width < 1 || height < 1) return;  // minimized
  WindowState& s = state_of(w);
  s.window_height = height;
  s.session.set_size(width, height);
}

// A filled rectangle in window pixels (origin bottom left), by a scissored clear.
void fill(int x, int y, int w, int h, float r, float g, float b) {
  glScissor(x, y, w, h);
  glClearColor(r, g, b, 1);
  glClear(GL_COLOR_BUFFER_BIT);
}

void draw_progress(int width, int height, double fraction) {
  glEnable(GL_SCISSOR_TEST);
  fill(0, 0, width, height, 0.18f, 0.18f, 0.2f);
  const int bw = width * 3 / 5, bh = std::max(height / 40, 6);
  const int x = (width - bw) / 2, y = (height - bh) / 2;
  fill(x - 2, y - 2, bw + 4, bh + 4, 0.5f, 0.5f, 0.55f);
  fill(x, y, bw, bh, 0.1f, 0.1f, 0.12f);
  fill(x, y, int(bw * std::clamp(fraction, 0.0, 1.0)), bh, 0.85f, 0.62f, 0.3f);
  glDisable(GL_SCISSOR_TEST);
}

// The image as a texture over the whole window (a smaller moving frame is magnified).
class ImageQuad {
 public:
  ImageQuad() { glGenTextures(1, &texture_); }
  ~ImageQuad() { glDeleteTextures(1, &texture_); }
  ImageQuad(const ImageQuad&) = delete;
  ImageQuad& operator=(const ImageQuad&) = delete;

  void upload(const std::vector<std::uint8_t>& rgb, int width, int height) {
    glBindTexture(GL_TEXTURE_2D, texture_);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    if (width != width_ || height != height_) {
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP);
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, width, height, 0, GL_RGB, GL_UNSIGNED_BYTE,
                   rgb.data());
      width_ = width, height_ = height;
    } else {
      glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
    }
  }

  void draw(int window_width, int window_height) const {
    glViewport(0, 0, window_width, window_height);
    if (width_ == 0) return;
    glEnable(GL_TEXTURE_2D);
    glBindTexture(GL_TEXTURE_2D, texture_);
    glBegin(GL_QUADS);  // texture row 0 is the image's top row
    glTexCoord2f(0, 1), glVertex2f(-1, -1);
    glTexCoord2f(1, 1), glVertex2f(1, -1);
    glTexCoord2f(1, 0), glVertex2f(1, 1);
    glTexCoord2f(0, 0), glVertex2f(-1, 1);
    glEnd();
    glDisable(GL_TEXTURE_2D);
  }

 private:
  GLuint texture_ = 0;
  int width_ = 0, height_ = 0;
};

}  // namespace

// GLFW, started once for the window's lifetime: opening the display a second time would race
// an X server without other clients (Xvfb), which resets when its last client leaves.
struct Window::Impl {
  Glfw glfw;
  std::unique_ptr<GLFWwindow, void (*)(GLFWwindow*)> window{nullptr, glfwDestroyWindow};
};

Window::Window(int width, int height, const std::string& title) : impl_(std::make_unique<Impl>()) {
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 2);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 1);
  impl_->window.reset(glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr));
  if (!impl_->window) {
    const char* description = nullptr;
    glfwGetError(&description);
    fail("display", std::string("cannot open a window: ") +
                        (description ? description : "glfwCreateWindow failed"));
  }
  glfwMakeContextCurrent(impl_->window.get());
  glfwSwapInterval(0);  // show frames as they are traced: the title's frame time is the tracer's
}

// The window goes before glfwTerminate (Impl's members are destroyed in reverse order).
Window::~Window() = default;

void Window::run(Session& session, std::optional<Script> script) {
  GLFWwindow* window = impl_->window.get();
  WindowState state(session);
  glfwSetWindowUserPointer(window, &state);
  glfwSetKeyCallback(window, on_key);
  glfwSetCharCallback(window, on_char);
  glfwSetMouseButtonCallback(window, on_button);
  glfwSetCursorPosCallback(window, on_cursor);
  glfwSetScrollCallback(window, on_scroll);
  glfwSetFramebufferSizeCallback(window, on_resize);
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window, &fw, &fh);
  on_resize(window, fw, fh);
  std::optional<ScriptRunner> runner;
  if (script) runner.emplace(std::move(*script));
  if (!runner) std::printf("quadrics view: press h for the key list\n");
  std::fflush(stdout);

  ImageQuad quad;
  std::vector<std::uint8_t> rgb;  // the texture's pixels, reused frame to frame
  auto last_title = Clock::now() - std::chrono::seconds(1);
  while (!state.quit && !glfwWindowShouldClose(window)) {
    if (runner && session.loaded() && !runner->next(session)) break;
    bool changed = false;
    try {
      changed = session.step();
    } catch (const quadrics::Error& e) {
      if (!session.has_world() || runner) throw;  // bad input, or a script: fatal
      std::cerr << "quadrics: error: " << e.what() << "\n";
    }
    glfwGetFramebufferSize(window, &fw, &fh);
    if (!session.has_world()) {
      draw_progress(fw, fh, session.progress().fraction);
      glfwSwapBuffers(window);
    } else {
      if (changed) {
        const renderer::Framebuffer& fb = session.image();
        session.display_rgb(rgb);
        quad.upload(rgb, fb.width, fb.height);
      }
      quad.draw(fw, fh);
      glfwSwapBuffers(window);
    }
    if (Clock::now() - last_title > std::chrono::milliseconds(200) || changed) {
      glfwSetWindowTitle(window, session.title().c_str());
      last_title = Clock::now();
    }
    if (session.idle() && !runner)
      glfwWaitEventsTimeout(0.25);
    else if (!session.has_world())
      glfwWaitEventsTimeout(0.03);
    else
      glfwPollEvents();
  }
}

}  // namespace quadrics::viewer
