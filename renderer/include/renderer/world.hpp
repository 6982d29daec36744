#pragma once
// A scene with its geometry loaded: the shapes (prototypes) and where each is placed
// (surfaces). Tracer back ends (embree_tracer.hpp, kdtree_scene_tracer.hpp) are built from it.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "io/triangle_mesh.hpp"
#include "quadric_core/cell_set.hpp"
#include "quadric_core/model.hpp"
#include "renderer/camera.hpp"
#include "renderer/render_frame.hpp"
#include "renderer/scene_desc.hpp"

namespace quadrics::renderer {

// A loaded shape in its object space. Meshes and planes that are not instanced are baked into
// world space at load time (their surface's transform is then the identity).
struct Prototype {
  ShapeType type = ShapeType::Mesh;
  std::string path;  // JSON path of the object, for messages
  // Quadrics: the model (shared between objects naming the same file) and its cut, in primID
  // order, blended or clipped, shared with the tracers (one copy of the cells); the cut's leaf
  // boxes, mapped to input coordinates, bound the shape.
  std::shared_ptr<const core::Model> model;
  std::optional<double> error;
  std::shared_ptr<const core::CellSet> cells;
  // Mesh and plane: triangles and unit vertex normals (empty when the mesh is shaded flat).
  io::TriangleMesh mesh;
  // Sphere.
  Vec3 center{0, 0, 0};
  double radius = 1;
  Box3 bounds;         // object space
  bool baked = false;  // mesh or plane already moved to world space by its one surface
};

// One placement of a prototype in the world, with its material. Tracers report hits by the
// surface's index in World::surfaces; shading maps the hit's normal to world space through it.
struct Surface {
  std::uint32_t prototype = 0;
  MaterialDesc material;
  Affine to_world = Affine::Identity();
  Eigen::Matrix3d normal_to_world = Eigen::Matrix3d::Identity();  // inverse transpose
  Affine from_world = Affine::Identity();                         // inverse of to_world
  bool instanced = false;  // placed through an Embree instance (own object space)
  std::string path;        // JSON path of the object, for messages
};

// Everything a tracer is built from and the integrator shades. Immutable once loaded.
struct World {
  std::string name;  // the scene (or input) file, for messages
  std::vector<Prototype> prototypes;
  std::vector<Surface> surfaces;  // in scene order, planes (and the ground) last
  Box3 bounds;                    // of every surface except planes, in world space
  // World space to the render frame (render_frame.hpp), chosen from `bounds` by load_world:
  // tracers take their rays, and build their geometry, there. The identity for a World built
  // otherwise, unless its maker sets it (Similarity::normalizing(bounds)).
  Similarity render_from_world;
  std::size_t geometry_bytes = 0;  // cells and meshes held by the renderer
};

struct WorldOptions {
  std::optional<double> default_error;  // quadrics objects without their own "error"
  bool blend = true;                    // false: every quadrics object clipped (--no-blend)
  double blend_margin = core::Blend::kMarginFraction;  // --blend-margin
  bool ground = false;                                 // add a ground plane under the bounds
  Vec3 up{0, 1, 0};                                    // the ground's normal
};

// Files load_world has read, and the cuts it made of them, kept for later calls: `quadrics view`
// re-cuts its models at another error level without reading them again. A world loaded through
// a cache is the world load_world(scene, options) loads, value for value. Not thread-safe: one
// load_world at a time.
class FileCache {
 public:
  std::shared_ptr<const core::Model> model(const std::filesystem::path& file);
  std::shared_ptr<const io::TriangleMesh> mesh(const std::filesystem::path& file);
  // The model file's cut at `error`, blended or not, with the blend's margin.
  std::shared_ptr<const core::CellSet> cut(const std::filesystem::path& file,
                                           std::optional<double> error, bool blend, double margin);

 private:
  std::map<std::string, std::shared_ptr<const core::Model>> models_;
  std::map<std::string, std::shared_ptr<const io::TriangleMesh>> meshes_;
  std::map<std::tuple<std::string, std::optional<double>, bool, double>,
           std::shared_ptr<const core::CellSet>>
      cuts_;
};

// Loads every file of the scene (models and meshes once per file). Throws quadrics::Error naming
// the file or the object's JSON path.
World load_world(const SceneDesc& scene, const WorldOptions& options);
// The same, reading files and cutting models through `files` (read or cut there before: not
// again).
World load_world(const SceneDesc& scene, const WorldOptions& options, FileCache& files);

// Box3 of a file's geometry as the renderer places it (quadrics: the cut's leaf boxes; mesh:
// its vertices), for framing one input with another's bounds (`render --frame`).
Box3 file_bounds(const std::filesystem::path& file, std::optional<double> error);

}  // namespace quadrics::renderer
