// I/O and sampling throughput: binary PLY 5M points (with normals), ascii PLY 1M, XYZ 1M,
// the binary writer, and the sampler (5M points on the bunny). Clouds are sampled from the
// CGAL bunny and written to a temporary directory once per run.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "io/cloud_io.hpp"
#include "io/triangle_mesh.hpp"
#include "mesh/sampler.hpp"

namespace quadrics {
namespace {

const std::filesystem::path kBunny =
    std::filesystem::path(QUADRICS_DATA_DIR) / "meshes" / "bunny00.off";

void write_ascii_ply(const std::filesystem::path& path, const io::PointCloud& c) {
  std::string text = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(c.size()) + "\n";
  for (const char* n : {"x", "y", "z", "nx", "ny", "nz"})
    text += std::string("property float ") + n + "\n";
  text += "end_header\n";
  char number[32];
  for (std::size_t i = 0; i < c.size(); ++i) {
    for (const float v : {c.x[i], c.y[i], c.z[i], c.nx[i], c.ny[i], c.nz[i]}) {
      text.append(number, std::to_chars(number, number + sizeof number, v).ptr);
      text.push_back(' ');
    }
    text.back() = '\n';
  }
  std::ofstream(path, std::ios::binary) << text;
}

// The inputs, made on first use and removed at exit.
struct BenchFiles {
  std::filesystem::path dir, binary_5m, ascii_1m, xyz_1m;
  io::TriangleMesh bunny;

  BenchFiles() {
    if (!std::filesystem::exists(kBunny))
      throw std::runtime_error(kBunny.string() + " missing: run scenes/fetch-data.sh");
    dir = std::filesystem::temp_directory_path() /
          ("quadrics_bench_io_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    bunny = io::read_mesh(kBunny);
    binary_5m = dir / "bunny_5m.ply";
    io::write_ply_cloud(binary_5m,
                        mesh::sample_mesh(bunny, {.count = 5'000'000, .noise = 0, .seed = 1}));
    const io::PointCloud small =
        mesh::sample_mesh(bunny, {.count = 1'000'000, .noise = 0, .seed = 2});
    ascii_1m = dir / "bunny_1m_ascii.ply";
    write_ascii_ply(ascii_1m, small);
    xyz_1m = dir / "bunny_1m.xyz";
    io::write_xyz_cloud(xyz_1m, small);
  }
  ~BenchFiles() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  static const BenchFiles& get() {
    static const BenchFiles files;
    return files;
  }
};

void read_benchmark(benchmark::State& state, const std::filesystem::path& path) {
  std::size_t points = 0;
  for (auto _ : state) {
    const io::PointCloud c = io::read_cloud(path);
    points = c.size();
    benchmark::DoNotOptimize(c.x.data());
  }
  state.counters["points"] = static_cast<double>(points);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(std::filesystem::file_size(path)));
}

void BM_ReadBinaryPly5M(benchmark::State& state) {
  read_benchmark(state, BenchFiles::get().binary_5m);
}
void BM_ReadAsciiPly1M(benchmark::State& state) {
  read_benchmark(state, BenchFiles::get().ascii_1m);
}
void BM_ReadXyz1M(benchmark::State& state) { read_benchmark(state, BenchFiles::get().xyz_1m); }

void BM_WriteBinaryPly5M(benchmark::State& state) {
  const io::PointCloud cloud = io::read_cloud(BenchFiles::get().binary_5m);
  const auto out = BenchFiles::get().dir / "written.ply";
  for (auto _ : state) io::write_ply_cloud(out, cloud);
}

void BM_SampleBunny5M(benchmark::State& state) {
  const io::TriangleMesh& bunny = BenchFiles::get().bunny;
  for (auto _ : state) {
    const io::PointCloud c =
        mesh::sample_mesh(bunny, {.count = 5'000'000, .noise = 0.001, .seed = 3});
    benchmark::DoNotOptimize(c.x.data());
  }
}

void BM_ReadBunnyOff(benchmark::State& state) {
  for (auto _ : state) {
    const io::TriangleMesh m = io::read_mesh(kBunny);
    benchmark::DoNotOptimize(m.vertices.data());
  }
}

BENCHMARK(BM_ReadBinaryPly5M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadAsciiPly1M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadXyz1M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WriteBinaryPly5M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SampleBunny5M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadBunnyOff)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace quadrics

BENCHMARK_MAIN();
