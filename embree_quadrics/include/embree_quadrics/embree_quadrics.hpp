#pragma once
/// @file embree_quadrics.hpp
/// embree_quadrics: clipped-quadric models as Embree 3 user geometry.
///
/// Any Embree 3 application can add a reconstructed model (a `.qsm` file, or a span of leaf
/// cells) to its own scene:
/// @code
///   embree_quadrics::Device device;                        // or wrap nothing: see QuadricGeometry
///   RTCScene scene = rtcNewScene(device.get());
///   embree_quadrics::QuadricGeometry bunny(device.get(), "bunny.qsm", 0.001);
///   bunny.attach(scene);                                   // returns the geomID
///   rtcCommitScene(scene);
///   device.check();                                        // Embree errors -> exceptions
/// @endcode
/// The caller keeps full control of its device, scenes, scene flags and build quality; this
/// library only creates and owns one `RTC_GEOMETRY_TYPE_USER` geometry per model.
///
/// Hits reported by the geometry (RTCHit fields):
/// - `geomID`: the ID under which the geometry is attached to the scene being traced;
/// The surface traced is the CellSet's: by default the continuous blend of the cells' quadrics
/// (quadrics::core::Blend; closed, filler cells for the empty leaves), or each cell's quadric
/// clipped to its box (a CellSet made with blend = false).
///
/// - `primID`: index of the cell in QuadricGeometry::cells() (fitted cells, then fillers);
/// - `Ng`: the unit-length gradient of the implicit function (the blend's f, or the cell's F) at
/// the hit, in the
///   geometry's object space (the model's input coordinates; like Embree's own geometries, not
///   transformed by instances and not flipped toward the ray). F < 0 is the model's inside when
///   the reconstruction oriented its normals, so Ng is then the outward normal;
/// - `u`, `v`: the hit's position inside the cell's box, each in [0, 1]: the two box
///   coordinates across the axis of the gradient's largest component (quadrics::core::QuadricHit);
/// - `instID[0]`: copied from the intersection context (RTC_INVALID_GEOMETRY_ID outside
///   instances), so the geometry works inside `RTC_GEOMETRY_TYPE_INSTANCE` scenes;
/// - `tfar`: the hit distance, in units of the ray direction (t is the same in input and
///   normalized coordinates because the model transform is a uniform scale plus offset).
///
/// Every candidate hit goes through rtcFilterIntersection / rtcFilterOcclusion, so a filter
/// function (set on the geometry with rtcSetGeometryIntersectFilterFunction, or on the
/// intersection context) can reject it; the callback then tries the cell's other root and the
/// traversal continues to the next surface. Ray masks are tested by the callbacks themselves
/// against the mask given to QuadricGeometry::set_mask (default 0xFFFFFFFF), so they work even
/// when Embree was built without EMBREE_RAY_MASK. Single rays, packets of 4, 8 and 16 and ray
/// streams all run the same double-precision kernel per lane and give bit-identical hits.
#include <embree3/rtcore.h>

#include <cstddef>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "quadric_core/cell_set.hpp"
#include "quadric_core/model.hpp"
#include "quadric_core/vecmath.hpp"

namespace embree_quadrics {

/// Owns an RTCDevice (RAII, move-only). Errors that Embree reports through
/// rtcSetDeviceErrorFunction are recorded (never thrown from inside Embree's C callbacks) and
/// rethrown as std::runtime_error by check().
class Device {
 public:
  /// Creates a device with an Embree configuration string (e.g. "threads=2,verbose=1").
  /// Throws std::runtime_error with Embree's message if the device cannot be created.
  explicit Device(const std::string& config = "");
  ~Device();
  Device(Device&& other) noexcept;
  Device& operator=(Device&& other) noexcept;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  /// The raw handle, for every other Embree call. Valid while this Device lives.
  RTCDevice get() const { return device_; }

  /// Throws std::runtime_error ("Embree error <code name>: <message>", every error recorded
  /// since the last check, oldest first) if Embree reported any error, and clears the record.
  /// Also picks up an error only visible through rtcGetDeviceError.
  void check() const;

 private:
  /// Errors recorded by the error callback; heap-allocated so its address (the callback's user
  /// pointer) survives moves of the Device. Embree may report from any thread: guarded.
  struct ErrorLog {
    std::mutex mutex;
    std::vector<std::string> messages;
  };
  static void record_error(void* log, RTCError code, const char* message);

  std::unique_ptr<ErrorLog> errors_;
  RTCDevice device_ = nullptr;
};

/// Owns an RTCScene (RAII, move-only): a convenience for applications and tests; any
/// RTCScene works with QuadricGeometry.
class Scene {
 public:
  explicit Scene(RTCDevice device, RTCSceneFlags flags = RTC_SCENE_FLAG_NONE,
                 RTCBuildQuality quality = RTC_BUILD_QUALITY_MEDIUM);
  ~Scene();
  Scene(Scene&& other) noexcept;
  Scene& operator=(Scene&& other) noexcept;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  RTCScene get() const { return scene_; }
  void commit() { rtcCommitScene(scene_); }

 private:
  RTCScene scene_ = nullptr;
};

/// The data the callbacks read (internal; exposed only so the type is complete). Lives on the
/// heap at a fixed address for the whole life of its QuadricGeometry.
struct GeometryData;

/// A clipped-quadric model as one RTC_GEOMETRY_TYPE_USER geometry: one primitive per cell of
/// its CellSet (each reports the surface's hits inside its box), placed in the model's input
/// coordinates (input = normalized * scale + offset, quadrics::core::ModelTransform).
///
/// Lifetimes: the callbacks read the cells of a quadrics::core::CellSet, which the geometry shares
/// (std::shared_ptr: the application's own cells, never copied, when it passes a CellSet; a
/// set made by the constructor from a span, Model or file otherwise), and the geometry owns one
/// reference to its RTCGeometry. Embree keeps the RTCGeometry alive while a scene holds it,
/// but the callbacks read this object's data, so the QuadricGeometry must outlive every scene
/// it is attached to (release those scenes, or detach it and recommit them, before destroying
/// it). Moving a QuadricGeometry keeps its data at the same address, so moves are safe even
/// while attached.
///
/// Thread safety: after construction the object is immutable (except set_mask, which must not
/// race with traversal); any number of threads may trace rays through it.
class QuadricGeometry {
 public:
  /// Shares `cells` (primID i is cells[i]; nothing is copied), creates and commits the
  /// geometry on `device`. Throws std::runtime_error on invalid input (an empty set is
  /// allowed: the geometry then has zero primitives) or Embree errors.
  QuadricGeometry(RTCDevice device, std::shared_ptr<const quadrics::core::CellSet> cells);
  /// The same, placed by `placement` instead of the set's own transform: object space =
  /// normalized * placement.scale() + placement.offset(). For an application whose scene is far
  /// from the model's input coordinates in scale or position (Embree's float rays and bounds
  /// lose precision, and refuse magnitudes beyond about 1.8e18): the quadrics renderer places a
  /// model in its normalized render frame, or instances the model's own normalized frame
  /// (ModelTransform()). Hits, t and Ng are then those of the placed geometry.
  QuadricGeometry(RTCDevice device, std::shared_ptr<const quadrics::core::CellSet> cells,
                  const quadrics::core::ModelTransform& placement);
  /// Copies the non-empty cells into a new CellSet (primID i is the i-th non-empty cell).
  QuadricGeometry(RTCDevice device, std::span<const quadrics::core::LeafCell> cells,
                  const quadrics::core::ModelTransform& transform);
  /// The model cut at `error_level` (a fraction of the model's diagonal, see
  /// quadrics::core::Model::cells), or its finest leaves when no level is given; blended
  /// (quadrics::core::CellSet::cut; pass a CellSet made with blend = false for the clipped cells).
  QuadricGeometry(RTCDevice device, const quadrics::core::Model& model,
                  std::optional<double> error_level = std::nullopt);
  /// Loads a .qsm file (quadrics::core::load_model; its errors name the file) and cuts it as above.
  QuadricGeometry(RTCDevice device, const std::filesystem::path& qsm_path,
                  std::optional<double> error_level = std::nullopt);

  ~QuadricGeometry();
  QuadricGeometry(QuadricGeometry&& other) noexcept;
  QuadricGeometry& operator=(QuadricGeometry&& other) noexcept;
  QuadricGeometry(const QuadricGeometry&) = delete;
  QuadricGeometry& operator=(const QuadricGeometry&) = delete;

  /// The committed RTCGeometry (one reference owned by this object). Applications may set
  /// filter functions on it (then call rtcCommitGeometry); not its user data or callbacks.
  RTCGeometry get() const { return geometry_; }

  /// rtcAttachGeometry: returns the geomID in `scene`. The scene must be (re)committed.
  unsigned attach(RTCScene scene) const;
  /// rtcAttachGeometryByID.
  void attach(RTCScene scene, unsigned geom_id) const;

  /// Sets the geometry mask (rtcSetGeometryMask plus the callbacks' own test: a ray hits the
  /// model only if ray.mask & mask != 0) and recommits the geometry. Scenes holding it must be
  /// recommitted before tracing again.
  void set_mask(unsigned mask);
  unsigned mask() const;

  /// The cells, in the model's normalized frame; a hit's primID is its index here.
  std::span<const quadrics::core::LeafCell> cells() const;
  /// The user primitives Embree holds: one per cell of a clipped set; for a blended set, one
  /// per region of the blend where the surface may lie (quadrics::core::Blend::Region).
  std::size_t primitive_count() const;
  const std::shared_ptr<const quadrics::core::CellSet>& cell_set() const;
  /// The placement: the set's transform unless the constructor was given another.
  const quadrics::core::ModelTransform& transform() const;
  /// Bounds of the fitted cells in object space (the placement's coordinates; empty box when
  /// there are none).
  quadrics::Box3 bounds() const;
  /// Bytes of the geometry's own per-primitive arrays (the surface boxes the bounds callback
  /// reports, and a blended set's region of each). The shared cells, padded boxes and blend
  /// are counted by CellSet::memory_bytes(), and Embree's BVH by the device's memory monitor.
  std::size_t memory_bytes() const;

 private:
  void create(RTCDevice device);

  std::unique_ptr<GeometryData> data_;
  RTCGeometry geometry_ = nullptr;
};

}  // namespace embree_quadrics
