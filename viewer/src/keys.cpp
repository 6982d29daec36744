// The key table (keys.hpp).
#include "viewer/keys.hpp"

#include <array>

namespace quadrics::viewer {

namespace {
constexpr std::array kBindings{
    KeyBinding{"1", Action::AovColor, "show color (shaded)"},
    KeyBinding{"2", Action::AovNormal, "show normals"},
    KeyBinding{"3", Action::AovDepth, "show depth"},
    KeyBinding{"4", Action::AovKind, "show cell kinds (general red, bivariate blue, caps green)"},
    KeyBinding{"5", Action::AovCells, "show cells (a color per leaf)"},
    KeyBinding{"[", Action::Coarser, "coarser error level (the next stored level up)"},
    KeyBinding{"]", Action::Finer, "finer error level"},
    KeyBinding{"s", Action::ToggleShadows, "shadows on/off"},
    KeyBinding{"a", Action::ToggleAo, "ambient occlusion on/off"},
    KeyBinding{"t", Action::ToggleTracer, "tracer: Embree / kD-tree reference"},
    KeyBinding{"p", Action::ScreenshotPng, "screenshot to PNG (all --spp samples)"},
    KeyBinding{"e", Action::ScreenshotExr, "screenshot to EXR (every AOV)"},
    KeyBinding{"r", Action::ResetCamera, "reset the camera"},
    KeyBinding{"left", Action::OrbitLeft, "orbit left"},
    KeyBinding{"right", Action::OrbitRight, "orbit right"},
    KeyBinding{"up", Action::OrbitUp, "orbit up"},
    KeyBinding{"down", Action::OrbitDown, "orbit down"},
    KeyBinding{"+", Action::ZoomIn, "zoom in"},
    KeyBinding{"-", Action::ZoomOut, "zoom out"},
    KeyBinding{"h", Action::Help, "print this list"},
    KeyBinding{"q", Action::Quit, "quit"},
    KeyBinding{"esc", Action::Quit, "quit"},
};
}  // namespace

std::span<const KeyBinding> key_bindings() { return kBindings; }

std::optional<Action> action_for_key(std::string_view key) {
  for (const KeyBinding& b : kBindings)
    if (b.key == key) return b.action;
  return std::nullopt;
}

std::string key_help() {
  std::string s =
      "quadrics view: mouse: left drag orbits, right or middle drag (or shift + left) pans, the "
      "wheel zooms\n";
  for (const KeyBinding& b : kBindings) {
    s += "  ";
    s += b.key;
    s.append(b.key.size() < 6 ? 6 - b.key.size() : 1, ' ');
    s += b.description;
    s += '\n';
  }
  return s;
}

}  // namespace quadrics::viewer
