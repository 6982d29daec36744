// PointIndex build / k-NN and normal estimation + orientation at scale.
// Run: build/bin/bench_normals [--benchmark_filter=...]; limit threads with QUADRICS_THREADS.
#include <benchmark/benchmark.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <random>

#include "io/triangle_mesh.hpp"
#include "mesh/sampler.hpp"
#include "reconstruct/normals.hpp"
#include "reconstruct/spatial_index.hpp"
#include "util/memory.hpp"
#include "util/progress.hpp"

namespace quadrics {
namespace {

std::optional<tbb::global_control> thread_limit() {
  std::optional<tbb::global_control> limit;
  if (const char* t = std::getenv("QUADRICS_THREADS"))
    limit.emplace(tbb::global_control::max_allowed_parallelism, std::atoi(t));
  return limit;
}

io::PointCloud sphere(std::size_t n) {
  std::mt19937 rng(1);
  std::normal_distribution<float> g;
  io::PointCloud c;
  c.reserve(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const float a = g(rng), b = g(rng), d = g(rng), l = std::sqrt(a * a + b * b + d * d);
    c.x.push_back(a / l), c.y.push_back(b / l), c.z.push_back(d / l);
  }
  return c;
}

io::PointCloud bunny(std::size_t n) {
  mesh::SampleOptions options;
  options.count = n;
  options.seed = 3;
  io::PointCloud c = sample_mesh(
      io::read_mesh(std::filesystem::path(QUADRICS_DATA_DIR) / "meshes" / "bunny00.off"), options);
  c.nx.clear(), c.ny.clear(), c.nz.clear();
  return c;
}

void BM_PointIndexBuild(benchmark::State& state) {
  const auto limit = thread_limit();
  const io::PointCloud cloud = sphere(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    reconstruction::PointIndex index(cloud);
    benchmark::DoNotOptimize(index.size());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_PointIndexBuild)->Arg(1'000'000)->Arg(5'000'000)->Unit(benchmark::kMillisecond);

void BM_Nearest16InLeafOrder(benchmark::State& state) {
  const auto limit = thread_limit();
  const io::PointCloud cloud = sphere(1'000'000);
  const reconstruction::PointIndex index(cloud);
  for (auto _ : state) {
    const auto& order = index.locality_order();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, order.size(), 1024), [&](const auto& r) {
      std::vector<std::uint32_t> ids;
      std::vector<float> d2;
      for (std::size_t o = r.begin(); o < r.end(); ++o)
        index.nearest(cloud.point(order[o]), 16, ids, d2);
    });
  }
  state.SetItemsProcessed(state.iterations() * 1'000'000);
}
BENCHMARK(BM_Nearest16InLeafOrder)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EstimateNormalsBunny(benchmark::State& state) {
  const auto limit = thread_limit();
  const io::PointCloud cloud = bunny(static_cast<std::size_t>(state.range(0)));
  reconstruction::NormalReport report;
  for (auto _ : state) {
    io::PointCloud copy = cloud;
    reconstruction::estimate_normals(copy, {}, &report);
  }
  state.counters["disagreeing_pct"] = 100.0 * report.disagreement_fraction();
  state.counters["peak_MB"] = double(util::peak_memory_bytes()) / (1024.0 * 1024.0);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_EstimateNormalsBunny)->Arg(1'000'000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace quadrics

BENCHMARK_MAIN();
