// The key table (viewer/src/keys.cpp).
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "viewer/keys.hpp"

namespace quadrics::viewer {
namespace {

TEST(Keys, EveryKeyIsBoundOnceAndListedInTheHelp) {
  std::set<std::string_view> keys;
  const std::string help = key_help();
  for (const KeyBinding& b : key_bindings()) {
    EXPECT_TRUE(keys.insert(b.key).second) << b.key;
    EXPECT_EQ(action_for_key(b.key), b.action);
    EXPECT_NE(help.find("  " + std::string(b.key) + " "), std::string::npos) << b.key;
    EXPECT_NE(help.find(std::string(b.description)), std::string::npos) << b.description;
  }
  EXPECT_FALSE(action_for_key("Z"));
  EXPECT_FALSE(action_for_key(""));
}

TEST(Keys, TheIssuesKeysAreThere) {
  EXPECT_EQ(action_for_key("1"), Action::AovColor);
  EXPECT_EQ(action_for_key("5"), Action::AovCells);
  EXPECT_EQ(action_for_key("["), Action::Coarser);
  EXPECT_EQ(action_for_key("]"), Action::Finer);
  EXPECT_EQ(action_for_key("s"), Action::ToggleShadows);
  EXPECT_EQ(action_for_key("a"), Action::ToggleAo);
  EXPECT_EQ(action_for_key("t"), Action::ToggleTracer);
  EXPECT_EQ(action_for_key("p"), Action::ScreenshotPng);
  EXPECT_EQ(action_for_key("e"), Action::ScreenshotExr);
  EXPECT_EQ(action_for_key("r"), Action::ResetCamera);
  EXPECT_EQ(action_for_key("h"), Action::Help);
  EXPECT_EQ(action_for_key("esc"), Action::Quit);
}

}  // namespace
}  // namespace quadrics::viewer
