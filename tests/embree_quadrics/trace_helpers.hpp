#pragma once
// Ray generation and Embree tracing helpers shared by the plugin tests: one list of scalar rays
// traced through every Embree entry point (1, 4, 8, 16, 1M) and the kD-tree tracer.
#include <embree3/rtcore.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "quadric_core/kdtree_tracer.hpp"
#include "quadric_core/vecmath.hpp"

namespace plugin_test {

struct TestRay {
  std::array<float, 3> org{0, 0, 0};
  std::array<float, 3> dir{0, 0, 1};
  float tnear = 0;
  float tfar = INFINITY;
  unsigned mask = 0xFFFFFFFFu;
};

// What a tracer reported for one ray (geomID RTC_INVALID_GEOMETRY_ID: miss).
struct TestHit {
  float t = INFINITY;
  unsigned geom = RTC_INVALID_GEOMETRY_ID, prim = RTC_INVALID_GEOMETRY_ID;
  unsigned inst = RTC_INVALID_GEOMETRY_ID;
  std::array<float, 3> ng{0, 0, 0};
  float u = 0, v = 0;
  bool hit() const { return geom != RTC_INVALID_GEOMETRY_ID; }
  bool operator==(const TestHit& o) const {  // bitwise, NaN-free by construction
    return std::memcmp(this, &o, sizeof(TestHit)) == 0;
  }
};

// A pinhole camera looking at the box center from `from_dir` at 1.6 diagonals, square image.
inline std::vector<TestRay> camera_rays(const quadrics::Box3& box, int width,
                                        std::array<double, 3> from_dir = {0.3, 0.45, 1.0},
                                        double fov_tan = 0.35) {
  const std::array<double, 3> c{box.center(0), box.center(1), box.center(2)};
  double len =
      std::sqrt(from_dir[0] * from_dir[0] + from_dir[1] * from_dir[1] + from_dir[2] * from_dir[2]);
  std::array<double, 3> w{-from_dir[0] / len, -from_dir[1] / len, -from_dir[2] / len};
  const double dist = 1.6 * box.diagonal();
  const std::array<double, 3> eye{c[0] - w[0] * dist, c[1] - w[1] * dist, c[2] - w[2] * dist};
  // u = normalize(w x up), v = u x w with up = +y.
  std::array<double, 3> u{-w[2], 0, w[0]};
  len = std::sqrt(u[0] * u[0] + u[2] * u[2]);
  u = {u[0] / len, 0, u[2] / len};
  const std::array<double, 3> v{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                                u[0] * w[1] - u[1] * w[0]};
  std::vector<TestRay> rays(std::size_t(width) * width);
  for (int y = 0; y < width; ++y)
    for (int x = 0; x < width; ++x) {
      const double sx = ((x + 0.5) / width * 2 - 1) * fov_tan;
      const double sy = (1 - (y + 0.5) / width * 2) * fov_tan;
      TestRay& r = rays[std::size_t(y) * width + x];
      for (int a = 0; a < 3; ++a) {
        r.org[a] = float(eye[a]);
        r.dir[a] = float(w[a] + sx * u[a] + sy * v[a]);
      }
    }
  return rays;
}

inline RTCRayHit to_rayhit(const TestRay& r) {
  RTCRayHit rh{};
  rh.ray.org_x = r.org[0], rh.ray.org_y = r.org[1], rh.ray.org_z = r.org[2];
  rh.ray.dir_x = r.dir[0], rh.ray.dir_y = r.dir[1], rh.ray.dir_z = r.dir[2];
  rh.ray.tnear = r.tnear, rh.ray.tfar = r.tfar, rh.ray.mask = r.mask;
  rh.hit.geomID = rh.hit.primID = rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

inline TestHit from_rayhit(const RTCRayHit& rh) {
  TestHit h;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
  h.t = rh.ray.tfar, h.geom = rh.hit.geomID, h.prim = rh.hit.primID, h.inst = rh.hit.instID[0];
  h.ng = {rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
  h.u = rh.hit.u, h.v = rh.hit.v;
  return h;
}

enum class Api { Single, Packet4, Packet8, Packet16, Stream };

// Packets of width W through rtcIntersect{W}, Embree's own SoA structs.
template <int W, typename RayHitW, typename Fn>
void trace_packets(RTCScene scene, const std::vector<TestRay>& rays, std::vector<TestHit>& out,
                   Fn intersect) {
  for (std::size_t base = 0; base < rays.size(); base += W) {
    alignas(64) RayHitW p{};
    alignas(64) int valid[W];
    for (int i = 0; i < W; ++i) {
      const std::size_t k = base + i;
      valid[i] = k < rays.size() ? -1 : 0;
      const RTCRayHit rh = k < rays.size() ? to_rayhit(rays[k]) : RTCRayHit{};
      p.ray.org_x[i] = rh.ray.org_x, p.ray.org_y[i] = rh.ray.org_y, p.ray.org_z[i] = rh.ray.org_z;
      p.ray.dir_x[i] = rh.ray.dir_x, p.ray.dir_y[i] = rh.ray.dir_y, p.ray.dir_z[i] = rh.ray.dir_z;
      p.ray.tnear[i] = rh.ray.tnear, p.ray.tfar[i] = rh.ray.tfar, p.ray.mask[i] = rh.ray.mask;
      p.ray.time[i] = 0, p.ray.id[i] = unsigned(i), p.ray.flags[i] = 0;
      p.hit.geomID[i] = p.hit.primID[i] = p.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    }
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    intersect(valid, scene, &ctx, &p);
    for (int i = 0; i < W && base + i < rays.size(); ++i) {
      TestHit& h = out[base + i];
      h = TestHit{};
      if (p.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
      h.t = p.ray.tfar[i], h.geom = p.hit.geomID[i], h.prim = p.hit.primID[i];
      h.inst = p.hit.instID[0][i];
      h.ng = {p.hit.Ng_x[i], p.hit.Ng_y[i], p.hit.Ng_z[i]};
      h.u = p.hit.u[i], h.v = p.hit.v[i];
    }
  }
}

inline std::vector<TestHit> trace_embree(RTCScene scene, const std::vector<TestRay>& rays,
                                         Api api) {
  std::vector<TestHit> out(rays.size());
  switch (api) {
    case Api::Single:
      for (std::size_t i = 0; i < rays.size(); ++i) {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        RTCRayHit rh = to_rayhit(rays[i]);
        rtcIntersect1(scene, &ctx, &rh);
        out[i] = from_rayhit(rh);
      }
      break;
    case Api::Packet4:
      trace_packets<4, RTCRayHit4>(scene, rays, out,
                                   [](int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit4* p) {
                                     rtcIntersect4(v, s, c, p);
                                   });
      break;
    case Api::Packet8:
      trace_packets<8, RTCRayHit8>(scene, rays, out,
                                   [](int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit8* p) {
                                     rtcIntersect8(v, s, c, p);
                                   });
      break;
    case Api::Packet16:
      trace_packets<16, RTCRayHit16>(
          scene, rays, out, [](int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit16* p) {
            rtcIntersect16(v, s, c, p);
          });
      break;
    case Api::Stream: {
      std::vector<RTCRayHit> stream(rays.size());
      for (std::size_t i = 0; i < rays.size(); ++i) stream[i] = to_rayhit(rays[i]);
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      rtcIntersect1M(scene, &ctx, stream.data(), unsigned(stream.size()), sizeof(RTCRayHit));
      for (std::size_t i = 0; i < rays.size(); ++i) out[i] = from_rayhit(stream[i]);
      break;
    }
  }
  return out;
}

// rtcOccluded through the chosen entry point; true = occluded.
inline std::vector<bool> occluded_embree(RTCScene scene, const std::vector<TestRay>& rays,
                                         Api api) {
  std::vector<bool> out(rays.size());
  auto fill = [&](auto& p, int W, std::size_t base, int* valid) {
    for (int i = 0; i < W; ++i) {
      const std::size_t k = base + i;
      valid[i] = k < rays.size() ? -1 : 0;
      const RTCRayHit rh = k < rays.size() ? to_rayhit(rays[k]) : RTCRayHit{};
      p.org_x[i] = rh.ray.org_x, p.org_y[i] = rh.ray.org_y, p.org_z[i] = rh.ray.org_z;
      p.dir_x[i] = rh.ray.dir_x, p.dir_y[i] = rh.ray.dir_y, p.dir_z[i] = rh.ray.dir_z;
      p.tnear[i] = rh.ray.tnear, p.tfar[i] = rh.ray.tfar, p.mask[i] = rh.ray.mask;
      p.time[i] = 0, p.id[i] = 0, p.flags[i] = 0;
    }
  };
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  for (std::size_t base = 0; base < rays.size();) {
    alignas(64) int valid[16];
    if (api == Api::Single) {
      RTCRay r = to_rayhit(rays[base]).ray;
      rtcOccluded1(scene, &ctx, &r);
      out[base] = r.tfar < 0;
      base += 1;
    } else if (api == Api::Packet4) {
      alignas(64) RTCRay4 p{};
      fill(p, 4, base, valid);
      rtcOccluded4(valid, scene, &ctx, &p);
      for (int i = 0; i < 4 && base + i < rays.size(); ++i) out[base + i] = p.tfar[i] < 0;
      base += 4;
    } else if (api == Api::Packet8) {
      alignas(64) RTCRay8 p{};
      fill(p, 8, base, valid);
      rtcOccluded8(valid, scene, &ctx, &p);
      for (int i = 0; i < 8 && base + i < rays.size(); ++i) out[base + i] = p.tfar[i] < 0;
      base += 8;
    } else {
      alignas(64) RTCRay16 p{};
      fill(p, 16, base, valid);
      rtcOccluded16(valid, scene, &ctx, &p);
      for (int i = 0; i < 16 && base + i < rays.size(); ++i) out[base + i] = p.tfar[i] < 0;
      base += 16;
    }
  }
  return out;
}

inline std::vector<std::optional<quadrics::core::TracerHit>> trace_kdtree(
    const quadrics::core::KdTreeTracer& tracer, const std::vector<TestRay>& rays) {
  std::vector<std::optional<quadrics::core::TracerHit>> out(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const TestRay& r = rays[i];
    quadrics::Ray ray{{r.org[0], r.org[1], r.org[2]}, {r.dir[0], r.dir[1], r.dir[2]}};
    out[i] = tracer.intersect(ray, r.tnear, r.tfar);
  }
  return out;
}

}  // namespace plugin_test
