// util::AtomicFile: outputs replace their target only when complete (the CLI tests make real
// writes fail; these cover the steps the CLI cannot reach: an abandoned write, a failed rename).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "util/atomic_file.hpp"
#include "util/error.hpp"

namespace quadrics::util {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("quadrics_atomic_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string read(const fs::path& p) const {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  void write(const fs::path& p, const std::string& bytes) const {
    std::ofstream(p, std::ios::binary) << bytes;
  }
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const auto& e : fs::directory_iterator(dir_)) n.push_back(e.path().filename().string());
    std::sort(n.begin(), n.end());
    return n;
  }

  fs::path dir_;
};

TEST_F(AtomicFileTest, CommitReplacesTheTargetAndKeepsItsMode) {
  const fs::path target = dir_ / "out.txt";
  write(target, "old");
  ::chmod(target.c_str(), 0640);
  {
    AtomicFile file(target);
    file.write("new ");
    std::fprintf(file.stream(), "%d\n", 42);
    EXPECT_EQ(read(target), "old");  // nothing shows before the commit
    file.commit();
  }
  EXPECT_EQ(read(target), "new 42\n");
  struct stat st {};
  ASSERT_EQ(::stat(target.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  EXPECT_EQ(names(), std::vector<std::string>{"out.txt"});
}

// A writer that throws half way (its own error, or the caller's) leaves the old file.
TEST_F(AtomicFileTest, AbandonedWriteLeavesTheOldFileAndNoTemporary) {
  const fs::path target = dir_ / "out.txt";
  write(target, "old");
  {
    AtomicFile file(target);
    file.write("half of the new");
  }
  EXPECT_EQ(read(target), "old");
  EXPECT_EQ(names(), std::vector<std::string>{"out.txt"});
}

// The rename fails when the target became a non-empty directory after the write began.
TEST_F(AtomicFileTest, FailedRenameNamesTheTargetAndRemovesTheTemporary) {
  const fs::path target = dir_ / "out.txt";
  AtomicFile file(target);
  file.write("new");
  fs::create_directories(target);
  write(target / "keep", "kept");
  try {
    file.commit();
    ADD_FAILURE() << "commit succeeded over a directory";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(target.string() + ": cannot replace: ", 0), 0u)
        << e.what();
  }
  EXPECT_EQ(read(target / "keep"), "kept");
  EXPECT_EQ(names(), std::vector<std::string>{"out.txt"});
}

TEST_F(AtomicFileTest, MissingDirectoryOrDirectoryTargetFailsNamingTheTarget) {
  const fs::path missing = dir_ / "no" / "such" / "out.txt";
  EXPECT_THROW(
      {
        try {
          AtomicFile file(missing);
        } catch (const Error& e) {
          EXPECT_EQ(std::string(e.what()),
                    missing.string() + ": cannot write: No such file or directory");
          throw;
        }
      },
      Error);
  EXPECT_THROW(
      {
        try {
          write_file_atomically(dir_, "x");
        } catch (const Error& e) {
          EXPECT_EQ(std::string(e.what()), dir_.string() + ": is a directory");
          throw;
        }
      },
      Error);
}

}  // namespace
}  // namespace quadrics::util
