// Smoke tests of the `quadrics` executable: every subcommand is run as a user would run it
// (through the shell, in a fresh temporary directory per test), and its exit status, messages
// and output files are checked. The library tests cover the algorithms; these cover the
// options, the file formats on disk and the error contract of README.md:
// `quadrics: error: <file or option>: <problem>` on stderr and exit status 1.
//
// Every test makes the files it needs, so tests are independent (ctest -j). Inputs are small
// (a few thousand points, images of 64x48) to keep the executable fast under AddressSanitizer.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace {

namespace fs = std::filesystem;

const fs::path kCli = QUADRICS_CLI;
const fs::path kBunny = fs::path(QUADRICS_DATA_DIR) / "meshes" / "bunny00.off";

// ---- files ----------------------------------------------------------------------------------

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const fs::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

bool contains(std::string_view text, std::string_view part) {
  return text.find(part) != std::string_view::npos;
}

// The number printed right after `key` in `text` (e.g. after "functions   "), or -1.
double number_after(const std::string& text, const std::string& key) {
  const auto pos = text.find(key);
  if (pos == std::string::npos) return -1;
  return std::strtod(text.c_str() + pos + key.size(), nullptr);
}

// A point on the unit sphere for i of n (Fibonacci spiral: even spacing, no randomness).
std::array<double, 3> sphere_point(int i, int n) {
  const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z);
  const double t = std::numbers::pi * (3 - std::sqrt(5.0)) * i;
  return {r * std::cos(t), r * std::sin(t), z};
}

// n points on the unit sphere as XYZ text, with their exact (outward) normals or without.
std::string sphere_xyz(int n, bool normals, double radius = 1) {
  std::string text = "# unit sphere\n";
  char line[160];
  for (int i = 0; i < n; ++i) {
    const auto p = sphere_point(i, n);
    if (normals)
      std::snprintf(line, sizeof line, "%.9g %.9g %.9g %.9g %.9g %.9g\n", p[0] * radius,
                    p[1] * radius, p[2] * radius, p[0], p[1], p[2]);
    else
      std::snprintf(line, sizeof line, "%.9g %.9g %.9g\n", p[0] * radius, p[1] * radius,
                    p[2] * radius);
    text += line;
  }
  return text;
}

// Torus of radii 1 and 0.4 about z: a regular grid of 1800 points with exact outward normals.
// No single quadric fits it, so its model mixes general and bivariate cells (about 120 at
// --error 0.003).
constexpr double kTorusR = 1, kTorusr = 0.4;
std::string torus_xyz() {
  std::string text = "# torus R 1, r 0.4\n";
  char line[160];
  const int nu = 60, nv = 30;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * std::numbers::pi * (i + 0.5 * (j % 2)) / nu;
      const double v = 2 * std::numbers::pi * j / nv;
      const double n[3] = {std::cos(u) * std::cos(v), std::sin(u) * std::cos(v), std::sin(v)};
      const double ring = kTorusR + kTorusr * std::cos(v);
      std::snprintf(line, sizeof line, "%.9g %.9g %.9g %.9g %.9g %.9g\n", ring * std::cos(u),
                    ring * std::sin(u), kTorusr * std::sin(v), n[0], n[1], n[2]);
      text += line;
    }
  return text;
}
double torus_distance(double x, double y, double z) {
  return std::abs(std::hypot(std::hypot(x, y) - kTorusR, z) - kTorusr);
}

// A binary PLY header announcing `announced` oriented vertices, followed by only `present`.
std::string truncated_ply(int announced, int present) {
  std::string bytes = "ply\nformat binary_little_endian 1.0\nelement vertex " +
                      std::to_string(announced) +
                      "\nproperty float x\nproperty float y\nproperty float z\n"
                      "property float nx\nproperty float ny\nproperty float nz\nend_header\n";
  for (int i = 0; i < present; ++i) {
    const auto p = sphere_point(i, present);
    const float v[6] = {float(p[0]), float(p[1]), float(p[2]),
                        float(p[0]), float(p[1]), float(p[2])};
    bytes.append(reinterpret_cast<const char*>(v), sizeof v);
  }
  return bytes;
}

// A unit square at height z, two triangles.
std::string square_off(double z) {
  char text[200];
  std::snprintf(text, sizeof text, "OFF\n4 2 0\n0 0 %g\n1 0 %g\n1 1 %g\n0 1 %g\n3 0 1 2\n3 0 2 3\n",
                z, z, z, z);
  return text;
}

// ---- PLY, PNG and EXR headers as written by the tool ----------------------------------------

struct Ply {
  std::string format;
  std::map<std::string, std::size_t> elements;  // name -> count
  std::vector<std::string> vertex_properties;   // "float x", ...
  std::string body;
};

Ply parse_ply(const std::string& bytes) {
  const std::string end = "end_header\n";
  const auto header_end = bytes.find(end);
  if (bytes.rfind("ply\n", 0) != 0 || header_end == std::string::npos)
    throw std::runtime_error("not a PLY file");
  Ply ply;
  std::istringstream header(bytes.substr(0, header_end));
  std::string line, element;
  while (std::getline(header, line)) {
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "format") {
      words >> ply.format;
    } else if (word == "element") {
      std::size_t count = 0;
      words >> element >> count;
      ply.elements[element] = count;
    } else if (word == "property" && element == "vertex") {
      std::string type, name;
      words >> type >> name;
      ply.vertex_properties.push_back(type + " " + name);
    }
  }
  ply.body = bytes.substr(header_end + end.size());
  return ply;
}

// Vertex records of a binary little-endian PLY whose vertex properties are all floats.
std::vector<std::vector<float>> ply_float_vertices(const Ply& ply) {
  const std::size_t n = ply.elements.at("vertex"), width = ply.vertex_properties.size();
  if (ply.body.size() < n * width * sizeof(float)) throw std::runtime_error("PLY body too short");
  std::vector<std::vector<float>> rows(n, std::vector<float>(width));
  for (std::size_t i = 0; i < n; ++i)
    std::memcpy(rows[i].data(), ply.body.data() + i * width * sizeof(float), width * sizeof(float));
  return rows;
}

std::uint32_t big_endian_u32(const std::string& bytes, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(bytes.at(at + i));
  return v;
}

// Width and height from a PNG's IHDR chunk (the first chunk, right after the signature).
std::array<std::uint32_t, 2> png_size(const std::string& bytes) {
  if (bytes.size() < 24 || bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0 ||
      bytes.compare(12, 4, "IHDR") != 0)
    throw std::runtime_error("not a PNG file");
  return {big_endian_u32(bytes, 16), big_endian_u32(bytes, 20)};
}

// Width and height from an OpenEXR header's dataWindow (box2i: xmin ymin xmax ymax, LE int32).
std::array<std::int32_t, 2> exr_size(const std::string& bytes) {
  if (bytes.size() < 8 || bytes.compare(0, 4, "\x76\x2f\x31\x01") != 0)
    throw std::runtime_error("not an OpenEXR file");
  const std::string key("dataWindow\0box2i\0", 17);
  const auto pos = bytes.find(key);
  if (pos == std::string::npos || pos + key.size() + 4 + 16 > bytes.size())
    throw std::runtime_error("EXR without dataWindow");
  std::int32_t box[4];
  std::memcpy(box, bytes.data() + pos + key.size() + 4, sizeof box);
  return {box[2] - box[0] + 1, box[3] - box[1] + 1};
}

// The header's channel list holds each name followed by NUL.
bool exr_has_channel(const std::string& bytes, const std::string& name) {
  const auto header_end = std::min<std::size_t>(bytes.size(), 4096);
  return contains(std::string_view(bytes).substr(0, header_end), std::string(name) + '\0');
}

// "OFF"/"NOFF" header counts of a mesh written by `quadrics mesh`.
struct OffCounts {
  std::size_t vertices = 0, faces = 0;
};
OffCounts off_counts(const std::string& text) {
  std::istringstream in(text);
  std::string magic;
  OffCounts c;
  in >> magic >> c.vertices >> c.faces;
  if (!magic.ends_with("OFF") || !in) throw std::runtime_error("not an OFF file");
  return c;
}

// ---- running the tool -----------------------------------------------------------------------

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct Outcome {
  std::string command;
  int status = -1;  // exit status; 128 + signal if killed
  std::string out, err;
};

std::ostream& operator<<(std::ostream& os, const Outcome& r) {
  return os << "command: " << r.command << "\nexit status: " << r.status << "\nstdout:\n"
            << r.out << "\nstderr:\n"
            << r.err;
}

// Success: exit 0 and no "error" on stderr.
::testing::AssertionResult Succeeded(const Outcome& r) {
  if (r.status == 0 && !contains(r.err, "error")) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << r;
}

// The README's error contract: exit 1, stderr starts with "quadrics: error: " and names
// `what` (the file or the option at fault).
::testing::AssertionResult FailedNaming(const Outcome& r, const std::string& what) {
  if (r.status == 1 && r.err.rfind("quadrics: error: ", 0) == 0 && contains(r.err, what))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "expected exit 1 and 'quadrics: error: ...' naming '" << what << "'\n"
         << r;
}

// The weaker contract every refusal meets today: non-zero exit (not a crash) and `what`
// named on stderr.
::testing::AssertionResult RejectedNaming(const Outcome& r, const std::string& what) {
  if (r.status != 0 && r.status < 128 && contains(r.err, what))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "expected a non-zero exit naming '" << what << "'\n" << r;
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("quadrics_cli_") + info->test_suite_name() + "_" + info->name();
    for (char& c : name)
      if (c == '/') c = '_';
    dir_ = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (HasFailure()) {
      std::cerr << "test files kept in " << dir_ << "\n";
      return;
    }
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // A path in the test's directory.
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, std::string_view bytes) const {
    write_file(dir_ / name, bytes);
    return path(name);
  }
  std::string read(const std::string& name) const { return read_file(dir_ / name); }
  bool exists(const std::string& name) const { return fs::exists(dir_ / name); }

  // Runs `quadrics ARGS...` in the test's directory, stdin empty, capturing stdout and stderr.
  // `shell_setup` runs first in the same shell (e.g. a ulimit the command inherits).
  Outcome run(const std::vector<std::string>& args, const std::string& shell_setup = "") const {
    Outcome r;
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on `" " + std::string`.
    r.command = shell_setup;
    r.command.append(kCli.string());
    std::string cmd = "cd ";
    cmd.append(shell_quote(dir_.string())).append(" && ").append(shell_setup);
    cmd.append(shell_quote(kCli.string()));
    for (const std::string& a : args) {
      r.command.append(1, ' ').append(a);
      cmd.append(1, ' ').append(shell_quote(a));
    }
    const fs::path out = dir_ / ".stdout", err = dir_ / ".stderr";
    cmd.append(" >").append(shell_quote(out.string()));
    cmd.append(" 2>").append(shell_quote(err.string())).append(" </dev/null");
    const int raw = std::system(cmd.c_str());
    if (raw == -1)
      r.status = -1;
    else if (WIFEXITED(raw))
      r.status = WEXITSTATUS(raw);
    else if (WIFSIGNALED(raw))
      r.status = 128 + WTERMSIG(raw);
    r.out = read_file(out);
    r.err = read_file(err);
    fs::remove(out);
    fs::remove(err);
    return r;
  }

  // A step the test builds on: throws (failing the test with the step's output) unless it
  // succeeds.
  Outcome must(const std::vector<std::string>& args) const {
    Outcome r = run(args);
    if (!Succeeded(r)) {
      std::ostringstream s;
      s << "setup step failed\n" << r;
      throw std::runtime_error(s.str());
    }
    return r;
  }

  // The ground-truth bunny mesh (scenes/fetch-data.sh extracts it).
  static std::string bunny() {
    if (!fs::exists(kBunny))
      throw std::runtime_error(kBunny.string() + " is missing: run scenes/fetch-data.sh");
    return kBunny.string();
  }
  // An oriented cloud of `n` points on the bunny (binary PLY).
  std::string bunny_cloud(const std::string& name = "bunny.ply", int n = 3000) const {
    must({"sample", bunny(), "-n", std::to_string(n), "--seed", "1", "-o", path(name)});
    return path(name);
  }
  // The torus model: ~120 cells of both kinds, one run (no sampling step).
  std::string torus_model(const std::string& name = "torus.qsm") const {
    const std::string cloud = write("torus.xyz", torus_xyz());
    must({"reconstruct", cloud, "-o", path(name), "--error", "0.003", "--no-progress"});
    return path(name);
  }
  // The unit sphere with exact normals: one general quadric fits it exactly.
  std::string sphere_model(const std::string& name = "sphere.qsm") const {
    const std::string cloud = write("sphere.xyz", sphere_xyz(2000, true));
    must({"reconstruct", cloud, "-o", path(name), "--no-progress"});
    return path(name);
  }
  // A valid mesh that renders in no time.
  std::string square_mesh(const std::string& name = "square.off") const {
    return write(name, square_off(0));
  }

  fs::path dir_;
};

// One suite per subcommand (ctest: cli.Sample.*, cli.Render.*, ...).
class CommandLine : public Cli {};
class Sample : public Cli {};
class Normals : public Cli {};
class Reconstruct : public Cli {};
class Info : public Cli {};
class Mesh : public Cli {};
class Render : public Cli {};
class Compare : public Cli {};
class Distance : public Cli {};
class View : public Cli {};

// ---- the command line itself ----------------------------------------------------------------

TEST_F(CommandLine, NoSubcommandFailsWithUsageHint) {
  const Outcome r = run({});
  EXPECT_NE(r.status, 0) << r;
  EXPECT_TRUE(contains(r.err, "subcommand is required")) << r;
  EXPECT_TRUE(contains(r.err, "--help")) << r;
}

TEST_F(CommandLine, UnknownSubcommandFails) {
  const Outcome r = run({"frobnicate"});
  EXPECT_NE(r.status, 0) << r;
  EXPECT_LT(r.status, 128) << r;
  EXPECT_FALSE(r.err.empty()) << r;
}

// An unknown subcommand is named (it used to be reported as "A subcommand is required").
TEST_F(CommandLine, UnknownSubcommandIsNamedInTheError) {
  EXPECT_TRUE(FailedNaming(run({"frobnicate"}), "frobnicate"));
}

TEST_F(CommandLine, TopLevelHelpListsEverySubcommand) {
  const Outcome r = run({"--help"});
  ASSERT_EQ(r.status, 0) << r;
  for (const char* sub : {"sample", "normals", "reconstruct", "info", "mesh", "render", "compare",
                          "view", "distance"})
    EXPECT_TRUE(contains(r.out, std::string("  ") + sub + " ")) << sub << "\n" << r;
}

// Negative counts are refused by name before any work (they used to wrap around to huge
// unsigned values: "vector::reserve", "std::bad_alloc").
TEST_F(CommandLine, NegativeCountsAndThreadsFailNamingTheOption) {
  const std::string mesh = square_mesh();
  const Outcome n = run({"sample", mesh, "-n", "-5", "-o", path("s.ply")});
  EXPECT_TRUE(FailedNaming(n, "--count: expected a count > 0, got -5")) << n;
  const std::string cloud = write("c.xyz", "0 0 0\n1 0 0\n0 1 0\n");
  for (const char* sub : {"normals", "reconstruct"}) {
    const Outcome t = run({sub, cloud, "-o", path(std::string(sub) + ".out"), "--threads", "-1"});
    EXPECT_TRUE(FailedNaming(t, "--threads: expected 0 (all cores) or a positive count, got -1"))
        << sub << " " << t;
  }
}

// `quadrics --version` prints the project's version (CMake's project(VERSION)) and exits 0; the
// top-level help starts with it.
TEST_F(CommandLine, VersionIsPrintedAndInTheHelp) {
  const Outcome v = run({"--version"});
  ASSERT_EQ(v.status, 0) << v;
  // "quadrics MAJOR.MINOR.PATCH\n" (no std::regex: GCC 12 warns inside it under the sanitizers).
  auto is_version = [](const std::string& out) {
    const std::string prefix = "quadrics ";
    if (out.rfind(prefix, 0) != 0 || out.empty() || out.back() != '\n') return false;
    const std::string number = out.substr(prefix.size(), out.size() - prefix.size() - 1);
    int dots = 0;
    bool digit_before = false;
    for (const char ch : number) {
      if (ch == '.') {
        if (!digit_before) return false;
        ++dots, digit_before = false;
      } else if (ch >= '0' && ch <= '9') {
        digit_before = true;
      } else {
        return false;
      }
    }
    return dots == 2 && digit_before;
  };
  EXPECT_TRUE(is_version(v.out)) << v;
  const Outcome help = run({"--help"});
  ASSERT_EQ(help.status, 0) << help;
  EXPECT_EQ(help.out.rfind(v.out.substr(0, v.out.size() - 1) + ":", 0), 0u) << help;
}

// A run of `n` or more digits in `text` (CLI11's own range checks printed DBL_MAX, 309 digits).
bool has_digit_run(const std::string& text, std::size_t n) {
  std::size_t run = 0;
  for (const char ch : text) {
    run = (ch >= '0' && ch <= '9') ? run + 1 : 0;
    if (run >= n) return true;
  }
  return false;
}

// Every floating-point option refuses NaN and infinities by name, through one validator. Several
// used to accept NaN (CLI11's ranges compare false both ways): `render --error nan`, `--fov nan`,
// `--eye nan,0,0` (then reported as "eye and look_at coincide"), `compare --max-holes nan`...
TEST_F(CommandLine, EveryFloatOptionRefusesNanAndInfinity) {
  const std::string mesh = square_mesh();
  const std::string cloud = write("c.xyz", sphere_xyz(50, true));
  const std::string model = write("not_read.qsm", "");
  const std::vector<std::vector<std::string>> cases = {
      {"sample", mesh, "-n", "10", "-o", "s.ply", "--noise", "@"},
      {"normals", cloud, "-o", "n.ply", "--orient-toward", "0,@,0"},
      {"reconstruct", cloud, "-o", "m.qsm", "--error", "@"},
      {"reconstruct", cloud, "-o", "m.qsm", "--alpha", "@"},
      {"info", model, "--levels", "0.1,@"},
      {"info", model, "--blend-margin", "@"},
      {"mesh", model, "-o", "m.off", "--error", "@"},
      {"mesh", model, "-o", "m.off", "--blend-margin", "@"},
      {"mesh", model, "-o", "m.off", "--crease-angle", "@"},
      {"render", mesh, "-o", "r.png", "--error", "@"},
      {"render", mesh, "-o", "r.png", "--fov", "@"},
      {"render", mesh, "-o", "r.png", "--eye", "@,0,0"},
      {"render", mesh, "-o", "r.png", "--look-at", "0,0,@"},
      {"render", mesh, "-o", "r.png", "--up", "@,1,0"},
      {"render", mesh, "-o", "r.png", "--ao-distance", "@"},
      {"render", mesh, "-o", "r.png", "--blend-margin", "@"},
      {"compare", mesh, mesh, "--max-holes", "@"},
      {"compare", mesh, mesh, "--min-psnr", "@"},
  };
  for (const char* bad : {"nan", "inf", "-inf", "1e999"})
    for (std::vector<std::string> args : cases) {
      std::string option;
      for (std::string& a : args) {
        if (a.rfind("--", 0) == 0) option = a;
        if (const auto at = a.find('@'); at != std::string::npos) a.replace(at, 1, bad);
      }
      const Outcome r = run(args);
      EXPECT_TRUE(FailedNaming(r, option + ": expected ")) << bad << "\n" << r;
      EXPECT_TRUE(contains(r.err, std::string(", got ") + bad)) << r;
    }
}

// Ranges are stated plainly: no 309-digit DBL_MAX in refusals or help (CLI11's PositiveNumber
// and NonNegativeNumber printed it).
TEST_F(CommandLine, RangesArePrintedWithoutDblMaxDigits) {
  const std::string mesh = square_mesh();
  const Outcome samples = run({"distance", mesh, mesh, "--samples", "0"});
  EXPECT_TRUE(FailedNaming(samples, "--samples: expected a count > 0, got 0")) << samples;
  const Outcome alpha = run({"reconstruct", mesh, "-o", "m.qsm", "--alpha", "0"});
  EXPECT_TRUE(FailedNaming(alpha, "--alpha: expected a finite number > 0, got 0")) << alpha;
  const Outcome holes = run({"compare", mesh, mesh, "--max-holes", "-1"});
  EXPECT_TRUE(FailedNaming(holes, "--max-holes: expected a finite number >= 0, got -1")) << holes;
  for (const char* sub : {"sample", "normals", "reconstruct", "info", "mesh", "render", "compare",
                          "view", "distance"}) {
    const Outcome help = run({sub, "--help"});
    EXPECT_FALSE(has_digit_run(help.out, 20)) << help;
  }
  EXPECT_FALSE(has_digit_run(samples.err + alpha.err + holes.err, 20));
}

// `SUB --help` exits 0 and documents every option (README: "Every subcommand documents every
// option in quadrics SUBCOMMAND --help").
struct HelpCase {
  std::string sub;
  std::vector<std::string> options;
};

// gtest prints parameters in failure messages; the name beats a dump of the struct's bytes.
void PrintTo(const HelpCase& c, std::ostream* os) { *os << c.sub; }

class Help : public Cli, public ::testing::WithParamInterface<HelpCase> {};

TEST_P(Help, ExitsZeroAndListsEveryOption) {
  const Outcome r = run({GetParam().sub, "--help"});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_TRUE(contains(r.out, "Usage:")) << r;
  EXPECT_TRUE(contains(r.out, " " + GetParam().sub + " ")) << r;
  for (const std::string& option : GetParam().options)
    EXPECT_TRUE(contains(r.out, option)) << option << "\n" << r;
}

INSTANTIATE_TEST_SUITE_P(
    Subcommands, Help,
    ::testing::Values(
        HelpCase{"sample",
                 {"mesh", "-n,--count", "--noise", "--outliers", "--seed", "-o,--output"}},
        HelpCase{"normals",
                 {"cloud", "-o,--output", "-k,--k", "--orient-toward", "--threads", "--stats"}},
        HelpCase{"reconstruct",
                 {"cloud", "-o,--output", "--error", "--max-depth", "--min-points", "--alpha",
                  "--kernel", "--split", "--threads", "--stats", "--estimate-normals",
                  "--remove-outliers", "--no-progress"}},
        HelpCase{"info", {"model", "--levels", "--blend", "--blend-margin"}},
        HelpCase{"mesh",
                 {"model", "-o,--output", "--resolution", "--error", "--stats", "--no-blend",
                  "--blend-margin", "--crease-angle"}},
        HelpCase{
            "render",
            {"input",    "-o,--output", "--width", "--height",   "--spp",      "--threads",
             "--tracer", "--packet",    "--aov",   "--error",    "--eye",      "--look-at",
             "--up",     "--fov",       "--frame", "--orbit",    "--ao",       "--ao-distance",
             "--seed",   "--ground",    "--stats", "-q,--quiet", "--no-blend", "--blend-margin"}},
        HelpCase{"compare",
                 {"--max-holes", "--max-extras", "--max-disagreement", "--max-normal-angle",
                  "--min-psnr"}},
        HelpCase{"distance", {"mesh", "reference", "--samples", "--seed"}}),
    [](const auto& info) { return info.param.sub; });

// ---- sample ---------------------------------------------------------------------------------

TEST_F(Sample, WritesBinaryPlyWithRequestedPointCount) {
  const Outcome r = run({"sample", bunny(), "-n", "500", "-o", path("s.ply")});
  ASSERT_TRUE(Succeeded(r));
  EXPECT_TRUE(contains(r.out, "500 points")) << r;
  const Ply ply = parse_ply(read("s.ply"));
  EXPECT_EQ(ply.format, "binary_little_endian");
  EXPECT_EQ(ply.elements.at("vertex"), 500u);
  EXPECT_EQ(ply.vertex_properties, (std::vector<std::string>{"float x", "float y", "float z",
                                                             "float nx", "float ny", "float nz"}));
  EXPECT_EQ(ply.body.size(), 500u * 6 * sizeof(float));  // no trailing bytes
  for (const auto& v : ply_float_vertices(ply))
    ASSERT_NEAR(std::hypot(v[3], v[4], v[5]), 1.0, 1e-5);  // exact unit face normals
}

TEST_F(Sample, OutliersAreAddedInTheBoxAndRemovedByReconstruct) {
  const Outcome r = run(
      {"sample", bunny(), "-n", "20000", "--outliers", "0.5", "--seed", "3", "-o", path("o.ply")});
  ASSERT_TRUE(Succeeded(r));
  EXPECT_TRUE(contains(r.out, "30000 points")) << r;
  EXPECT_TRUE(contains(r.out, "10000 outliers")) << r;
  const Ply ply = parse_ply(read("o.ply"));
  EXPECT_EQ(ply.elements.at("vertex"), 30000u);
  const Outcome fit = run({"reconstruct", path("o.ply"), "-o", path("o.qsm"), "--error", "0.005",
                           "--remove-outliers", "--no-progress"});
  ASSERT_TRUE(Succeeded(fit));
  // "removed N outliers of 30000 points": nearly all 10000 (those within half a spacing of the
  // surface with plausible normals stay), and not many more.
  const std::size_t at = fit.err.find("removed ");
  ASSERT_NE(at, std::string::npos) << fit;
  const long removed = std::stol(fit.err.substr(at + 8));
  EXPECT_GT(removed, 9500) << fit;
  EXPECT_LT(removed, 10300) << fit;
  EXPECT_TRUE(contains(fit.err, "of 30000 points")) << fit;
}

TEST_F(Sample, NegativeOutlierFractionFailsNamingTheOption) {
  const Outcome r = run({"sample", bunny(), "-n", "100", "--outliers", "-1", "-o", path("o.ply")});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_TRUE(contains(r.err, "--outliers")) << r;
}

TEST_F(Sample, WritesXyzTextWithSixColumns) {
  ASSERT_TRUE(Succeeded(run({"sample", bunny(), "-n", "200", "-o", path("s.xyz")})));
  std::istringstream in(read("s.xyz"));
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream cols(line);
    std::vector<double> v;
    for (double x; cols >> x;) v.push_back(x);
    ASSERT_EQ(v.size(), 6u) << line;
    ASSERT_NEAR(std::hypot(v[3], v[4], v[5]), 1.0, 1e-5) << line;
    ++lines;
  }
  EXPECT_EQ(lines, 200);
}

// README: sample i depends only on (seed, i).
TEST_F(Sample, IsByteIdenticalForOneSeedAndDiffersForAnother) {
  for (const char* name : {"a.ply", "b.ply"})
    ASSERT_TRUE(Succeeded(run({"sample", bunny(), "-n", "300", "--seed", "7", "-o", path(name)})));
  ASSERT_TRUE(Succeeded(run({"sample", bunny(), "-n", "300", "--seed", "8", "-o", path("c.ply")})));
  EXPECT_EQ(read("a.ply"), read("b.ply"));
  EXPECT_NE(read("a.ply"), read("c.ply"));
}

TEST_F(Sample, MissingMeshFailsNamingTheFile) {
  EXPECT_TRUE(FailedNaming(run({"sample", path("nothere.off"), "-n", "10", "-o", path("s.ply")}),
                           "nothere.off"));
  EXPECT_FALSE(exists("s.ply"));
}

TEST_F(Sample, TruncatedOffFailsNamingTheFile) {
  const std::string mesh = write("cut.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");
  const Outcome r = run({"sample", mesh, "-n", "10", "-o", path("s.ply")});
  EXPECT_TRUE(FailedNaming(r, "cut.off: truncated"));
}

TEST_F(Sample, MeshWithoutAreaFailsNamingTheFile) {
  const std::string mesh = write("line.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n");
  EXPECT_TRUE(FailedNaming(run({"sample", mesh, "-n", "10", "-o", path("s.ply")}), "line.off"));
}

TEST_F(Sample, ZeroCountFailsNamingTheOption) {
  EXPECT_TRUE(FailedNaming(run({"sample", bunny(), "-n", "0", "-o", path("s.ply")}), "--count"));
}

// A finite noise too large for floats is refused (it wrote a cloud of infinities with exit 0).
TEST_F(Sample, NoiseBeyondFloatRangeFailsAndWritesNothing) {
  const Outcome r = run({"sample", bunny(), "-n", "100", "--noise", "1e300", "-o", path("s.ply")});
  EXPECT_TRUE(FailedNaming(r, "beyond float range: the noisy points must stay finite")) << r;
  EXPECT_TRUE(contains(r.err, "bunny00.off: sample: the noise (sigma ")) << r;
  EXPECT_FALSE(exists("s.ply"));
}

// A coordinate too large for a float is not called "non-finite".
TEST_F(Sample, CoordinateBeyondFloatRangeIsCalledThat) {
  const std::string big = write("big.off", "OFF\n3 1 0\n0 0 0\n1e39 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_TRUE(FailedNaming(run({"sample", big, "-n", "10", "-o", path("s.ply")}),
                           "big.off: line 4: vertex 1: coordinate 1e+39 is beyond float range"));
}

TEST_F(Sample, UnknownOutputFormatFailsNamingTheFile) {
  EXPECT_TRUE(FailedNaming(run({"sample", bunny(), "-n", "10", "-o", path("s.abc")}), "s.abc"));
}

// ---- normals --------------------------------------------------------------------------------

// Normals estimated on a sphere without normals: unit length, radial, and turned outward by
// the MST orientation (seeded at the highest point, normal up).
TEST_F(Normals, AddsOutwardUnitNormalsToAPointOnlyCloud) {
  const std::string cloud = write("sphere.xyz", sphere_xyz(1000, false));
  const Outcome r = run({"normals", cloud, "-o", path("n.ply"), "--stats"});
  ASSERT_TRUE(Succeeded(r));
  EXPECT_TRUE(contains(r.out, "normals: 1000 points, k 16, 1 component")) << r;
  EXPECT_TRUE(contains(r.out, "normals stats:")) << r;
  const Ply ply = parse_ply(read("n.ply"));
  ASSERT_EQ(ply.elements.at("vertex"), 1000u);
  ASSERT_EQ(ply.vertex_properties.size(), 6u);
  EXPECT_EQ(ply.vertex_properties[3], "float nx");
  for (const auto& v : ply_float_vertices(ply)) {
    ASSERT_NEAR(std::hypot(v[3], v[4], v[5]), 1.0, 1e-5);
    const double radial = (v[0] * v[3] + v[1] * v[4] + v[2] * v[5]) / std::hypot(v[0], v[1], v[2]);
    ASSERT_GT(radial, 0.99) << v[0] << " " << v[1] << " " << v[2];
  }
}

TEST_F(Normals, OrientTowardTurnsNormalsToTheSensor) {
  const std::string cloud = write("sphere.xyz", sphere_xyz(1000, false));
  const Outcome r = run({"normals", cloud, "-o", path("n.ply"), "--orient-toward", "0,0,0"});
  ASSERT_TRUE(Succeeded(r));
  EXPECT_TRUE(contains(r.out, "oriented toward the sensor")) << r;
  for (const auto& v : ply_float_vertices(parse_ply(read("n.ply")))) {
    const double radial = (v[0] * v[3] + v[1] * v[4] + v[2] * v[5]) / std::hypot(v[0], v[1], v[2]);
    ASSERT_LT(radial, -0.99);  // the sensor is at the center: every normal points inward
  }
}

// README: deterministic for any thread count.
TEST_F(Normals, AreByteIdenticalForOneAndTwoThreads) {
  const std::string cloud = write("sphere.xyz", sphere_xyz(1000, false));
  ASSERT_TRUE(Succeeded(run({"normals", cloud, "-o", path("t1.ply"), "--threads", "1"})));
  ASSERT_TRUE(Succeeded(run({"normals", cloud, "-o", path("t2.ply"), "--threads", "2"})));
  EXPECT_EQ(read("t1.ply"), read("t2.ply"));
}

TEST_F(Normals, MissingCloudFailsNamingTheFile) {
  EXPECT_TRUE(
      FailedNaming(run({"normals", path("nothere.xyz"), "-o", path("n.ply")}), "nothere.xyz"));
}

TEST_F(Normals, TruncatedPlyFailsNamingTheFile) {
  const std::string cloud = write("cut.ply", truncated_ply(100, 50));
  const Outcome r = run({"normals", cloud, "-o", path("n.ply")});
  EXPECT_TRUE(FailedNaming(r, "cut.ply: truncated binary body: vertex 50 of 100"));
  EXPECT_FALSE(exists("n.ply"));
}

TEST_F(Normals, IdenticalPointsFailNamingTheFile) {
  const std::string cloud = write("same.xyz", "1 2 3\n1 2 3\n1 2 3\n1 2 3\n");
  EXPECT_TRUE(FailedNaming(run({"normals", cloud, "-o", path("n.ply")}), "same.xyz"));
}

TEST_F(Normals, UnknownOutputFormatFailsNamingTheFile) {
  const std::string cloud = write("sphere.xyz", sphere_xyz(100, false));
  EXPECT_TRUE(FailedNaming(run({"normals", cloud, "-o", path("n.abc")}), "n.abc"));
}

// ---- reconstruct ----------------------------------------------------------------------------

TEST_F(Reconstruct, StatsPrintFunctionCountsThatInfoReadsBack) {
  const std::string cloud = bunny_cloud();
  const Outcome r = run({"reconstruct", cloud, "-o", path("m.qsm"), "--error", "0.01", "--stats",
                         "--no-progress", "--threads", "2"});
  ASSERT_TRUE(Succeeded(r));
  EXPECT_TRUE(contains(r.out, "reconstruct: 3000 points -> ")) << r;
  EXPECT_TRUE(contains(r.out, "| error | general | bivariate | edge | corner | total functions |"))
      << r;
  EXPECT_TRUE(contains(r.out, "points 3000, depth reached")) << r;
  const double total = number_after(r.out, "3000 points -> ");
  const double general = number_after(r.out, "functions (");
  const double bivariate = number_after(r.out, "general, ");
  const double edge = number_after(r.out, "bivariate, ");
  const double corner = number_after(r.out, "edge, ");
  ASSERT_GT(total, 1) << r;
  EXPECT_EQ(general + bivariate + edge + corner, total) << r;
  // The stats table row repeats the same counts.
  char row[128];
  std::snprintf(row, sizeof row, "| 0.01 | %.0f | %.0f | %.0f | %.0f | %.0f |", general, bivariate,
                edge, corner, total);
  EXPECT_TRUE(contains(r.out, row)) << row << "\n" << r;

  EXPECT_EQ(read("m.qsm").substr(0, 4), std::string("QSM\0", 4));
  const Outcome info = run({"info", path("m.qsm")});
  ASSERT_TRUE(Succeeded(info));
  char functions[128];
  std::snprintf(functions, sizeof functions,
                "functions   %.0f (%.0f general, %.0f bivariate, %.0f edge, %.0f corner)", total,
                general, bivariate, edge, corner);
  EXPECT_TRUE(contains(info.out, functions)) << functions << "\n" << info;
  EXPECT_TRUE(contains(info.out, "points      3000")) << info;
  EXPECT_TRUE(contains(info.out, "--error 0.01 --max-depth 30")) << info;
}

// README: bit-identical output for any thread count.
// A cube's creases: corner functions by default, none with --no-sharp or --sharp-angle 0; the
// angle is validated; info counts what reconstruct reported, and render --aov kind shows them.
TEST_F(Reconstruct, SharpFeaturesOnACube) {
  const std::string cube = write("cube.off",
                                 "OFF\n8 12 0\n-1 -1 -1\n1 -1 -1\n1 1 -1\n-1 1 -1\n-1 -1 1\n1 -1 "
                                 "1\n1 1 1\n-1 1 1\n3 0 2 1\n3 0 3 2\n3 4 5 6\n3 4 6 7\n3 0 1 "
                                 "5\n3 0 5 4\n3 2 3 7\n3 2 7 6\n3 1 2 6\n3 1 6 5\n3 0 4 7\n3 0 "
                                 "7 3\n");
  ASSERT_TRUE(Succeeded(run({"sample", cube, "-n", "20000", "-o", path("cube.ply")})));
  const Outcome on = run({"reconstruct", path("cube.ply"), "-o", path("on.qsm"), "--no-progress"});
  ASSERT_TRUE(Succeeded(on));
  // One corner function per quarter of the cube (four sheets: two of its corners) or per octant,
  // or a few more (measured 4; 9 at --alpha 0.75): no smooth fits at all.
  EXPECT_TRUE(contains(on.out, "(0 general, 0 bivariate, 0 edge, ")) << on;
  const double functions = number_after(on.out, "20000 points -> ");
  EXPECT_GE(functions, 4) << on;
  EXPECT_LE(functions, 16) << on;
  const Outcome info = run({"info", path("on.qsm")});
  char line[128];
  std::snprintf(line, sizeof line, "functions   %.0f (0 general, 0 bivariate, 0 edge, %.0f corner)",
                functions, functions);
  EXPECT_TRUE(contains(info.out, line)) << line << "\n" << info;
  for (const char* off : {"--no-sharp", "--sharp-angle=0"}) {
    const Outcome r =
        run({"reconstruct", path("cube.ply"), "-o", path("off.qsm"), off, "--no-progress"});
    ASSERT_TRUE(Succeeded(r));
    EXPECT_TRUE(contains(r.out, " 0 edge, 0 corner)")) << r;
    EXPECT_GT(number_after(r.out, "20000 points -> "), 100) << r;
  }
  for (const char* bad : {"90", "-1", "nan"})
    EXPECT_TRUE(FailedNaming(
        run({"reconstruct", path("cube.ply"), "-o", path("x.qsm"), "--sharp-angle", bad}),
        "--sharp-angle"))
        << bad;
}

// --noise: the floor's level replaces the estimate (--stats prints it); 0 turns it off; a
// negative or non-finite value is refused.
TEST_F(Reconstruct, NoiseOption) {
  const std::string cloud = bunny_cloud();
  const Outcome given = run(
      {"reconstruct", cloud, "-o", path("n.qsm"), "--noise", "0.002", "--stats", "--no-progress"});
  ASSERT_TRUE(Succeeded(given));
  EXPECT_TRUE(contains(given.out, "given noise 0.002 of the diagonal")) << given;
  const Outcome off =
      run({"reconstruct", cloud, "-o", path("n.qsm"), "--noise", "0", "--stats", "--no-progress"});
  ASSERT_TRUE(Succeeded(off));
  EXPECT_TRUE(contains(off.out, "leaves stopped at the noise floor 0,")) << off;
  for (const char* bad : {"-0.1", "nan", "inf"})
    EXPECT_TRUE(
        FailedNaming(run({"reconstruct", cloud, "-o", path("x.qsm"), "--noise", bad}), "--noise"))
        << bad;
}

// The flat kernel is the default where the noise is above --error, unless the normals were
// estimated or a kernel is given; `info` shows the one the model used.
TEST_F(Reconstruct, KernelDefaultFollowsTheNoiseAndTheNormals) {
  const std::string cloud = bunny_cloud();
  const auto kernel_of = [&](std::vector<std::string> extra) {
    std::vector<std::string> args{"reconstruct", cloud,   "-o",           path("k.qsm"),
                                  "--noise",     "0.002", "--error",      "0.001",
                                  "--max-depth", "6",     "--no-progress"};
    args.insert(args.end(), extra.begin(), extra.end());
    EXPECT_TRUE(Succeeded(run(args)));
    const Outcome info = run({"info", path("k.qsm")});
    const std::size_t at = info.out.find("--kernel ");
    return at == std::string::npos ? std::string("?")
                                   : info.out.substr(at + 9, info.out.find(' ', at + 9) - at - 9);
  };
  EXPECT_EQ(kernel_of({}), "epanechnikov");
  EXPECT_EQ(kernel_of({"--estimate-normals"}), "bspline");
  EXPECT_EQ(kernel_of({"--kernel", "gaussian"}), "gaussian");
  EXPECT_EQ(kernel_of({"--estimate-normals", "--kernel", "epanechnikov"}), "epanechnikov");
}

TEST_F(Reconstruct, IsByteIdenticalForOneAndTwoThreads) {
  const std::string cloud = bunny_cloud();
  for (const char* threads : {"1", "2"})
    ASSERT_TRUE(
        Succeeded(run({"reconstruct", cloud, "-o", path(std::string("t") + threads + ".qsm"),
                       "--error", "0.005", "--threads", threads, "--no-progress"})));
  const std::string one = read("t1.qsm"), two = read("t2.qsm");
  EXPECT_GT(one.size(), 120u);
  EXPECT_TRUE(one == two) << "t1.qsm and t2.qsm differ (" << one.size() << " vs " << two.size()
                          << " bytes)";
}

// A cloud without normals gets them estimated (as by `quadrics normals`) before the fit.
TEST_F(Reconstruct, EstimatesMissingNormals) {
  const std::string cloud = write("sphere.xyz", sphere_xyz(1000, false));
  const Outcome r = run({"reconstruct", cloud, "-o", path("m.qsm"), "--no-progress"});
  ASSERT_TRUE(Succeeded(r));
  EXPECT_TRUE(contains(r.err, "estimated normals")) << r;
  EXPECT_EQ(read("m.qsm").substr(0, 4), std::string("QSM\0", 4));
}

TEST_F(Reconstruct, MissingCloudFailsNamingTheFile) {
  EXPECT_TRUE(
      FailedNaming(run({"reconstruct", path("nothere.ply"), "-o", path("m.qsm")}), "nothere.ply"));
}

TEST_F(Reconstruct, TruncatedPlyFailsNamingTheFile) {
  const std::string cloud = write("cut.ply", truncated_ply(1000, 999));
  const Outcome r = run({"reconstruct", cloud, "-o", path("m.qsm"), "--no-progress"});
  EXPECT_TRUE(FailedNaming(r, "cut.ply: truncated binary body: vertex 999 of 1000"));
  EXPECT_FALSE(exists("m.qsm"));
}

// Issue 15, item 3: --min-points 1e9 on 50k points ran for minutes.
TEST_F(Reconstruct, MinPointsBeyondTheCloudFailsNamingTheOption) {
  const Outcome r = run({"reconstruct", bunny_cloud(), "-o", path("m.qsm"), "--min-points",
                         "1000000000", "--no-progress"});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_TRUE(contains(r.err, "--min-points: 1000000000 is more than the cloud's")) << r;
}

TEST_F(Reconstruct, NonFiniteErrorFailsNamingTheOption) {
  const std::string cloud = write("sphere.xyz", sphere_xyz(100, true));
  EXPECT_TRUE(
      FailedNaming(run({"reconstruct", cloud, "-o", path("m.qsm"), "--error", "nan"}), "--error"));
}

TEST_F(Reconstruct, UnwritableOutputFailsNamingTheFile) {
  const std::string cloud = write("sphere.xyz", sphere_xyz(100, true));
  EXPECT_TRUE(FailedNaming(
      run({"reconstruct", cloud, "-o", path("no/such/dir/m.qsm"), "--no-progress"}), "m.qsm"));
}

// ---- info -----------------------------------------------------------------------------------

TEST_F(Info, PrintsHeaderAndOneRowPerRequestedLevel) {
  const std::string model = torus_model();
  const Outcome r = run({"info", model, "--levels", "0.3,0.02"});
  ASSERT_TRUE(Succeeded(r));
  EXPECT_TRUE(
      contains(r.out, ".qsm format version 2, " + std::to_string(fs::file_size(model)) + " bytes"))
      << r;
  EXPECT_TRUE(contains(r.out, "| error | general | bivariate | edge | corner | total functions |"))
      << r;
  EXPECT_TRUE(contains(r.out, "| 0.3 | 1 | 0 | 0 | 0 | 1 |")) << r;  // the root: one general
  EXPECT_TRUE(contains(r.out, "| 0.02 | ")) << r;
  EXPECT_FALSE(contains(r.out, "| 0.1 |")) << r;  // only the levels asked for
}

// One quadric recovers a sphere (README), so the unit sphere's model is one general function.
TEST_F(Info, SphereModelHasOneGeneralFunction) {
  const Outcome r = run({"info", sphere_model()});
  ASSERT_TRUE(Succeeded(r));
  EXPECT_TRUE(contains(r.out, "points      2000")) << r;
  EXPECT_TRUE(contains(r.out, "functions   1 (1 general, 0 bivariate, 0 edge, 0 corner)")) << r;
}

// A cut with no zero inside any cell (the bunny at --max-depth 0: one quadric, positive over the
// root box) is reported by info, mesh and render; they printed "1 functions" and wrote an empty
// mesh and a blank image without a word.
TEST_F(Info, ModelWithoutSurfaceInItsBoxIsReported) {
  const std::string cloud = bunny_cloud();
  must({"reconstruct", cloud, "-o", path("d0.qsm"), "--max-depth", "0", "--no-progress"});
  const std::string warning = path("d0.qsm") + ": the model has no surface inside its box";
  const Outcome info = run({"info", path("d0.qsm")});
  EXPECT_EQ(info.status, 0) << info;
  EXPECT_TRUE(contains(info.err, "quadrics: warning: " + warning)) << info;
  const Outcome mesh = run({"mesh", path("d0.qsm"), "-o", path("d0.off"), "--resolution", "16"});
  EXPECT_TRUE(contains(mesh.err, warning)) << mesh;
  EXPECT_TRUE(contains(mesh.out, "0 triangles")) << mesh;
  const Outcome render = run(
      {"render", path("d0.qsm"), "-o", path("d0.png"), "--width", "16", "--height", "12", "-q"});
  EXPECT_TRUE(contains(render.err, warning)) << render;
  // A model with a surface gets no warning.
  const Outcome sphere = run({"info", sphere_model()});
  EXPECT_TRUE(Succeeded(sphere)) << sphere;
  EXPECT_FALSE(contains(sphere.err, "warning")) << sphere;
}

// --blend: the model's blend regions, counted once in each table, and its neighbours'
// disagreement at their faces; a margin outside (0, 0.5) is refused by name.
TEST_F(Info, BlendDescribesRegionsAndFaceDisagreement) {
  const std::string model = torus_model();
  const Outcome r = run({"info", model, "--blend", "--blend-margin", "0.25"});
  ASSERT_TRUE(Succeeded(r)) << r;
  // The text after `title` to the end of its line (empty when absent). No std::regex: GCC 12
  // warns inside it under the sanitizer build's -Werror.
  auto line_after = [&](const std::string& title) {
    const std::size_t at = r.out.find(title);
    if (at == std::string::npos) return std::string();
    const std::size_t from = at + title.size();
    return r.out.substr(from, r.out.find('\n', from) - from);
  };
  std::istringstream head(line_after("margin 0.25: "));
  long regions = -1;
  std::string words;
  head >> regions >> words;
  ASSERT_EQ(words, "searched") << r;
  EXPECT_GT(regions, 0) << r;
  auto total = [&](const std::string& title) {  // the sum of a line's "n: count" pairs
    std::istringstream in(line_after(title + ":"));
    long sum = 0;
    for (std::string word; in >> word && word.front() != '(';)  // up to "(mean ...)"
      if (word.back() != ':') sum += std::stol(word);
    return sum;
  };
  EXPECT_EQ(total("regions by counting cells"), regions) << r;
  EXPECT_EQ(total("regions by degree of g along a ray"), regions) << r;
  EXPECT_TRUE(contains(r.out, "largest angle between their gradients (deg):")) << r;
  EXPECT_TRUE(
      FailedNaming(run({"info", model, "--blend", "--blend-margin", "0.5"}), "--blend-margin"));
}

TEST_F(Info, GarbageFileFailsNamingTheFile) {
  const std::string model = write("garbage.qsm", "this is not a model\n");
  EXPECT_TRUE(FailedNaming(run({"info", model}), "garbage.qsm: not a .qsm model"));
}

// Half a model is "truncated"; one flipped bit in a node record fails the CRC ("corrupt").
TEST_F(Info, TruncatedOrBitFlippedModelFailsNamingTheFile) {
  const std::string full = read_file(sphere_model());
  write("cut.qsm", std::string_view(full).substr(0, full.size() / 2));
  EXPECT_TRUE(FailedNaming(run({"info", path("cut.qsm")}), "cut.qsm: truncated"));
  std::string flipped = full;
  flipped[200] = char(flipped[200] ^ 0x40);
  write("flip.qsm", flipped);
  EXPECT_TRUE(FailedNaming(run({"info", path("flip.qsm")}), "flip.qsm: corrupt"));
}

TEST_F(Info, NegativeLevelFailsNamingTheOption) {
  EXPECT_TRUE(FailedNaming(run({"info", sphere_model(), "--levels", "0.1,-0.5"}), "--levels"));
}

// ---- mesh -----------------------------------------------------------------------------------

// OFF and PLY hold the same polygonization; its vertices lie on the torus to within twice the
// fit's error bound (0.003 of the diagonal, 4.04).
TEST_F(Mesh, WritesOffAndPlyOfTheTorusWithTopologyStats) {
  const std::string model = torus_model();
  const Outcome r = run({"mesh", model, "-o", path("m.off"), "--resolution", "32", "--stats"});
  ASSERT_TRUE(Succeeded(r));
  const OffCounts c = off_counts(read("m.off"));
  EXPECT_GT(c.vertices, 1000u);
  EXPECT_GT(c.faces, 1000u);
  // The summary line counts what the file holds.
  EXPECT_TRUE(contains(
      r.out, std::to_string(c.vertices) + " vertices, " + std::to_string(c.faces) + " triangles"))
      << r;
  EXPECT_TRUE(contains(r.out, "boundary edges ")) << r;
  std::istringstream off(read("m.off"));
  std::string line;
  std::getline(off, line), std::getline(off, line);  // magic, counts
  for (std::size_t i = 0; i < c.vertices && std::getline(off, line); ++i) {
    double x = 0, y = 0, z = 0;
    std::istringstream(line) >> x >> y >> z;
    ASSERT_LT(torus_distance(x, y, z), 2 * 0.003 * 4.04) << "vertex " << i << ": " << line;
  }

  ASSERT_TRUE(Succeeded(run({"mesh", model, "-o", path("m.ply"), "--resolution", "32"})));
  const Ply ply = parse_ply(read("m.ply"));
  EXPECT_EQ(ply.format, "binary_little_endian");
  EXPECT_EQ(ply.elements.at("vertex"), c.vertices);
  EXPECT_EQ(ply.elements.at("face"), c.faces);
}

// The sphere model meshes onto the unit sphere: vertices are exact roots of F.
// Issue 15, item 3: --resolution 65536 was still running after 60 s at 1.6 GB.
TEST_F(Mesh, GridBeyondTheWorkLimitIsRefusedUpFront) {
  const Outcome r = run({"mesh", torus_model(), "-o", path("m.ply"), "--resolution", "65536"});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_TRUE(contains(r.err, "quadrics: error: --resolution: 65536 makes a grid of")) << r;
  EXPECT_TRUE(contains(r.err, "at most")) << r;
  EXPECT_FALSE(std::filesystem::exists(path("m.ply")));
}

TEST_F(Mesh, SphereModelLiesOnTheSphere) {
  ASSERT_TRUE(Succeeded(run({"mesh", sphere_model(), "-o", path("s.off"), "--resolution", "24"})));
  std::istringstream in(read("s.off"));
  std::string magic;
  std::size_t vertices = 0, faces = 0, zero = 0;
  in >> magic >> vertices >> faces >> zero;
  ASSERT_EQ(magic, "NOFF");  // with normals
  ASSERT_GT(faces, 1000u);
  std::size_t capped = 0;
  for (std::size_t i = 0; i < vertices; ++i) {
    double p[3], n[3];
    in >> p[0] >> p[1] >> p[2] >> n[0] >> n[1] >> n[2];
    // The fitted sphere pokes out of the root box (the points' bounding box, [-1, 1]^3) by its
    // fit error at the six poles, where the box's faces cap it.
    if (std::max({std::abs(p[0]), std::abs(p[1]), std::abs(p[2])}) > 0.999) {
      ++capped;
      continue;
    }
    ASSERT_NEAR(std::hypot(p[0], p[1], p[2]), 1.0, 1e-5) << "vertex " << i;
    ASSERT_GT(p[0] * n[0] + p[1] * n[1] + p[2] * n[2], 0.99) << "vertex " << i;  // outward
  }
  EXPECT_LT(capped, vertices / 50);
}

// The blended surface meshes closed; the clipped quadrics (--no-blend) do not meet at faces.
TEST_F(Mesh, BlendedMeshIsWatertightClippedIsNot) {
  const std::string model = torus_model();
  const Outcome blended =
      run({"mesh", model, "-o", path("b.ply"), "--resolution", "48", "--stats"});
  ASSERT_TRUE(Succeeded(blended));
  EXPECT_TRUE(contains(blended.out, "boundary edges 0, non-manifold edges 0")) << blended;
  EXPECT_TRUE(contains(blended.out, ": watertight")) << blended;
  const Outcome clipped =
      run({"mesh", model, "-o", path("c.ply"), "--resolution", "48", "--stats", "--no-blend"});
  ASSERT_TRUE(Succeeded(clipped));
  EXPECT_TRUE(contains(clipped.out, "not watertight")) << clipped;
}

// --blend-margin is a fraction in (0, 0.5): a cell's two ramps on one axis must not overlap.
TEST_F(Mesh, BlendMarginOutOfRangeFailsNamingTheOption) {
  const std::string model = torus_model();
  for (const char* bad : {"0", "0.5", "-1", "nan"})
    EXPECT_TRUE(FailedNaming(run({"mesh", model, "-o", path("m.ply"), "--blend-margin", bad}),
                             "--blend-margin: expected a fraction in (0, 0.5), got"))
        << bad;
  EXPECT_FALSE(exists("m.ply"));
  EXPECT_TRUE(FailedNaming(run({"render", model, "-o", path("r.png"), "--blend-margin", "0.7"}),
                           "--blend-margin: expected a fraction in (0, 0.5), got 0.7"));
  for (const char* bad : {"-1", "90", "nan"})
    EXPECT_TRUE(FailedNaming(run({"mesh", model, "-o", path("m.ply"), "--crease-angle", bad}),
                             "--crease-angle: expected degrees in [0, 90), got"))
        << bad;
  // A narrower band is another surface, still closed.
  const Outcome narrow = run({"mesh", model, "-o", path("n.ply"), "--resolution", "48",
                              "--blend-margin", "0.1", "--stats"});
  ASSERT_TRUE(Succeeded(narrow));
  EXPECT_TRUE(contains(narrow.out, ": watertight")) << narrow;
}

TEST_F(Mesh, GarbageModelFailsNamingTheFile) {
  const std::string model = write("garbage.qsm", std::string(200, 'x'));
  EXPECT_TRUE(FailedNaming(run({"mesh", model, "-o", path("m.off")}), "garbage.qsm"));
  EXPECT_FALSE(exists("m.off"));
}

TEST_F(Mesh, UnknownOutputFormatFailsNamingTheFile) {
  EXPECT_TRUE(FailedNaming(run({"mesh", sphere_model(), "-o", path("m.stl"), "--resolution", "8"}),
                           "m.stl"));
}

// ---- render ---------------------------------------------------------------------------------

TEST_F(Render, WritesPngAndExrOfRequestedSize) {
  const std::string model = torus_model();
  ASSERT_TRUE(Succeeded(run({"render", model, "-o", path("r.png"), "--width", "64", "--height",
                             "48", "--spp", "1", "-q"})));
  const auto png = png_size(read("r.png"));
  EXPECT_EQ(png[0], 64u);
  EXPECT_EQ(png[1], 48u);

  const Outcome r = run({"render", model, "-o", path("r.exr"), "--width", "64", "--height", "48",
                         "--spp", "1", "-q", "--stats"});
  ASSERT_TRUE(Succeeded(r));
  EXPECT_TRUE(contains(r.out, "render: 64x48, 1 spp")) << r;
  EXPECT_TRUE(contains(r.out, "Mrays/s")) << r;
  const std::string exr = read("r.exr");
  const auto size = exr_size(exr);
  EXPECT_EQ(size[0], 64);
  EXPECT_EQ(size[1], 48);
  // README: EXR always carries color, coverage, normals, depth and the cell AOVs.
  for (const char* channel : {"R", "G", "B", "A", "N.x", "N.y", "N.z", "Z", "cell", "kind"})
    EXPECT_TRUE(exr_has_channel(exr, channel)) << channel;
}

// Image size, samples and objects come from the scene file when no option overrides them.
TEST_F(Render, SceneFileWithModelPlaneAndSphere) {
  sphere_model("sphere.qsm");
  const std::string scene = write("scene.json", R"({
    "comment": "a quadric model on a plane beside an analytic sphere",
    "image": {"width": 40, "height": 30, "spp": 1},
    "objects": [
      {"type": "quadrics", "file": "sphere.qsm", "material": {"color": [0.8, 0.2, 0.2]}},
      {"type": "sphere", "center": [2.5, 0, 0], "radius": 1},
      {"type": "plane", "size": 10, "transform": {"translate": [0, -1, 0]}}
    ]
  })");
  ASSERT_TRUE(Succeeded(run({"render", scene, "-o", path("s.png"), "-q"})));
  const auto size = png_size(read("s.png"));
  EXPECT_EQ(size[0], 40u);
  EXPECT_EQ(size[1], 30u);
}

// README: `--orbit N` writes turntable frames OUT_0000.ext ...
TEST_F(Render, OrbitWritesNumberedFrames) {
  ASSERT_TRUE(Succeeded(run({"render", square_mesh(), "-o", path("o.png"), "--orbit", "3",
                             "--width", "16", "--height", "12", "--spp", "1", "-q"})));
  for (const char* frame : {"o_0000.png", "o_0001.png", "o_0002.png"}) {
    ASSERT_TRUE(exists(frame)) << frame;
    EXPECT_EQ(png_size(read(frame))[0], 16u) << frame;
  }
  EXPECT_FALSE(exists("o.png"));
  EXPECT_FALSE(exists("o_0003.png"));
}

// The reference kD-tree tracer and Embree call the same kernel: same coverage, same colors.
TEST_F(Render, KdTreeTracerMatchesEmbreeTracer) {
  const std::string model = torus_model();
  for (const char* tracer : {"embree", "kdtree"})
    ASSERT_TRUE(
        Succeeded(run({"render", model, "-o", path(std::string(tracer) + ".exr"), "--tracer",
                       tracer, "--width", "64", "--height", "48", "--spp", "1", "-q"})));
  const Outcome r = run({"compare", path("kdtree.exr"), path("embree.exr"), "--max-disagreement",
                         "0", "--min-psnr", "60"});
  EXPECT_TRUE(Succeeded(r));
  EXPECT_TRUE(contains(r.out, "holes: 0 ")) << r;
}

// Issue 15, item 1: a sphere of radius 1e-20 or 1e-10 rendered blank or as a few pixels (the
// default camera stood at least 1e-9 away), one of radius 1e20 blank with Embree (its bounds and
// rays beyond the 1.8e18 Embree accepts), all with exit 0. Traced in the render frame, every
// scale gives the image of the unit sphere, with both tracers and a ground.
TEST_F(Render, OneSphereAtAnyScaleGivesOneImage) {
  for (const char* radius : {"1", "1e-20", "1e-10", "1e20", "1e30"}) {
    write(std::string("s") + radius + ".xyz", sphere_xyz(2000, true, std::stod(radius)));
    must({"reconstruct", path(std::string("s") + radius + ".xyz"), "-o",
          path(std::string("s") + radius + ".qsm"), "--no-progress"});
    for (const char* tracer : {"embree", "kdtree"})
      must({"render", path(std::string("s") + radius + ".qsm"), "-o",
            path(std::string(tracer) + radius + ".exr"), "--tracer", tracer, "--ground", "--width",
            "64", "--height", "48", "--spp", "1", "-q"});
  }
  for (const char* radius : {"1", "1e-20", "1e-10", "1e20", "1e30"})
    for (const char* tracer : {"embree", "kdtree"}) {
      const Outcome r = run({"compare", path(std::string(tracer) + radius + ".exr"),
                             path("embree1.exr"), "--max-disagreement", "0", "--min-psnr", "60"});
      EXPECT_TRUE(Succeeded(r)) << r;
      EXPECT_GT(number_after(r.out, "covered: A "), 1000) << r;  // sphere and ground, not blank
    }
}

// The same for a triangle mesh (a cube; Embree dropped its triangles beyond 1.8e18, and the
// camera stood too far from it below 1e-9): one image at 1e-20, 1 and 1e20.
TEST_F(Render, OneMeshAtAnyScaleGivesOneImage) {
  for (const char* size : {"1", "1e-20", "1e20"}) {
    const double a = std::stod(size);
    std::string off = "OFF\n8 12 0\n";
    char line[96];
    for (int i = 0; i < 8; ++i) {
      std::snprintf(line, sizeof line, "%.9g %.9g %.9g\n", a * (i & 1), a * ((i >> 1) & 1),
                    a * ((i >> 2) & 1));
      off += line;
    }
    off +=
        "3 0 2 1\n3 1 2 3\n3 4 5 6\n3 5 7 6\n3 0 1 4\n3 1 5 4\n3 2 6 3\n3 3 6 7\n3 0 4 2\n"
        "3 2 4 6\n3 1 3 5\n3 3 7 5\n";
    must({"render", write(std::string("cube") + size + ".off", off), "-o",
          path(std::string("cube") + size + ".exr"), "--ground", "--width", "64", "--height", "48",
          "--spp", "1", "-q"});
  }
  for (const char* size : {"1e-20", "1e20"}) {
    const Outcome r = run({"compare", path(std::string("cube") + size + ".exr"), path("cube1.exr"),
                           "--max-disagreement", "0", "--min-psnr", "60"});
    EXPECT_TRUE(Succeeded(r)) << r;
    EXPECT_GT(number_after(r.out, "covered: A "), 1000) << r;
  }
}

// README: the continuous (blended) surface by default; `--no-blend` and a scene object's
// "blend": false trace the clipped quadrics, and give the same image.
TEST_F(Render, NoBlendTracesTheClippedQuadricsLikeTheSceneKey) {
  const std::string model = torus_model();
  const std::vector<std::string> size{"--width", "64", "--height", "48", "--spp", "1", "-q"};
  auto render = [&](std::vector<std::string> args) {
    args.insert(args.end(), size.begin(), size.end());
    ASSERT_TRUE(Succeeded(run(args)));
  };
  render({"render", model, "-o", path("blended.png")});
  render({"render", model, "-o", path("clipped.png"), "--no-blend"});
  const std::string scene = write("clipped.json", R"({"objects": [
    {"type": "quadrics", "file": ")" + model + R"(", "blend": false}]})");
  render({"render", scene, "-o", path("scene.png")});
  EXPECT_EQ(read("clipped.png"), read("scene.png"));
  EXPECT_NE(read("clipped.png"), read("blended.png"));
  EXPECT_TRUE(FailedNaming(run({"render", write("bad.json", R"({"objects": [
    {"type": "quadrics", "file": ")" + model + R"(", "blend": 3}]})"),
                                "-o", path("x.png")}),
                           "objects[0].blend"));
}

TEST_F(Render, MissingInputFailsNamingTheFile) {
  EXPECT_TRUE(
      FailedNaming(run({"render", path("nothere.qsm"), "-o", path("r.png"), "-q"}), "nothere.qsm"));
}

TEST_F(Render, GarbageModelFailsNamingTheFile) {
  const std::string model = write("garbage.qsm", "QSM");
  EXPECT_TRUE(FailedNaming(run({"render", model, "-o", path("r.png"), "-q"}), "garbage.qsm"));
  EXPECT_FALSE(exists("r.png"));
}

TEST_F(Render, SceneWithUnknownKeyFailsNamingFileAndJsonPath) {
  const std::string scene =
      write("bad.json", R"({"objects": [{"type": "sphere", "radius": 1, "bogus": 2}]})");
  EXPECT_TRUE(FailedNaming(run({"render", scene, "-o", path("r.png"), "-q"}),
                           "bad.json: objects[0].bogus: unknown key"));
}

TEST_F(Render, SceneWithSyntaxErrorFailsNamingTheFile) {
  const std::string scene = write("broken.json", "{\"objects\": [ {\"type\": ");
  EXPECT_TRUE(
      FailedNaming(run({"render", scene, "-o", path("r.png"), "-q"}), "broken.json: invalid JSON"));
}

TEST_F(Render, SceneWithMissingModelFailsNamingTheModel) {
  const std::string scene =
      write("scene.json", R"({"objects": [{"type": "quadrics", "file": "nothere.qsm"}]})");
  EXPECT_TRUE(FailedNaming(run({"render", scene, "-o", path("r.png"), "-q"}), "nothere.qsm"));
}

TEST_F(Render, UnknownImageFormatFailsNamingTheFile) {
  EXPECT_TRUE(FailedNaming(run({"render", square_mesh(), "-o", path("r.bmp"), "-q"}), "r.bmp"));
}

TEST_F(Render, ZeroUpVectorFailsNamingTheOption) {
  EXPECT_TRUE(FailedNaming(run({"render", square_mesh(), "-o", path("r.png"), "--up", "0,0,0",
                                "--width", "8", "--height", "8", "-q"}),
                           "--up"));
}

// Camera errors name where the camera came from: the options that set it, or the scene file.
// A NaN eye was "eye and look_at coincide", and an eye beyond double range from look_at too.
TEST_F(Render, DegenerateCamerasFailNamingTheirSource) {
  const std::string mesh = square_mesh();
  const std::vector<std::string> small = {"--width", "8", "--height", "8", "-q"};
  auto render = [&](std::vector<std::string> args) {
    args.insert(args.begin(), {"render", mesh, "-o", path("r.png")});
    args.insert(args.end(), small.begin(), small.end());
    return run(args);
  };
  EXPECT_TRUE(FailedNaming(render({"--eye", "1e308,1e308,1e308", "--look-at", "-1e308,0,0"}),
                           "--eye, --look-at: camera: eye and look_at are too far apart"));
  // A double's eye that no float ray can start from in the render frame (Embree asserted).
  EXPECT_TRUE(FailedNaming(render({"--eye", "1e308,0,0"}), "--eye: camera: the eye lies too far"));
  EXPECT_TRUE(FailedNaming(render({"--eye", "1e308,0,0", "--tracer", "kdtree"}),
                           "--eye: camera: the eye lies too far"));
  EXPECT_TRUE(FailedNaming(render({"--eye", "1,2,3", "--look-at", "1,2,3"}),
                           "--eye, --look-at: camera: eye and look_at coincide"));
  EXPECT_TRUE(FailedNaming(render({"--eye", "0,5,0", "--look-at", "0,0,0"}),
                           "--eye, --look-at: camera: up is parallel to the view direction"));
  const std::string scene = write("top.json",
                                  "{\"camera\": {\"eye\": [0, 5, 0], \"look_at\": [0, 0, 0]},"
                                  " \"objects\": [{\"type\": \"sphere\", \"radius\": 1}]}");
  const Outcome r =
      run({"render", scene, "-o", path("r.png"), "--width", "8", "--height", "8", "-q"});
  EXPECT_TRUE(FailedNaming(r, "top.json: camera: up is parallel to the view direction")) << r;
  EXPECT_FALSE(exists("r.png"));
}

// ---- compare --------------------------------------------------------------------------------

TEST_F(Compare, ImageWithItselfPassesStrictThresholds) {
  ASSERT_TRUE(Succeeded(run({"render", torus_model(), "-o", path("a.exr"), "--width", "64",
                             "--height", "48", "--spp", "1", "-q"})));
  const Outcome r = run({"compare", path("a.exr"), path("a.exr"), "--max-holes", "0",
                         "--max-extras", "0", "--max-disagreement", "0", "--min-psnr", "100"});
  ASSERT_TRUE(Succeeded(r));
  EXPECT_TRUE(contains(r.out, "pixels: 3072 (64x48)")) << r;
  EXPECT_TRUE(contains(r.out, "holes: 0 ")) << r;
  EXPECT_TRUE(contains(r.out, "extras: 0 ")) << r;
  EXPECT_TRUE(contains(r.out, "psnr: inf dB")) << r;
  EXPECT_GT(number_after(r.out, "covered: A "), 50) << r;  // the torus is in view
}

// An EXR compared with itself has a zero normal angle (compare.cpp used to take acos of float dot
// products that round just below 1, failing `--max-normal-angle 0`).
TEST_F(Compare, ImageWithItselfHasZeroNormalAngle) {
  ASSERT_TRUE(Succeeded(run({"render", torus_model(), "-o", path("a.exr"), "--width", "64",
                             "--height", "48", "--spp", "1", "-q"})));
  EXPECT_TRUE(Succeeded(run({"compare", path("a.exr"), path("a.exr"), "--max-normal-angle", "0"})));
}

// A wider field of view shrinks the torus: holes, a lower PSNR and a large normal angle.
// An EXR and a PNG of one render compare in one colour space (the EXR composited over its
// background and sRGB encoded): only the PNG's 8-bit rounding differs. It gave 2.7 dB, linear
// colour against encoded.
TEST_F(Compare, ExrAndPngOfOneRenderAgree) {
  const std::string model = sphere_model();
  for (const char* out : {"r.exr", "r.png"})
    must({"render", model, "-o", path(out), "--width", "64", "--height", "48", "-q"});
  for (const auto& [a, b] : {std::pair{"r.exr", "r.png"}, std::pair{"r.png", "r.exr"}}) {
    const Outcome r = run({"compare", path(a), path(b), "--min-psnr", "45"});
    EXPECT_TRUE(Succeeded(r)) << r;
    EXPECT_TRUE(contains(r.out, "(sRGB colour over the background, as PNG holds it)")) << r;
    EXPECT_GT(number_after(r.out, "psnr: "), 45) << r;
  }
}

TEST_F(Compare, DifferentRenderFailsNamingEachThreshold) {
  const std::string model = torus_model();
  for (const char* fov : {"40", "60"})
    ASSERT_TRUE(
        Succeeded(run({"render", model, "-o", path(std::string("fov") + fov + ".exr"), "--fov", fov,
                       "--width", "64", "--height", "48", "--spp", "1", "-q"})));
  const Outcome one =
      run({"compare", path("fov60.exr"), path("fov40.exr"), "--max-disagreement", "0.01"});
  EXPECT_TRUE(FailedNaming(one, "holes+extras"));
  EXPECT_TRUE(contains(one.err, "> 0.010000")) << one;

  const Outcome all = run({"compare", path("fov60.exr"), path("fov40.exr"), "--max-holes", "0.01",
                           "--max-extras", "1", "--max-normal-angle", "1", "--min-psnr", "60"});
  EXPECT_TRUE(FailedNaming(all, "fov60.exr vs "));
  EXPECT_TRUE(contains(all.err, "holes ")) << all;
  EXPECT_FALSE(contains(all.err, "extras ")) << all;  // within its (loose) threshold
  EXPECT_TRUE(contains(all.err, "mean normal angle ")) << all;
  EXPECT_TRUE(contains(all.err, "psnr ")) << all;
}

TEST_F(Compare, CoverageThresholdOnPngFailsNamingTheOption) {
  ASSERT_TRUE(Succeeded(run({"render", square_mesh(), "-o", path("a.png"), "--width", "16",
                             "--height", "12", "--spp", "1", "-q"})));
  // Without thresholds PNGs compare by color only.
  ASSERT_TRUE(Succeeded(run({"compare", path("a.png"), path("a.png")})));
  EXPECT_TRUE(FailedNaming(run({"compare", path("a.png"), path("a.png"), "--max-holes", "0"}),
                           "--max-holes"));
}

TEST_F(Compare, UnreadableImageFailsNamingTheFile) {
  const std::string garbage = write("garbage.exr", "not an image");
  EXPECT_TRUE(FailedNaming(run({"compare", garbage, garbage}), "garbage.exr"));
}

TEST_F(Compare, ImagesOfDifferentSizesFail) {
  const std::string model = square_mesh();
  for (const char* width : {"16", "20"})
    ASSERT_TRUE(Succeeded(run({"render", model, "-o", path(std::string("w") + width + ".exr"),
                               "--width", width, "--height", "12", "--spp", "1", "-q"})));
  EXPECT_TRUE(FailedNaming(run({"compare", path("w16.exr"), path("w20.exr")}),
                           "image sizes differ (16x12 vs 20x12)"));
}

// The size mismatch names both files (README: errors name the file).
TEST_F(Compare, ImagesOfDifferentSizesNamesTheFiles) {
  const std::string model = square_mesh();
  for (const char* width : {"16", "20"})
    ASSERT_TRUE(Succeeded(run({"render", model, "-o", path(std::string("w") + width + ".exr"),
                               "--width", width, "--height", "12", "--spp", "1", "-q"})));
  const Outcome r = run({"compare", path("w16.exr"), path("w20.exr")});
  EXPECT_TRUE(FailedNaming(r, "w16.exr"));
  EXPECT_TRUE(contains(r.err, "w20.exr")) << r;
}

// ---- distance -------------------------------------------------------------------------------

// Issue 15, item 3: 4e9 samples grew to 24 GB before the kernel killed the process.
TEST_F(Distance, SamplesBeyondMemoryAreRefusedUpFront) {
  const Outcome r = run({"distance", bunny(), bunny(), "--samples", "4000000000000"});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_TRUE(contains(r.err, "quadrics: error: --samples: 4000000000000 samples need about")) << r;
  EXPECT_TRUE(contains(r.err, "at most")) << r;
}

TEST_F(Distance, MeshToItselfIsZero) {
  const Outcome r = run({"distance", bunny(), bunny(), "--samples", "2000"});
  ASSERT_TRUE(Succeeded(r));
  EXPECT_TRUE(contains(r.out, "samples per mesh:      2000")) << r;
  const double chamfer = number_after(r.out, "chamfer mean:");
  const double hausdorff = number_after(r.out, "hausdorff:");
  EXPECT_GE(chamfer, 0) << r;
  EXPECT_LT(chamfer, 1e-6) << r;  // float vertices: ~1e-9 of the diagonal
  EXPECT_GE(hausdorff, 0) << r;
  EXPECT_LT(hausdorff, 1e-6) << r;
}

// Two parallel unit squares 0.1 apart: every sample is exactly 0.1 from the other square,
// and the reference's diagonal is sqrt(2).
TEST_F(Distance, BetweenParallelSquaresIsTheirGap) {
  const std::string a = write("a.off", square_off(0.1)), b = write("b.off", square_off(0));
  const Outcome r = run({"distance", a, b, "--samples", "500"});
  ASSERT_TRUE(Succeeded(r));
  const double expected = 0.1 / std::sqrt(2.0);
  EXPECT_NEAR(number_after(r.out, "reference diagonal:"), std::sqrt(2.0), 1e-5) << r;
  EXPECT_NEAR(number_after(r.out, "chamfer mean:"), expected, 1e-4) << r;
  EXPECT_NEAR(number_after(r.out, "hausdorff:"), expected, 1e-4) << r;
}

// The sampler's and the distance index's errors name the mesh (they said "sample: the mesh has no
// area" and "mesh distance: the mesh has no triangles").
TEST_F(Distance, DegenerateMeshFailsNamingTheFile) {
  const std::string ok = square_mesh();
  const std::string line = write("line.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n");
  const std::string points = write("points.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n");
  // Refused when its distance index is built, before anything is sampled on it.
  EXPECT_TRUE(FailedNaming(run({"distance", line, ok}),
                           "line.off: mesh distance: every triangle of the mesh has zero area"));
  EXPECT_TRUE(FailedNaming(run({"distance", ok, line}),
                           "line.off: mesh distance: every triangle of the mesh has zero area"));
  EXPECT_TRUE(FailedNaming(run({"distance", ok, points}), "points.off: mesh distance: "));
}

TEST_F(Distance, TruncatedMeshFailsNamingTheFile) {
  const std::string cut = write("cut.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n");
  const std::string ok = write("ok.off", square_off(0));
  EXPECT_TRUE(FailedNaming(run({"distance", cut, ok}), "cut.off: truncated"));
  EXPECT_TRUE(FailedNaming(run({"distance", ok, cut}), "cut.off: truncated"));
}

TEST_F(Distance, UnknownMeshFormatFailsNamingTheFile) {
  const std::string ok = write("ok.off", square_off(0));
  const std::string odd = write("mesh.dat", "12 34 56\n");
  EXPECT_TRUE(FailedNaming(run({"distance", odd, ok}), "mesh.dat: unknown mesh format"));
}

// ---- outputs replace their targets only when complete ----------------------------------------

class Outputs : public Cli {
 protected:
  // The files of the test's directory whose names mark them as temporaries (".NAME.tmp-...").
  std::vector<std::string> temporaries() const {
    std::vector<std::string> found;
    for (const auto& entry : fs::directory_iterator(dir_))
      if (contains(entry.path().filename().string(), ".tmp")) found.push_back(entry.path());
    return found;
  }
};

// The file size limit (ulimit -f, in dash's 512-byte blocks) makes every write past 1 KiB fail
// with EFBIG, as a full disk fails with ENOSPC; SIGXFSZ is ignored, so the write returns the
// error instead of killing the process. Every output below is well over 1 KiB.
const std::string kFileSizeLimit = "ulimit -f 2; trap '' XFSZ; ";

// Each output format of each command, written over an existing file while writes fail: the
// command fails naming the output, the old file keeps its bytes and no temporary is left. They
// used to be replaced by the truncated start of the new file (only .qsm went through a
// temporary). Then, without the limit, the same command replaces the file.
TEST_F(Outputs, FailedWritesLeaveTheOldFileAndNoTemporary) {
  const std::string cloud = bunny_cloud("cloud.ply");
  const std::string torus = torus_model();
  const std::vector<std::string> image = {"--width", "128", "--height", "96", "-q"};
  struct Case {
    std::vector<std::string> args;
    std::string output;  // the file the command writes
  };
  std::vector<Case> cases = {
      {{"sample", bunny(), "-n", "3000", "-o", "s.ply"}, "s.ply"},
      {{"sample", bunny(), "-n", "3000", "-o", "s.xyz"}, "s.xyz"},
      {{"normals", cloud, "-o", "n.ply"}, "n.ply"},
      {{"normals", cloud, "-o", "n.xyz"}, "n.xyz"},
      {{"reconstruct", write("torus.xyz", torus_xyz()), "-o", "m.qsm", "--error", "0.003",
        "--no-progress"},
       "m.qsm"},
      {{"mesh", torus, "-o", "t.ply", "--resolution", "16"}, "t.ply"},
      {{"mesh", torus, "-o", "t.off", "--resolution", "16"}, "t.off"},
      {{"mesh", torus, "-o", "t.obj", "--resolution", "16"}, "t.obj"},
      {{"render", torus, "-o", "r.png"}, "r.png"},
      {{"render", torus, "-o", "r.jpg"}, "r.jpg"},
      {{"render", torus, "-o", "r.exr"}, "r.exr"},
      {{"render", torus, "-o", "o.png", "--orbit", "2"}, "o_0000.png"},
  };
  for (Case& c : cases) {
    if (c.args[0] == "render") c.args.insert(c.args.end(), image.begin(), image.end());
    const std::string old_bytes = "the previous " + c.output + "\n";
    write(c.output, old_bytes);
    const Outcome failed = run(c.args, kFileSizeLimit);
    EXPECT_TRUE(FailedNaming(failed, c.output + ": write failed: File too large")) << failed;
    EXPECT_EQ(read(c.output), old_bytes) << failed;
    EXPECT_EQ(temporaries(), std::vector<std::string>{}) << failed;
    const Outcome written = run(c.args);
    EXPECT_TRUE(Succeeded(written)) << written;
    EXPECT_GT(read(c.output).size(), 1024u) << written;
    EXPECT_EQ(temporaries(), std::vector<std::string>{}) << written;
  }
}

// An output that is a directory is refused by name before any work, and left as it was (it used
// to be "m.qsm: cannot write: Success", the rename's error lost).
TEST_F(Outputs, DirectoryAsOutputFailsNamingItAndIsLeftAlone) {
  const std::string cloud = write("sphere.xyz", sphere_xyz(100, true));
  for (const char* out : {"m.qsm", "s.ply", "r.png"}) {
    fs::create_directories(dir_ / out);
    write(std::string(out) + "/keep", "kept\n");
  }
  EXPECT_TRUE(FailedNaming(run({"reconstruct", cloud, "-o", path("m.qsm"), "--no-progress"}),
                           "m.qsm: is a directory"));
  EXPECT_TRUE(FailedNaming(run({"sample", square_mesh(), "-n", "10", "-o", path("s.ply")}),
                           "s.ply: is a directory"));
  EXPECT_TRUE(
      FailedNaming(run({"render", square_mesh(), "-o", path("r.png"), "--width", "8", "-q"}),
                   "r.png: is a directory"));
  for (const char* out : {"m.qsm", "s.ply", "r.png"})
    EXPECT_EQ(read(std::string(out) + "/keep"), "kept\n") << out;
  EXPECT_EQ(temporaries(), std::vector<std::string>{});
}

// ---- refusals by the option parser (CLI11) --------------------------------------------------

// Arguments the option parser refuses before any subcommand runs: bad numbers, out-of-range
// values, wrong counts, missing required options, and missing files checked by CLI11's
// ExistingFile. `what` is the option or file the message must name.
struct ParserCase {
  std::string name;
  std::vector<std::string> args;  // "@" stands for an existing file
  std::string what;
};

void PrintTo(const ParserCase& c, std::ostream* os) { *os << c.name; }

class OptionParser : public Cli, public ::testing::WithParamInterface<ParserCase> {
 protected:
  std::vector<std::string> args() const {
    std::vector<std::string> a = GetParam().args;
    const std::string any = square_mesh("any.off");
    for (std::string& s : a)
      if (s == "@") s = any;
    return a;
  }
};

// Today's behaviour, which a fix must keep: refused (non-zero exit, no crash), the option or
// file named, nothing written.
TEST_P(OptionParser, RejectedNamingTheOptionOrFile) {
  const Outcome r = run(args());
  EXPECT_TRUE(RejectedNaming(r, GetParam().what));
  for (const char* out : {"out.ply", "out.qsm", "out.png", "out.off"})
    EXPECT_FALSE(exists(out)) << out;
}

// These refusals come from CLI11's parser; they used to keep its own exit status (104-114) and
// messages without "quadrics: error: " (fixed in cli/src/commands.hpp), e.g.
//   quadrics normals c.ply -o n.ply -k 2   -> 105, "--k: Value 2 not in range 3 to 1024"
//   quadrics info nothere.qsm              -> 105, "model: File does not exist: nothere.qsm"
//   quadrics distance a.off b.off --samples 0 -> 105, "--samples: Value 0 not in range
//       0.000000 to 179769313486231570814527423731704356798070567525844996598917476803157..."
//       (PositiveNumber: self-contradictory, and a 300-digit bound)
// README: `quadrics: error: <file or option>: <problem>`, exit status 1.
TEST_P(OptionParser, ExitsOneWithErrorPrefix) {
  EXPECT_TRUE(FailedNaming(run(args()), GetParam().what));
}

// One case per subcommand; each costs a process start (0.2-0.3 s, mostly the dynamic loader).
INSTANTIATE_TEST_SUITE_P(
    Options, OptionParser,
    ::testing::Values(
        ParserCase{
            "SampleCountNotANumber", {"sample", "@", "-n", "many", "-o", "out.ply"}, "--count"},
        ParserCase{"NormalsKTooSmall", {"normals", "@", "-o", "out.ply", "-k", "2"}, "--k"},
        ParserCase{"ReconstructUnknownKernel",
                   {"reconstruct", "@", "-o", "out.qsm", "--kernel", "cubic"},
                   "--kernel"},
        ParserCase{"InfoMissingModel", {"info", "nothere.qsm"}, "nothere.qsm"},
        ParserCase{"MeshZeroResolution",
                   {"mesh", "@", "-o", "out.off", "--resolution", "0"},
                   "--resolution"},
        ParserCase{"RenderZeroWidth", {"render", "@", "-o", "out.png", "--width", "0"}, "--width"},
        ParserCase{"CompareMissingImage", {"compare", "nothere.exr", "@"}, "nothere.exr"},
        ParserCase{"DistanceZeroSamples", {"distance", "@", "@", "--samples", "0"}, "--samples"}),
    [](const auto& info) { return info.param.name; });

// More of the same bug, kept disabled only (their enabled twins would add run time and test
// the same CLI11 path as above).
class OptionParserMore : public OptionParser {};

TEST_P(OptionParserMore, ExitsOneWithErrorPrefix) {
  EXPECT_TRUE(FailedNaming(run(args()), GetParam().what));
}

INSTANTIATE_TEST_SUITE_P(
    Options, OptionParserMore,
    ::testing::Values(
        ParserCase{"SampleCountMissing", {"sample", "@", "-o", "out.ply"}, "--count"},
        ParserCase{"NormalsSensorNeedsThreeNumbers",
                   {"normals", "@", "-o", "out.ply", "--orient-toward", "1,2"},
                   "--orient-toward"},
        ParserCase{"ReconstructNegativeError",
                   {"reconstruct", "@", "-o", "out.qsm", "--error", "-1"},
                   "--error"},
        ParserCase{"ReconstructOutputMissing", {"reconstruct", "@"}, "--output"},
        ParserCase{"InfoLevelNotANumber", {"info", "@", "--levels", "0.1,abc"}, "--levels"},
        ParserCase{"MeshMissingModel", {"mesh", "nothere.qsm", "-o", "out.off"}, "nothere.qsm"},
        ParserCase{"RenderUnknownTracer",
                   {"render", "@", "-o", "out.png", "--tracer", "optix"},
                   "--tracer"},
        ParserCase{"RenderMissingFrameFile",
                   {"render", "@", "-o", "out.png", "--frame", "nothere.off"},
                   "nothere.off"},
        ParserCase{
            "CompareNegativeThreshold", {"compare", "@", "@", "--max-holes", "-1"}, "--max-holes"},
        ParserCase{"DistanceMissingMesh", {"distance", "nothere.off", "@"}, "nothere.off"}),
    [](const auto& info) { return info.param.name; });

// ---------------------------------------------------------------------------------------------
// view: scripted sessions offscreen (the window under Xvfb is ctest cli_view_xvfb)

// The `quadrics render` commands a script's screenshots printed ("view: wrote FILE; the same
// image: quadrics render ARGS"), as argument lists without the leading "quadrics render".
std::vector<std::pair<std::string, std::vector<std::string>>> same_image_commands(
    const std::string& out) {
  std::vector<std::pair<std::string, std::vector<std::string>>> commands;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    const std::string wrote = "view: wrote ", same = "; the same image: quadrics render ";
    const auto at = line.find(same);
    if (line.rfind(wrote, 0) != 0 || at == std::string::npos) continue;
    std::istringstream words(line.substr(at + same.size()));
    std::vector<std::string> args{"render"};
    for (std::string w; words >> w;) args.push_back(w);
    commands.emplace_back(line.substr(wrote.size(), at - wrote.size()), args);
  }
  return commands;
}

// An image file's bytes without OpenEXR's capDate attribute (the time it was written), so two
// EXRs of one image compare equal byte for byte: every channel's pixels, compressed alike.
std::string without_cap_date(std::string bytes) {
  const std::string key("capDate\0string\0", 15);
  const auto at = bytes.find(key);
  if (at != std::string::npos && at + key.size() + 4 <= bytes.size()) {
    std::uint32_t n = 0;
    std::memcpy(&n, bytes.data() + at + key.size(), 4);
    bytes.erase(at, key.size() + 4 + std::min<std::size_t>(n, bytes.size()));
  }
  return bytes;
}

// The issue's session: open the bunny, orbit, change the level, switch the AOV, screenshot;
// then again with shadows off and another AOV. Each screenshot is byte for byte the file
// `quadrics render` writes with the command the viewer printed (same camera, level, options and
// samples), and the script exits 0.
TEST_F(View, ScriptedSessionScreenshotsEqualRender) {
  const std::string cloud = bunny_cloud("bunny.ply", 20000);
  must({"reconstruct", cloud, "-o", path("bunny.qsm"), "--error", "0.002", "--no-progress"});
  write("session.txt",
        "# the issue's session\norbit 35 15\nframes 2\nkey [\nkey [\nkey 4\nscreenshot one.exr\n"
        "orbit -60 -5\nzoom 0.8\nkey ]\nkey 1\nkey s\nframes 3\nscreenshot two.png\n"
        "key 5\nscreenshot three.png\n");
  const Outcome r = run({"view", path("bunny.qsm"), "--width", "120", "--height", "90", "--spp",
                         "3", "--threads", "2", "--script", path("session.txt")});
  ASSERT_TRUE(Succeeded(r)) << r;
  const auto commands = same_image_commands(r.out);
  ASSERT_EQ(commands.size(), 3u) << r;
  std::vector<std::string> errors;
  for (const auto& [shot, args] : commands) {
    EXPECT_TRUE(exists(shot)) << shot;
    std::vector<std::string> ref = args;
    const auto o = std::find(ref.begin(), ref.end(), "-o");
    ASSERT_NE(o, ref.end());
    *(o + 1) = "ref_" + shot;
    ref.push_back("-q");
    const Outcome rendered = run(ref);
    ASSERT_TRUE(Succeeded(rendered)) << rendered;
    EXPECT_TRUE(without_cap_date(read(shot)) == without_cap_date(read("ref_" + shot)))
        << shot << " differs from " << rendered.command;
    const auto e = std::find(args.begin(), args.end(), "--error");
    errors.push_back(e == args.end() ? "finest" : *(e + 1));
  }
  // Two levels up from the finest cut, then one back down; the AOVs and shadows as scripted.
  EXPECT_NE(errors[0], "finest");
  EXPECT_NE(errors[0], errors[1]);
  EXPECT_EQ(errors[1], errors[2]);
  const auto has = [](const std::vector<std::string>& a, const std::string& w) {
    return std::find(a.begin(), a.end(), w) != a.end();
  };
  EXPECT_TRUE(has(commands[0].second, "kind"));
  EXPECT_FALSE(has(commands[0].second, "--no-shadows"));
  EXPECT_TRUE(has(commands[1].second, "color"));
  EXPECT_TRUE(has(commands[1].second, "--no-shadows"));
  EXPECT_TRUE(has(commands[2].second, "cells"));
}

// Bad input: the error render gives, in the same format and status.
TEST_F(View, BadInputFailsAsRenderDoes) {
  write("s.txt", "orbit 10 0\n");
  const std::string corrupt = write("bad.qsm", "QSM");
  for (const std::string& input : {path("missing.qsm"), corrupt, write("x.txt", "x")}) {
    const Outcome view = run({"view", input, "--script", path("s.txt")});
    const Outcome render = run({"render", input, "-o", path("x.png")});
    EXPECT_EQ(view.status, 1) << view;
    EXPECT_EQ(view.err, render.err) << view << render;
    EXPECT_TRUE(contains(view.err, "quadrics: error: ")) << view;
  }
  const std::string model = sphere_model();
  const Outcome bad_script = run({"view", model, "--script", write("b.txt", "twirl 1\n")});
  EXPECT_TRUE(FailedNaming(bad_script, "b.txt: line 1: unknown command 'twirl'")) << bad_script;
  const Outcome no_script = run({"view", model, "--window"});
  EXPECT_TRUE(FailedNaming(no_script, "--window")) << no_script;
}

// No display: a clear error and status 1, not a crash; a script still runs offscreen.
TEST_F(View, NoDisplayIsAClearErrorAndScriptsNeedNone) {
  const std::string model = sphere_model();
  const Outcome r = run({"view", model}, "unset DISPLAY WAYLAND_DISPLAY; ");
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_TRUE(contains(r.err, "quadrics: error: display: cannot open a window")) << r;
  write("s.txt", "screenshot s.png\n");
  const Outcome offscreen =
      run({"view", model, "--width", "32", "--height", "24", "--script", path("s.txt")},
          "unset DISPLAY WAYLAND_DISPLAY; ");
  EXPECT_TRUE(Succeeded(offscreen)) << offscreen;
  EXPECT_TRUE(exists("s.png"));
}

}  // namespace
