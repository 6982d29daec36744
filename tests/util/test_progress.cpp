// util/progress.hpp: the progress bar stays silent when disabled or when stderr is no terminal.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "util/progress.hpp"

namespace quadrics {
namespace {

// GoogleTest's stderr capture redirects the file descriptor to a temporary file, so stderr is
// no terminal while it runs.
TEST(ProgressBar, DisabledDrawsNothing) {
  testing::internal::CaptureStderr();
  {
    util::ProgressBar bar("reconstruct", 1000, false);
    for (int i = 0; i < 1000; ++i) bar.advance();
    bar.finish();
    bar.finish();  // twice is harmless
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

TEST(ProgressBar, EnabledButNotATerminalDrawsNothing) {
  testing::internal::CaptureStderr();
  {
    util::ProgressBar bar("sample", 10);
    bar.advance(4);
    std::this_thread::sleep_for(std::chrono::milliseconds(150));  // past the redraw interval
    bar.advance(6);
  }  // the destructor finishes
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace quadrics
