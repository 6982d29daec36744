#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "cloud_io_finalize.hpp"
#include "io/cloud_io.hpp"
#include "io/ply.hpp"
#include "util/error.hpp"
#include "util/text.hpp"

namespace quadrics::io {
namespace {

inline bool is_separator(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == ',' || c == '\v' || c == '\f';
}

// Parses up to 7 numbers of one line (7 so that a 7-column line is detected); returns how
// many there were, or -1 with `bad` set to the offending token.
int parse_line(std::string_view line, double (&values)[7], std::string_view& bad) {
  int count = 0;
  const char* p = line.data();
  const char* end = p + line.size();
  while (true) {
    while (p < end && is_separator(*p)) ++p;
    if (p >= end) return count;
    const char* start = p;
    while (p < end && !is_separator(*p)) ++p;
    if (count == 7) return 8;  // too many: the exact number does not matter
    const char* first = start;
    if (*first == '+') ++first;
    const auto [stop, ec] = std::from_chars(first, p, values[count]);
    if (ec != std::errc{} || stop != p) {
      bad = std::string_view(start, static_cast<std::size_t>(p - start));
      return -1;
    }
    ++count;
  }
}

}  // namespace

// One point per line: "x y z" or "x y z nx ny nz", separated by blanks or commas. Blank lines
// and '#' comments (whole-line or trailing) are ignored. Every line needs the column count of
// the first data line.
PointCloud parse_xyz_cloud(std::string_view text, const std::string& name,
                           CloudReadReport* report) {
  PointCloud cloud;
  int columns = 0;
  const std::size_t lines_estimate =
      static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  std::size_t pos = 0, line_number = 0, first_data_line = 0;
  double values[7];
  while (pos < text.size()) {
    const char* start = text.data() + pos;
    const void* nl = std::memchr(start, '\n', text.size() - pos);
    const std::size_t length =
        nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - start) : text.size() - pos;
    std::string_view line(start, length);
    pos += length + 1;
    ++line_number;
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos)
      line = line.substr(0, hash);
    std::string_view bad;
    const int n = parse_line(line, values, bad);
    const auto where = [&] { return name + ":" + std::to_string(line_number); };
    if (n < 0) quadrics::fail(where(), "bad number '" + std::string(bad.substr(0, 40)) + "'");
    if (n == 0) continue;
    if (columns == 0) {
      if (n != 3 && n != 6)
        quadrics::fail(where(), "expected 3 (x y z) or 6 (x y z nx ny nz) columns, found " +
                                    (n > 7 ? std::string("more than 7") : std::to_string(n)));
      columns = n;
      first_data_line = line_number;
      for (std::vector<float>* v : {&cloud.x, &cloud.y, &cloud.z}) reserve_huge(*v, lines_estimate);
      if (columns == 6)
        for (std::vector<float>* v : {&cloud.nx, &cloud.ny, &cloud.nz})
          reserve_huge(*v, lines_estimate);
    } else if (n != columns) {
      quadrics::fail(where(), "expected " + std::to_string(columns) + " columns like line " +
                                  std::to_string(first_data_line) + ", found " +
                                  (n > 7 ? std::string("more than 7") : std::to_string(n)));
    }
    for (int k = 0; k < columns; ++k)
      if (const std::string why = util::float_range_problem(values[k]); !why.empty())
        quadrics::fail(where(), (k < 3 ? "coordinate " : "normal component ") + why);
    cloud.x.push_back(util::narrow_to_float(values[0]));
    cloud.y.push_back(util::narrow_to_float(values[1]));
    cloud.z.push_back(util::narrow_to_float(values[2]));
    if (columns == 6) {
      cloud.nx.push_back(util::narrow_to_float(values[3]));
      cloud.ny.push_back(util::narrow_to_float(values[4]));
      cloud.nz.push_back(util::narrow_to_float(values[5]));
    }
  }
  detail::finalize_cloud(cloud, name, report);
  return cloud;
}

}  // namespace quadrics::io
