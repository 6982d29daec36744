// An existing Embree scene (a triangle ground plane) gains a quadric model from a .qsm file;
// a few rays are traced and their hits printed.
// Usage: quadrics_example MODEL.qsm [ERROR_LEVEL]
#include <embree3/rtcore.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>

#include "embree_quadrics/embree_quadrics.hpp"

int main(int argc, char** argv) try {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s MODEL.qsm [ERROR_LEVEL]\n", argv[0]);
    return 2;
  }
  embree_quadrics::Device device("threads=1");
  RTCScene scene = rtcNewScene(device.get());

  // The application's own geometry: a large ground quad at y = 0.
  RTCGeometry ground = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(ground, RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4));
  const float corners[12] = {-100, 0, -100, 100, 0, -100, 100, 0, 100, -100, 0, 100};
  for (int i = 0; i < 12; ++i) v[i] = corners[i];
  auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      ground, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 2));
  const unsigned tris[6] = {0, 2, 1, 0, 3, 2};
  for (int i = 0; i < 6; ++i) t[i] = tris[i];
  rtcCommitGeometry(ground);
  const unsigned ground_id = rtcAttachGeometry(scene, ground);
  rtcReleaseGeometry(ground);

  // The quadric model joins the scene (it must outlive the scene's use).
  std::optional<double> level;
  if (argc > 2) level = std::atof(argv[2]);
  embree_quadrics::QuadricGeometry model(device.get(), argv[1], level);
  const unsigned model_id = model.attach(scene);
  rtcCommitScene(scene);
  device.check();

  // Rays from above the model's box, down through its center and a few offsets.
  const quadrics::Box3 box = model.bounds();
  std::printf("model: %zu cells, box (%g %g %g) - (%g %g %g)\n", model.cells().size(), box.lo[0],
              box.lo[1], box.lo[2], box.hi[0], box.hi[1], box.hi[2]);
  for (int i = -2; i <= 2; ++i) {
    RTCRayHit rh{};
    rh.ray.org_x = float(box.center(0) + 0.2 * i * box.extent(0));
    rh.ray.org_y = float(box.hi[1] + box.diagonal());
    rh.ray.org_z = float(box.center(2));
    rh.ray.dir_y = -1;
    rh.ray.tfar = 1e30f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcIntersect1(scene, &context, &rh);
    const char* what = rh.hit.geomID == model_id    ? "model"
                       : rh.hit.geomID == ground_id ? "ground"
                                                    : "nothing";
    std::printf("ray %+d: %s t=%g prim=%u Ng=(%.3f %.3f %.3f)\n", i, what, rh.ray.tfar,
                rh.hit.primID, rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  }
  device.check();
  rtcReleaseScene(scene);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "quadrics_example: %s\n", e.what());
  return 1;
}
