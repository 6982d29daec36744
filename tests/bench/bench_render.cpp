// Primary-ray throughput, 1024x1024, 2 threads (TBB over 16x16 tiles), on the reconstructed
// bunny: Embree quadrics with single rays and 8/16-wide packets, the kD-tree reference tracer,
// and the same view of the original bunny00.off mesh as Embree triangles, all in one run.
// The model is reconstructed here (1M samples, error 0.001) unless QUADRICS_BENCH_MODEL names
// a .qsm file. Prints a summary with the ratios the plugin must meet.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range2d.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>

#include "embree_quadrics/embree_quadrics.hpp"
#include "quadric_core/model.hpp"
#include "quadric_core/triangle_mesh.hpp"
#include "reconstruct/reconstruct.hpp"
#include "reconstruct/sampler.hpp"
#include "renderer/kdtree_tracer.hpp"

namespace {

constexpr int kWidth = 1024;
constexpr int kTile = 16;
constexpr int kThreads = 2;

struct Camera {  // pinhole looking at a box from the front-top-right
  float eye[3], w[3], u[3], v[3];
  explicit Camera(const quadrics::Box3& b) {
    const double dir[3] = {0.3, 0.35, 1.0};
    const double len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    const double dist = 1.1 * b.diagonal(), tan_half = 0.3;  // the bunny fills the view
    for (int a = 0; a < 3; ++a) {
      w[a] = float(-dir[a] / len);
      eye[a] = float(b.center(a) - w[a] * dist);
    }
    const double ul = std::sqrt(w[0] * w[0] + w[2] * w[2]);
    u[0] = float(-w[2] / ul * tan_half), u[1] = 0, u[2] = float(w[0] / ul * tan_half);
    v[0] = float((u[1] * w[2] - u[2] * w[1]));
    v[1] = float((u[2] * w[0] - u[0] * w[2]));
    v[2] = float((u[0] * w[1] - u[1] * w[0]));
  }
  void dir(int x, int y, float out[3]) const {
    const float sx = (x + 0.5f) / kWidth * 2 - 1, sy = 1 - (y + 0.5f) / kWidth * 2;
    for (int a = 0; a < 3; ++a) out[a] = w[a] + sx * u[a] + sy * v[a];
  }
};

struct Setup {
  embree_quadrics::Device device{"threads=2"};
  quadrics::Model model;
  std::unique_ptr<embree_quadrics::QuadricGeometry> geometry;
  std::unique_ptr<embree_quadrics::Scene> quadric_scene, mesh_scene;
  std::unique_ptr<quadrics::KdTreeTracer> tracer;
  std::unique_ptr<Camera> camera;
  std::size_t triangles = 0;
};

Setup& setup() {
  static Setup s = [] {
    Setup s;
    const std::string data = QUADRICS_DATA_DIR;
    const quadrics::TriangleMesh mesh = quadrics::read_mesh(data + "/meshes/bunny00.off");
    if (const char* path = std::getenv("QUADRICS_BENCH_MODEL")) {
      s.model = quadrics::load_model(path);
    } else {
      quadrics::SampleOptions so;
      so.count = 1'000'000;
      quadrics::ReconstructOptions ro;
      ro.error = 0.001;
      s.model = quadrics::reconstruct(quadrics::sample_mesh(mesh, so), ro);
    }
    s.geometry = std::make_unique<embree_quadrics::QuadricGeometry>(s.device.get(), s.model,
                                                                     s.model.options.error);
    s.quadric_scene = std::make_unique<embree_quadrics::Scene>(s.device.get());
    s.geometry->attach(s.quadric_scene->get());
    s.quadric_scene->commit();
    s.tracer = std::make_unique<quadrics::KdTreeTracer>(s.model, s.model.options.error);

    s.mesh_scene = std::make_unique<embree_quadrics::Scene>(s.device.get());
    RTCGeometry g = rtcNewGeometry(s.device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, mesh.vertices.data(),
                               0, 3 * sizeof(float), mesh.vertices.size());
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.triangles.size()));
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
      for (int k = 0; k < 3; ++k) idx[3 * i + k] = mesh.triangles[i][k];
    rtcCommitGeometry(g);
    rtcAttachGeometry(s.mesh_scene->get(), g);
    rtcReleaseGeometry(g);
    s.mesh_scene->commit();  // the shared vertex buffer is only read during the build... and
    s.triangles = mesh.triangles.size();
    s.device.check();
    s.camera = std::make_unique<Camera>(s.geometry->bounds());
    std::fprintf(stderr, "bench_render: %zu quadric cells, %zu triangles\n",
                 s.geometry->cells().size(), s.triangles);
    return s;
  }();
  return s;
}

// Runs `tile(x0, y0, x1, y1)` over all 16x16 tiles on kThreads threads; returns the hit count.
template <typename TileFn>
long long over_tiles(TileFn tile) {
  std::atomic<long long> hits{0};
  tbb::parallel_for(tbb::blocked_range2d<int>(0, kWidth, kTile, 0, kWidth, kTile),
                    [&](const tbb::blocked_range2d<int>& r) {
                      long long h = 0;
                      for (int ty = r.rows().begin(); ty < r.rows().end(); ty += kTile)
                        for (int tx = r.cols().begin(); tx < r.cols().end(); tx += kTile)
                          h += tile(tx, ty, std::min(tx + kTile, r.cols().end()),
                                    std::min(ty + kTile, r.rows().end()));
                      hits += h;
                    },
                    tbb::simple_partitioner());
  return hits;
}

long long trace_single(RTCScene scene) {
  const Camera& cam = *setup().camera;
  return over_tiles([&](int x0, int y0, int x1, int y1) {
    long long h = 0;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        RTCRayHit rh;
        float d[3];
        cam.dir(x, y, d);
        rh.ray.org_x = cam.eye[0], rh.ray.org_y = cam.eye[1], rh.ray.org_z = cam.eye[2];
        rh.ray.dir_x = d[0], rh.ray.dir_y = d[1], rh.ray.dir_z = d[2];
        rh.ray.tnear = 0, rh.ray.tfar = INFINITY, rh.ray.mask = ~0u, rh.ray.flags = 0, rh.ray.time = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &ctx, &rh);
        h += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
      }
    return h;
  });
}

// Packets of W = PW x PH pixels.
template <int PW, int PH, typename RayHitW, typename Fn>
long long trace_packets(RTCScene scene, Fn intersect) {
  constexpr int W = PW * PH;
  const Camera& cam = *setup().camera;
  return over_tiles([&](int x0, int y0, int x1, int y1) {
    long long h = 0;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (int py = y0; py < y1; py += PH)
      for (int px = x0; px < x1; px += PW) {
        alignas(64) RayHitW p;
        alignas(64) int valid[W];
        for (int i = 0; i < W; ++i) {
          const int x = px + i % PW, y = py + i / PW;
          valid[i] = x < x1 && y < y1 ? -1 : 0;
          float d[3];
          cam.dir(x, y, d);
          p.ray.org_x[i] = cam.eye[0], p.ray.org_y[i] = cam.eye[1], p.ray.org_z[i] = cam.eye[2];
          p.ray.dir_x[i] = d[0], p.ray.dir_y[i] = d[1], p.ray.dir_z[i] = d[2];
          p.ray.tnear[i] = 0, p.ray.tfar[i] = INFINITY, p.ray.mask[i] = ~0u;
          p.ray.flags[i] = 0, p.ray.time[i] = 0;
          p.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        }
        intersect(valid, scene, &ctx, &p);
        for (int i = 0; i < W; ++i) h += valid[i] && p.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
      }
    return h;
  });
}

long long trace_kdtree() {
  const Camera& cam = *setup().camera;
  const quadrics::KdTreeTracer& tracer = *setup().tracer;
  return over_tiles([&](int x0, int y0, int x1, int y1) {
    long long h = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        float d[3];
        cam.dir(x, y, d);
        const quadrics::Ray ray{{cam.eye[0], cam.eye[1], cam.eye[2]}, {d[0], d[1], d[2]}};
        h += tracer.intersect(ray, 0, INFINITY).has_value();
      }
    return h;
  });
}

using Results = std::map<std::string, double>;  // benchmark name -> Mrays/s

void run(benchmark::State& state, Results& results, const std::string& name,
         long long (*trace)()) {
  setup();
  long long hits = 0;
  for (auto _ : state) hits = trace();
  const double rays = double(kWidth) * kWidth;
  state.counters["Mrays/s"] = benchmark::Counter(rays * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["hit%"] = 100.0 * double(hits) / rays;
  // Seconds per iteration from the state's timer: Mrays/s as reported above.
  results[name] = 0;  // filled by the reporter
}

long long quadric_single() { return trace_single(setup().quadric_scene->get()); }
long long quadric_p8() {
  return trace_packets<4, 2, RTCRayHit8>(setup().quadric_scene->get(),
      [](int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit8* p) { rtcIntersect8(v, s, c, p); });
}
long long quadric_p16() {
  return trace_packets<4, 4, RTCRayHit16>(setup().quadric_scene->get(),
      [](int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit16* p) { rtcIntersect16(v, s, c, p); });
}
long long mesh_single() { return trace_single(setup().mesh_scene->get()); }
long long mesh_p16() {
  return trace_packets<4, 4, RTCRayHit16>(setup().mesh_scene->get(),
      [](int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit16* p) { rtcIntersect16(v, s, c, p); });
}

// Collects each benchmark's Mrays/s for the summary, and prints as usual.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  explicit SummaryReporter(Results& r) : results_(r) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      const auto it = run.counters.find("Mrays/s");
      if (it != run.counters.end() && run.run_type == Run::RT_Iteration)
        results_[run.benchmark_name()] = it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }

 private:
  Results& results_;
};

}  // namespace

int main(int argc, char** argv) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, kThreads);
  Results results;
  const std::pair<const char*, long long (*)()> cases[] = {
      {"quadrics/embree_single", quadric_single}, {"quadrics/embree_packet8", quadric_p8},
      {"quadrics/embree_packet16", quadric_p16},  {"quadrics/kdtree", trace_kdtree},
      {"triangles/embree_single", mesh_single},   {"triangles/embree_packet16", mesh_p16}};
  for (const auto& [name, fn] : cases) {
    benchmark::RegisterBenchmark(name, [&results, name = std::string(name), fn](benchmark::State& st) {
      run(st, results, name, fn);
    })->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
  }
  benchmark::Initialize(&argc, argv);
  SummaryReporter reporter(results);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  // Registered names gain suffixes ("/min_time:1.000/real_time"); take the best match.
  auto get = [&](const char* k) {
    double best = 0.0;
    for (const auto& [name, v] : results)
      if (name.rfind(k, 0) == 0) best = std::max(best, v);
    return best;
  };
  const double packets = std::max(get("quadrics/embree_packet8"), get("quadrics/embree_packet16"));
  const double mesh = std::max(get("triangles/embree_single"), get("triangles/embree_packet16"));
  const double kd = get("quadrics/kdtree");
  if (packets > 0 && mesh > 0 && kd > 0)
    std::printf("summary: quadric packets %.2f Mrays/s = %.2fx triangles (floor 0.75), %.2fx kD-tree "
                "(floor 4)\n", packets, packets / mesh, packets / kd);
  benchmark::Shutdown();
  return 0;
}
