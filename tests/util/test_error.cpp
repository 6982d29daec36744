// quadrics::Error and quadrics::fail (util/error.hpp): the one error type, "<where>: <problem>".
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

#include "util/error.hpp"

namespace quadrics {
namespace {

// The message fail() throws; fails the test if it throws anything else.
std::string message_of_fail(std::string_view where, std::string_view problem) {
  try {
    fail(where, problem);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "fail() returned";
  return {};
}

TEST(Error, MessageIsWhereColonProblem) {
  EXPECT_EQ(std::string(Error("cloud.ply", "truncated body").what()), "cloud.ply: truncated body");
  EXPECT_EQ(message_of_fail("--error", "must be positive"), "--error: must be positive");
  // `where` is kept verbatim, colons and spaces included.
  EXPECT_EQ(message_of_fail("scene.json: objects[1]", "unknown type 'cube'"),
            "scene.json: objects[1]: unknown type 'cube'");
}

TEST(Error, EmptyWhereGivesTheProblemAlone) {
  EXPECT_EQ(std::string(Error("", "out of memory").what()), "out of memory");
  EXPECT_EQ(message_of_fail({}, "no input"), "no input");
  // An empty problem still names the place.
  EXPECT_EQ(message_of_fail("x.qsm", ""), "x.qsm: ");
}

TEST(Error, IsARuntimeErrorAndFailNeverReturns) {
  static_assert(std::is_base_of_v<std::runtime_error, Error>);
  EXPECT_THROW(fail("a", "b"), Error);
  EXPECT_THROW(fail("a", "b"), std::runtime_error);
  try {
    fail(std::string("model.qsm"), std::string("version 7 not supported"));
  } catch (const std::runtime_error& e) {  // callers that only know std::runtime_error
    EXPECT_STREQ(e.what(), "model.qsm: version 7 not supported");
  }
}

}  // namespace
}  // namespace quadrics
