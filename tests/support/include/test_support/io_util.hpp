#pragma once
// Helpers for the tests of file readers and their error messages (tests/io, tests/mesh): PLY
// bodies in any encoding and type, temp files, and "throws a runtime_error whose message
// contains ..." checks. Needs quadrics_io and GoogleTest.
#include <gtest/gtest.h>

#include <unistd.h>
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "io/ply.hpp"

namespace quadrics::test {

// Appends PLY body values: binary (host LE, swapped for BE) or ascii tokens.
class PlyBody {
 public:
  explicit PlyBody(io::ply::Encoding encoding) : encoding_(encoding) {}

  // `type` is a PLY type name ("uchar", "float64", ...).
  void put(const std::string& type, double value) {
    if (encoding_ == io::ply::Encoding::ascii) {
      std::ostringstream s;
      s.precision(17);
      s << value;
      bytes += s.str() + " ";
      return;
    }
    if (type == "char" || type == "int8")
      put_binary(static_cast<std::int8_t>(value));
    else if (type == "uchar" || type == "uint8")
      put_binary(static_cast<std::uint8_t>(value));
    else if (type == "short" || type == "int16")
      put_binary(static_cast<std::int16_t>(value));
    else if (type == "ushort" || type == "uint16")
      put_binary(static_cast<std::uint16_t>(value));
    else if (type == "int" || type == "int32")
      put_binary(static_cast<std::int32_t>(value));
    else if (type == "uint" || type == "uint32")
      put_binary(static_cast<std::uint32_t>(value));
    else if (type == "float" || type == "float32")
      put_binary(static_cast<float>(value));
    else if (type == "double" || type == "float64")
      put_binary(value);
    else
      throw std::logic_error("PlyBody: unknown type " + type);
  }
  void end_record() {
    if (encoding_ == io::ply::Encoding::ascii) bytes += "\n";
  }

  std::string bytes;

 private:
  template <class T>
  void put_binary(T value) {
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    if (encoding_ == io::ply::Encoding::binary_big_endian)
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
    bytes.append(raw, sizeof(T));
  }
  io::ply::Encoding encoding_;
};

inline std::string format_line(io::ply::Encoding encoding) {
  switch (encoding) {
    case io::ply::Encoding::ascii:
      return "format ascii 1.0\n";
    case io::ply::Encoding::binary_little_endian:
      return "format binary_little_endian 1.0\n";
    case io::ply::Encoding::binary_big_endian:
      return "format binary_big_endian 1.0\n";
  }
  return {};
}

inline const char* encoding_name(io::ply::Encoding encoding) {
  switch (encoding) {
    case io::ply::Encoding::ascii:
      return "ascii";
    case io::ply::Encoding::binary_little_endian:
      return "le";
    case io::ply::Encoding::binary_big_endian:
      return "be";
  }
  return "?";
}

// A per-test scratch directory, removed afterwards.
class TempDir {
 public:
  TempDir() {
    path_ = std::filesystem::temp_directory_path() /
            ("quadrics_io_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter()++));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::filesystem::path file(const std::string& name) const { return path_ / name; }
  std::filesystem::path write(const std::string& name, const std::string& bytes) const {
    const std::filesystem::path p = file(name);
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }

 private:
  static int& counter() {
    static int c = 0;
    return c;
  }
  std::filesystem::path path_;
};

// The message of the runtime_error `f` throws; fails the test if it throws nothing.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a std::runtime_error";
  return {};
}

#define EXPECT_ERROR_CONTAINS(statement, substring)                                      \
  do {                                                                                   \
    const std::string message_ = ::quadrics::test::error_of([&] { (void)(statement); }); \
    EXPECT_NE(message_.find(substring), std::string::npos)                               \
        << "message: '" << message_ << "' lacks '" << (substring) << "'";                \
  } while (0)

}  // namespace quadrics::test
