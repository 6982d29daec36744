#pragma once
#include <array>

namespace quadrics {

struct Ray {
  std::array<double, 3> origin{0, 0, 0};
  std::array<double, 3> direction{0, 0, 1};  // need not be unit length
};

}  // namespace quadrics
