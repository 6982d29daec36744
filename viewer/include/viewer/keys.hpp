#pragma once
// What the viewer's keys do: one table, read by the window (GLFW key presses), by scripts
// (`key K` lines) and by the help text, so the three cannot disagree.
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace quadrics::viewer {

enum class Action {
  AovColor,
  AovNormal,
  AovDepth,
  AovKind,
  AovCells,
  Coarser,  // the next coarser stored error level
  Finer,    // the next finer one
  ToggleShadows,
  ToggleAo,
  ToggleTracer,  // Embree <-> the kD-tree reference
  ScreenshotPng,
  ScreenshotExr,
  ResetCamera,
  OrbitLeft,
  OrbitRight,
  OrbitUp,
  OrbitDown,
  ZoomIn,
  ZoomOut,
  Help,
  Quit,
};

struct KeyBinding {
  std::string_view key;  // one character, or a name: esc, left, right, up, down
  Action action;
  std::string_view description;
};

// Every binding, in the order the help lists them.
std::span<const KeyBinding> key_bindings();
// The action bound to `key` (as in KeyBinding::key), if any.
std::optional<Action> action_for_key(std::string_view key);
// The key list with the mouse controls, one binding a line (printed by `h`).
std::string key_help();

// Degrees one arrow-key press orbits, and the zoom factor of one +/- press.
inline constexpr double kKeyOrbitDegrees = 10;
inline constexpr double kKeyZoom = 0.8;

}  // namespace quadrics::viewer
