#pragma once
// The one error vocabulary of every library: failures throw quadrics::Error, whose message is
// "<where>: <problem>", where `where` names the file, the option or the API entry point at
// fault. main() catches once and prints "quadrics: error: <message>" (cli/src/main.cpp).
#include <stdexcept>
#include <string>
#include <string_view>

namespace quadrics {

class Error : public std::runtime_error {
 public:
  Error(std::string_view where, std::string_view problem)
      : std::runtime_error(where.empty() ? std::string(problem)
                                         : std::string(where) + ": " + std::string(problem)) {}
};

// Throws Error(where, problem).
[[noreturn]] inline void fail(std::string_view where, std::string_view problem) {
  throw Error(where, problem);
}

}  // namespace quadrics
