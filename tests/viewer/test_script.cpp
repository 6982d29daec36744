// Script parsing (viewer/src/script.cpp); running scripts is test_session.cpp's.
#include <gtest/gtest.h>

#include "util/error.hpp"
#include "viewer/script.hpp"

namespace quadrics::viewer {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_script(text, "s.txt");
  } catch (const quadrics::Error& e) {
    return e.what();
  }
  return "";
}

TEST(Script, ParsesEveryCommandSkippingCommentsAndBlankLines) {
  const Script s = parse_script(
      "# a session\n\norbit 30 -10\npan 0.1 0.2  # trailing comment\nzoom 0.5\n"
      "camera 0 0 5 0 0 0\nsize 320 240\nkey ]\nkey esc\nframes 3\nscreenshot a.png\nquit\n",
      "s.txt", "/tmp/dir");
  ASSERT_EQ(s.commands.size(), 10u);
  EXPECT_EQ(s.commands[0].kind, ScriptCommand::Kind::Orbit);
  EXPECT_EQ(s.commands[0].numbers, (std::vector<double>{30, -10}));
  EXPECT_EQ(s.commands[0].line, 3);
  EXPECT_EQ(s.commands[1].numbers, (std::vector<double>{0.1, 0.2}));
  EXPECT_EQ(s.commands[3].numbers.size(), 6u);
  EXPECT_EQ(s.commands[5].action, Action::Finer);
  EXPECT_EQ(s.commands[6].action, Action::Quit);
  EXPECT_EQ(s.commands[7].kind, ScriptCommand::Kind::Frames);
  EXPECT_EQ(s.commands[8].file, std::filesystem::path("/tmp/dir/a.png"));
  EXPECT_EQ(s.commands[9].kind, ScriptCommand::Kind::Quit);
}

TEST(Script, ErrorsNameTheFileAndLine) {
  EXPECT_EQ(error_of("orbit 1 2\ntwirl 3\n"),
            "s.txt: line 2: unknown command 'twirl' (expected orbit, pan, zoom, camera, size, "
            "key, frames, spin, screenshot or quit)");
  EXPECT_EQ(error_of("spin 0 5\n"),
            "s.txt: line 1: spin: expected a whole frame count in [1, 100000]");
  EXPECT_EQ(error_of("orbit 1\n"), "s.txt: line 1: orbit takes 2 numbers, got 1 arguments");
  EXPECT_EQ(error_of("zoom nan\n"), "s.txt: line 1: expected a finite number, got 'nan'");
  EXPECT_EQ(error_of("zoom 0\n"), "s.txt: line 1: zoom: expected a factor > 0");
  EXPECT_EQ(error_of("size 10.5 3\n"), "s.txt: line 1: size: expected whole numbers in [1, 32768]");
  EXPECT_EQ(error_of("key Z\n"), "s.txt: line 1: unknown key 'Z' (see the key list: `key h`)");
  EXPECT_EQ(error_of("key\n"), "s.txt: line 1: key takes one argument, got 0");
  EXPECT_NE(error_of("screenshot a.bmp\n").find("a.bmp: unknown image format '.bmp'"),
            std::string::npos);
}

// spin N DEG: a timed run of N orbits, each followed by one frame.
TEST(Script, SpinIsTimedOrbits) {
  const Script s = parse_script("spin 3 5\n", "s.txt");
  ASSERT_EQ(s.commands.size(), 5u);
  EXPECT_EQ(s.commands[0].kind, ScriptCommand::Kind::SpinBegin);
  for (int i = 1; i <= 3; ++i) {
    EXPECT_EQ(s.commands[std::size_t(i)].kind, ScriptCommand::Kind::Orbit);
    EXPECT_EQ(s.commands[std::size_t(i)].numbers, (std::vector<double>{5, 0}));
  }
  EXPECT_EQ(s.commands[4].kind, ScriptCommand::Kind::SpinEnd);
}

TEST(Script, MissingFileIsNamed) {
  try {
    load_script("/nonexistent/s.txt");
    FAIL();
  } catch (const quadrics::Error& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/s.txt: cannot open the script");
  }
}

}  // namespace
}  // namespace quadrics::viewer
