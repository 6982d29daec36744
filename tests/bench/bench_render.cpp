// Render throughput, 1024x1024, 2 threads (TBB over 16x16 tiles), on a reconstructed model:
//  - primary rays: Embree quadrics (the blended surface) with single rays and 8/16-wide packets,
//    the same cells clipped (--no-blend, the thesis's surface) with 16-wide packets, the kD-tree
//    reference tracer, and the same view as Embree triangles on the ground-truth mesh and on the
//    mesh exported from the model (quadrics::mesh::polygonize_model at the CLI's default
//    resolution);
//  - shadow rays toward a directional light from every primary hit (each geometry its own), with
//    rtcOccluded16 / rtcOccluded1 and the kD-tree tracer's any-hit query;
//  - the memory each render geometry takes (application buffers plus Embree's BVH).
// All in one run, so the ratios in the summary compare like with like. The model is
// reconstructed here (bunny00, 1M samples, error 0.001) unless QUADRICS_BENCH_MODEL names a
// .qsm file; QUADRICS_BENCH_MESH names its ground-truth mesh (default bunny00.off).
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range2d.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "embree_quadrics/embree_quadrics.hpp"
#include "io/triangle_mesh.hpp"
#include "mesh/polygonize.hpp"
#include "mesh/sampler.hpp"
#include "quadric_core/cell_set.hpp"
#include "quadric_core/intersect_packet.hpp"
#include "quadric_core/kdtree_tracer.hpp"
#include "quadric_core/model.hpp"
#include "reconstruct/reconstruct.hpp"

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

// Bytes Embree holds (the BVH, and any buffer it allocates), from its memory monitor.
struct EmbreeBytes {
  std::atomic<long long> current{0};
  static bool monitor(void* self, ssize_t bytes, bool /*post*/) {
    static_cast<EmbreeBytes*>(self)->current += bytes;
    return true;
  }
};

// One geometry to trace: its scene, the memory it takes, and where its primary rays hit.
struct Target {
  std::unique_ptr<embree_quadrics::Scene> scene;
  double app_bytes = 0, bvh_bytes = 0;  // geometry buffers the application keeps; Embree's
  std::vector<float> hit_t;             // per pixel, row-major: primary hit t, or -1
  long long shadow_rays = 0;            // pixels with a primary hit
};

struct Setup {
  EmbreeBytes embree_bytes;
  embree_quadrics::Device device{"threads=2"};
  quadrics::core::Model model;
  quadrics::io::TriangleMesh truth_mesh, export_mesh;
  std::unique_ptr<embree_quadrics::QuadricGeometry> geometry, clipped_geometry;
  Target quadrics, clipped, truth, exported;
  std::unique_ptr<quadrics::core::KdTreeTracer> tracer;
  std::unique_ptr<Camera> camera;
  float light[3] = {0.4f, 0.8f, 0.45f};  // toward the directional light, unit length
  float shadow_tnear = 0;                // 1e-4 of the diagonal: past the surface itself
};

Setup& setup();

// Builds a scene of one triangle mesh (shared vertex buffer: `mesh` outlives the scene).
void attach_mesh(Setup& s, Target& target, const quadrics::io::TriangleMesh& mesh) {
  const long long before = s.embree_bytes.current;
  target.scene = std::make_unique<embree_quadrics::Scene>(s.device.get());
  RTCGeometry g = rtcNewGeometry(s.device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, mesh.vertices.data(),
                             0, 3 * sizeof(float), mesh.vertices.size());
  rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, mesh.triangles.data(),
                             0, 3 * sizeof(unsigned), mesh.triangles.size());
  rtcCommitGeometry(g);
  rtcAttachGeometry(target.scene->get(), g);
  rtcReleaseGeometry(g);
  target.scene->commit();
  target.bvh_bytes = double(s.embree_bytes.current - before);
  target.app_bytes = double(mesh.vertices.size() * sizeof(mesh.vertices[0]) +
                            mesh.triangles.size() * sizeof(mesh.triangles[0]));
}

// Built once, in place: the device's memory monitor points into it.
Setup& setup() {
  static const std::unique_ptr<Setup> instance = [] {
    auto owned = std::make_unique<Setup>();
    Setup& s = *owned;
    rtcSetDeviceMemoryMonitorFunction(s.device.get(), &EmbreeBytes::monitor, &s.embree_bytes);
    const std::string data = QUADRICS_DATA_DIR;
    const char* mesh_path = std::getenv("QUADRICS_BENCH_MESH");
    s.truth_mesh = quadrics::io::read_mesh(mesh_path ? mesh_path : data + "/meshes/bunny00.off");
    if (const char* path = std::getenv("QUADRICS_BENCH_MODEL")) {
      s.model = quadrics::core::load_model(path);
    } else {
      quadrics::mesh::SampleOptions so;
      so.count = 1'000'000;
      quadrics::core::ReconstructOptions ro;
      ro.error = 0.001;
      s.model =
          quadrics::reconstruction::reconstruct(quadrics::mesh::sample_mesh(s.truth_mesh, so), ro);
    }
    const long long before = s.embree_bytes.current;
    s.geometry = std::make_unique<embree_quadrics::QuadricGeometry>(s.device.get(), s.model,
                                                                    s.model.options.error);
    s.quadrics.scene = std::make_unique<embree_quadrics::Scene>(s.device.get());
    s.geometry->attach(s.quadrics.scene->get());
    s.quadrics.scene->commit();
    s.quadrics.bvh_bytes = double(s.embree_bytes.current - before);
    s.quadrics.app_bytes =
        double(s.geometry->memory_bytes() + s.geometry->cell_set()->memory_bytes());
    s.tracer = std::make_unique<quadrics::core::KdTreeTracer>(s.model, s.model.options.error);
    const long long before_clipped = s.embree_bytes.current;
    s.clipped_geometry = std::make_unique<embree_quadrics::QuadricGeometry>(
        s.device.get(), quadrics::core::CellSet::cut(s.model, s.model.options.error, false));
    s.clipped.scene = std::make_unique<embree_quadrics::Scene>(s.device.get());
    s.clipped_geometry->attach(s.clipped.scene->get());
    s.clipped.scene->commit();
    s.clipped.bvh_bytes = double(s.embree_bytes.current - before_clipped);
    s.clipped.app_bytes =
        double(s.clipped_geometry->memory_bytes() + s.clipped_geometry->cell_set()->memory_bytes());

    s.export_mesh = quadrics::mesh::polygonize_model(s.model, s.model.options.error);
    attach_mesh(s, s.truth, s.truth_mesh);
    attach_mesh(s, s.exported, s.export_mesh);
    s.device.check();
    s.camera = std::make_unique<Camera>(s.geometry->bounds());
    s.shadow_tnear = float(1e-4 * s.geometry->bounds().diagonal());
    std::fprintf(stderr,
                 "bench_render: %zu quadric cells (packet kernel %s), %zu ground-truth "
                 "triangles, %zu exported triangles\n",
                 s.geometry->cells().size(), quadrics::core::best_packet_kernel().name,
                 s.truth_mesh.triangles.size(), s.export_mesh.triangles.size());
    return owned;
  }();
  return *instance;
}

// Runs `tile(x0, y0, x1, y1)` over all 16x16 tiles on kThreads threads; returns the sum.
template <typename TileFn>
long long over_tiles(TileFn tile) {
  std::atomic<long long> hits{0};
  tbb::parallel_for(
      tbb::blocked_range2d<int>(0, kWidth, kTile, 0, kWidth, kTile),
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

// Pixel (x, y)'s ray: the primary ray from the eye, or (shadow) the ray from its primary hit in
// `target` toward the light. Returns false when a shadow ray has no origin (the primary missed).
struct PixelRay {
  float org[3], dir[3], tnear;
};
bool pixel_ray(const Target* shadow_of, int x, int y, PixelRay& r) {
  const Setup& s = setup();
  float d[3];
  s.camera->dir(x, y, d);
  if (shadow_of == nullptr) {
    for (int a = 0; a < 3; ++a) r.org[a] = s.camera->eye[a], r.dir[a] = d[a];
    r.tnear = 0;
    return true;
  }
  const float t = shadow_of->hit_t[std::size_t(y) * kWidth + x];
  if (t < 0) return false;
  for (int a = 0; a < 3; ++a) r.org[a] = s.camera->eye[a] + t * d[a], r.dir[a] = s.light[a];
  r.tnear = s.shadow_tnear;
  return true;
}

// Single rays; primary rays record their hits in `record` when given. Returns the hits.
long long trace_single(RTCScene scene, const Target* shadow_of, Target* record = nullptr) {
  return over_tiles([&](int x0, int y0, int x1, int y1) {
    long long h = 0;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        PixelRay pr;
        if (!pixel_ray(shadow_of, x, y, pr)) continue;
        RTCRayHit rh;
        rh.ray.org_x = pr.org[0], rh.ray.org_y = pr.org[1], rh.ray.org_z = pr.org[2];
        rh.ray.dir_x = pr.dir[0], rh.ray.dir_y = pr.dir[1], rh.ray.dir_z = pr.dir[2];
        rh.ray.tnear = pr.tnear, rh.ray.tfar = INFINITY, rh.ray.mask = ~0u, rh.ray.flags = 0;
        rh.ray.time = 0;
        if (shadow_of != nullptr) {
          rtcOccluded1(scene, &ctx, &rh.ray);
          h += rh.ray.tfar < 0;
          continue;
        }
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &ctx, &rh);
        const bool hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        if (record) record->hit_t[std::size_t(y) * kWidth + x] = hit ? rh.ray.tfar : -1.0f;
        h += hit;
      }
    return h;
  });
}

// Coherent packets of W = PW x PH pixels: rtcIntersect16 / rtcOccluded16 or the 8-wide ones.
template <int PW, int PH, typename RayHitW, typename Intersect, typename Occluded>
long long trace_packets(RTCScene scene, const Target* shadow_of, Intersect intersect,
                        Occluded occluded) {
  constexpr int W = PW * PH;
  return over_tiles([&](int x0, int y0, int x1, int y1) {
    long long h = 0;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (int py = y0; py < y1; py += PH)
      for (int px = x0; px < x1; px += PW) {
        alignas(64) RayHitW p;
        alignas(64) int valid[W];
        bool any = false;
        for (int i = 0; i < W; ++i) {
          const int x = px + i % PW, y = py + i / PW;
          PixelRay pr{};
          valid[i] = x < x1 && y < y1 && pixel_ray(shadow_of, x, y, pr) ? -1 : 0;
          any |= valid[i] != 0;
          p.ray.org_x[i] = pr.org[0], p.ray.org_y[i] = pr.org[1], p.ray.org_z[i] = pr.org[2];
          p.ray.dir_x[i] = pr.dir[0], p.ray.dir_y[i] = pr.dir[1], p.ray.dir_z[i] = pr.dir[2];
          p.ray.tnear[i] = pr.tnear, p.ray.tfar[i] = INFINITY, p.ray.mask[i] = ~0u;
          p.ray.flags[i] = 0, p.ray.time[i] = 0;
          p.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        }
        if (!any) continue;
        if (shadow_of != nullptr) {
          occluded(valid, scene, &ctx, &p.ray);
          for (int i = 0; i < W; ++i) h += valid[i] && p.ray.tfar[i] < 0;
        } else {
          intersect(valid, scene, &ctx, &p);
          for (int i = 0; i < W; ++i) h += valid[i] && p.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
        }
      }
    return h;
  });
}

long long trace_p8(RTCScene scene, const Target* shadow_of) {
  return trace_packets<4, 2, RTCRayHit8>(
      scene, shadow_of,
      [](int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit8* p) { rtcIntersect8(v, s, c, p); },
      [](int* v, RTCScene s, RTCIntersectContext* c, RTCRay8* r) { rtcOccluded8(v, s, c, r); });
}

long long trace_p16(RTCScene scene, const Target* shadow_of) {
  return trace_packets<4, 4, RTCRayHit16>(
      scene, shadow_of,
      [](int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit16* p) {
        rtcIntersect16(v, s, c, p);
      },
      [](int* v, RTCScene s, RTCIntersectContext* c, RTCRay16* r) { rtcOccluded16(v, s, c, r); });
}

long long trace_kdtree(const Target* shadow_of) {
  const quadrics::core::KdTreeTracer& tracer = *setup().tracer;
  return over_tiles([&](int x0, int y0, int x1, int y1) {
    long long h = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        PixelRay pr;
        if (!pixel_ray(shadow_of, x, y, pr)) continue;
        const quadrics::Ray ray{{pr.org[0], pr.org[1], pr.org[2]},
                                {pr.dir[0], pr.dir[1], pr.dir[2]}};
        h += shadow_of ? tracer.occluded(ray, pr.tnear, INFINITY)
                       : tracer.intersect(ray, pr.tnear, INFINITY).has_value();
      }
    return h;
  });
}

// Each geometry's primary hits, the origins of its shadow rays.
void record_primary_hits() {
  Setup& s = setup();
  for (Target* t : {&s.quadrics, &s.clipped, &s.truth, &s.exported}) {
    if (!t->hit_t.empty()) continue;
    t->hit_t.assign(std::size_t(kWidth) * kWidth, -1.0f);
    t->shadow_rays = trace_single(t->scene->get(), nullptr, t);
  }
}

using Results = std::map<std::string, double>;  // benchmark name -> Mrays/s

struct Case {
  const char* name;
  long long (*trace)(const Target* shadow_of);  // shadow_of: null for primary rays
  Target Setup::*target;                        // the geometry traced
  bool shadow;
};

long long q_single(const Target* t) { return trace_single(setup().quadrics.scene->get(), t); }
long long q_p8(const Target* t) { return trace_p8(setup().quadrics.scene->get(), t); }
long long q_p16(const Target* t) { return trace_p16(setup().quadrics.scene->get(), t); }
long long clipped_p16(const Target* t) { return trace_p16(setup().clipped.scene->get(), t); }
long long kdtree(const Target* t) { return trace_kdtree(t); }
long long truth_single(const Target* t) { return trace_single(setup().truth.scene->get(), t); }
long long truth_p16(const Target* t) { return trace_p16(setup().truth.scene->get(), t); }
long long export_single(const Target* t) { return trace_single(setup().exported.scene->get(), t); }
long long export_p16(const Target* t) { return trace_p16(setup().exported.scene->get(), t); }

void run(benchmark::State& state, const Case& c) {
  Setup& s = setup();
  record_primary_hits();
  const Target* shadow_of = c.shadow ? &(s.*c.target) : nullptr;
  long long hits = 0;
  for (auto _ : state) hits = c.trace(shadow_of);
  const double rays = c.shadow ? double((s.*c.target).shadow_rays) : double(kWidth) * kWidth;
  state.counters["Mrays/s"] =
      benchmark::Counter(rays * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["hit%"] = 100.0 * double(hits) / rays;
}

// Collects each benchmark's Mrays/s for the summary (the median when repeated), and prints as
// usual.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  explicit SummaryReporter(Results& r) : results_(r) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      const auto it = run.counters.find("Mrays/s");
      if (it == run.counters.end()) continue;
      if (run.run_type == Run::RT_Iteration || run.aggregate_name == "median")
        results_[run.run_name.function_name] = it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }

 private:
  Results& results_;
};

void print_summary(const Results& r) {
  auto get = [&](const char* k) {
    const auto it = r.find(k);
    return it == r.end() ? 0.0 : it->second;
  };
  for (const char* kind : {"primary", "shadow"}) {
    const std::string k = kind;
    const double packets = std::max(get((k + "/quadrics/embree_packet8").c_str()),
                                    get((k + "/quadrics/embree_packet16").c_str()));
    const double truth = std::max(get((k + "/truth_mesh/embree_single").c_str()),
                                  get((k + "/truth_mesh/embree_packet16").c_str()));
    const double exported = std::max(get((k + "/exported_mesh/embree_single").c_str()),
                                     get((k + "/exported_mesh/embree_packet16").c_str()));
    const double kd = get((k + "/quadrics/kdtree").c_str());
    const double clipped = get((k + "/clipped/embree_packet16").c_str());
    if (packets > 0 && truth > 0 && exported > 0 && kd > 0 && clipped > 0)
      std::printf(
          "summary: %s rays: blended quadric packets %.2f Mrays/s = %.2fx ground-truth "
          "triangles, %.2fx exported triangles, %.2fx kD-tree, %.2fx clipped quadric packets "
          "(%.2f Mrays/s = %.2fx ground-truth triangles)\n",
          kind, packets, packets / truth, packets / exported, packets / kd, packets / clipped,
          clipped, clipped / truth);
  }
  const Setup& s = setup();
  for (const auto& [name, t] : {std::pair<const char*, const Target*>{"quadric cells", &s.quadrics},
                                {"clipped quadric cells", &s.clipped},
                                {"ground-truth mesh", &s.truth},
                                {"exported mesh", &s.exported}})
    std::printf("memory: %s: %.2f MB (geometry %.2f MB + Embree %.2f MB)\n", name,
                (t->app_bytes + t->bvh_bytes) / 1048576.0, t->app_bytes / 1048576.0,
                t->bvh_bytes / 1048576.0);
}

}  // namespace

int main(int argc, char** argv) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, kThreads);
  static const Case cases[] = {
      {"primary/quadrics/embree_single", q_single, &Setup::quadrics, false},
      {"primary/quadrics/embree_packet8", q_p8, &Setup::quadrics, false},
      {"primary/quadrics/embree_packet16", q_p16, &Setup::quadrics, false},
      {"primary/quadrics/kdtree", kdtree, &Setup::quadrics, false},
      {"primary/clipped/embree_packet16", clipped_p16, &Setup::clipped, false},
      {"primary/truth_mesh/embree_single", truth_single, &Setup::truth, false},
      {"primary/truth_mesh/embree_packet16", truth_p16, &Setup::truth, false},
      {"primary/exported_mesh/embree_single", export_single, &Setup::exported, false},
      {"primary/exported_mesh/embree_packet16", export_p16, &Setup::exported, false},
      {"shadow/quadrics/embree_single", q_single, &Setup::quadrics, true},
      {"shadow/quadrics/embree_packet16", q_p16, &Setup::quadrics, true},
      {"shadow/quadrics/kdtree", kdtree, &Setup::quadrics, true},
      {"shadow/clipped/embree_packet16", clipped_p16, &Setup::clipped, true},
      {"shadow/truth_mesh/embree_packet16", truth_p16, &Setup::truth, true},
      {"shadow/exported_mesh/embree_packet16", export_p16, &Setup::exported, true}};
  for (const Case& c : cases)
    benchmark::RegisterBenchmark(c.name, [&c](benchmark::State& st) { run(st, c); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->MinTime(1.0);
  benchmark::Initialize(&argc, argv);
  Results results;
  SummaryReporter reporter(results);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  print_summary(results);
  benchmark::Shutdown();
  return 0;
}
