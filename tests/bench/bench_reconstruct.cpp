// Reconstruction benchmarks (issue 3):
//  - BM_Bunny1M/<error x 1e4>/<threads>: 1M points sampled from bunny00.off at --error 0.001 and
//    0.0002 on 1 and 2 threads: time, function counts, nodes, depth, leaves at max depth, peak
//    memory.
//  - BM_ThreadSpeedup: the same 1M cloud at 0.001, 1 thread then 2, reports the ratio.
//  - BM_ThesisTable/<error x 1e3>: bunny00 100k samples at the errors of the thesis's table 5.2.
// Run: build/bin/bench_reconstruct --benchmark_filter=... (each case runs once: Iterations(1)).
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "io/triangle_mesh.hpp"
#include "mesh/sampler.hpp"
#include "reconstruct/reconstruct.hpp"

namespace quadrics {
namespace {

const io::PointCloud& bunny_cloud(std::size_t count) {
  static std::map<std::size_t, io::PointCloud> clouds;
  auto it = clouds.find(count);
  if (it != clouds.end()) return it->second;
  const std::filesystem::path mesh_path =
      std::filesystem::path(QUADRICS_DATA_DIR) / "meshes" / "bunny00.off";
  if (!std::filesystem::exists(mesh_path))
    throw std::runtime_error(mesh_path.string() + ": missing (run scenes/fetch-data.sh)");
  mesh::SampleOptions options;
  options.count = count;
  options.seed = 1;
  return clouds.emplace(count, mesh::sample_mesh(io::read_mesh(mesh_path), options)).first->second;
}

void report(benchmark::State& state, const reconstruction::ReconstructStats& s) {
  state.counters["general"] = double(s.general);
  state.counters["bivariate"] = double(s.bivariate);
  state.counters["functions"] = double(s.leaves);
  state.counters["nodes"] = double(s.nodes);
  state.counters["depth"] = double(s.depth_reached);
  state.counters["at_max_depth"] = double(s.leaves_at_max_depth);
  state.counters["peak_MB"] = double(s.peak_memory_bytes) / (1024.0 * 1024.0);
  state.counters["seconds"] = s.seconds;
}

reconstruction::ReconstructStats run(const io::PointCloud& cloud, double error, int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  core::ReconstructOptions options;
  options.error = error;
  reconstruction::ReconstructStats stats;
  core::Model model = reconstruct(cloud, options, &stats);
  benchmark::DoNotOptimize(model.nodes.data());
  return stats;
}

void BM_Bunny1M(benchmark::State& state) {
  const io::PointCloud& cloud = bunny_cloud(1'000'000);
  const double error = double(state.range(0)) * 1e-4;
  reconstruction::ReconstructStats stats;
  for (auto _ : state) stats = run(cloud, error, int(state.range(1)));
  report(state, stats);
}
BENCHMARK(BM_Bunny1M)
    ->ArgsProduct({{10, 2}, {1, 2}})
    ->ArgNames({"error_1e4", "threads"})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

void BM_ThreadSpeedup(benchmark::State& state) {
  const io::PointCloud& cloud = bunny_cloud(1'000'000);
  double one = 0, two = 0;
  for (auto _ : state) {
    one = run(cloud, 0.001, 1).seconds;
    two = run(cloud, 0.001, 2).seconds;
  }
  state.counters["seconds_1_thread"] = one;
  state.counters["seconds_2_threads"] = two;
  state.counters["speedup"] = one / two;
}
BENCHMARK(BM_ThreadSpeedup)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

void BM_ThesisTable(benchmark::State& state) {
  const io::PointCloud& cloud = bunny_cloud(100'000);
  const double error = double(state.range(0)) * 1e-3;
  reconstruction::ReconstructStats stats;
  for (auto _ : state) stats = run(cloud, error, 2);
  report(state, stats);
}
BENCHMARK(BM_ThesisTable)
    ->ArgName("error_1e3")
    ->Arg(300)
    ->Arg(200)
    ->Arg(100)
    ->Arg(50)
    ->Arg(25)
    ->Arg(13)
    ->Arg(5)
    ->Arg(3)
    ->Arg(1)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
}  // namespace quadrics

BENCHMARK_MAIN();
