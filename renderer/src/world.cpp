// Loading a scene's geometry: every file read once, quadrics cut into their CellSet, meshes given
// vertex normals, and each object's placements turned into surfaces.
//
// Meshes and planes that are not instanced are baked into world space: Embree then builds its
// top-level BVH over their triangles themselves, where an instance would give every ray a second
// BVH to enter. Quadrics cannot be baked (the plugin reads the model's shared cells in place, in
// the model's own frame), nor can spheres (a transformed sphere is an ellipsoid), so a quadrics
// or sphere surface with a transform other than the identity is traced through an Embree
// instance, like every `instances` placement.
#include "renderer/world.hpp"

#include <cfloat>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <tuple>

#include "util/error.hpp"
#include "util/text.hpp"

namespace quadrics::renderer {

namespace {

Box3 transformed(const Box3& b, const Affine& a) {
  Box3 out;
  if (b.is_empty()) return out;
  for (int i = 0; i < 8; ++i) out.extend(a * b.corner(i));
  return out;
}

Box3 mesh_bounds(const io::TriangleMesh& m) {
  Box3 b;
  for (const auto& v : m.vertices) b.extend(Vec3(v[0], v[1], v[2]));
  return b;
}

// Area-weighted vertex normals (the cross products' lengths are twice the areas).
void compute_vertex_normals(io::TriangleMesh& m) {
  std::vector<Vec3> n(m.vertices.size(), Vec3::Zero());
  auto vert = [&](std::uint32_t i) {
    return Vec3(m.vertices[i][0], m.vertices[i][1], m.vertices[i][2]);
  };
  for (const auto& t : m.triangles) {
    const Vec3 f = (vert(t[1]) - vert(t[0])).cross(vert(t[2]) - vert(t[0]));
    for (std::uint32_t i : t) n[i] += f;
  }
  m.normals.resize(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    const Vec3 u = n[i].norm() > 0 ? n[i].normalized() : Vec3::UnitY();
    m.normals[i] = {float(u.x()), float(u.y()), float(u.z())};
  }
}

// The mesh moved to world space by `a`: points by a, normals by its inverse transpose.
void bake(io::TriangleMesh& m, const Affine& a) {
  const Eigen::Matrix3d nm = a.linear().inverse().transpose();
  for (auto& v : m.vertices) {
    const Vec3 p = a * Vec3(v[0], v[1], v[2]);
    v = {float(p.x()), float(p.y()), float(p.z())};
  }
  for (auto& n : m.normals) {
    const Vec3 q = (nm * Vec3(n[0], n[1], n[2])).normalized();
    n = {float(q.x()), float(q.y()), float(q.z())};
  }
  // A mirroring transform reverses the winding; swapping two corners keeps Ng on the side of
  // the vertex normals.
  if (a.linear().determinant() < 0)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
}

// The square [-size/2, size/2]^2 of the plane y = 0, normal +y.
io::TriangleMesh plane_mesh(double size) {
  const float h = float(0.5 * size);
  io::TriangleMesh m;
  m.vertices = {{-h, 0, -h}, {h, 0, -h}, {h, 0, h}, {-h, 0, h}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}};  // counter-clockwise seen from +y
  return m;
}

// Placement of the ground: the plane y = 0 turned to `up` and moved to the bounds' lowest point.
Affine ground_transform(const Box3& b, const Vec3& up_in) {
  const Vec3 up = up_in.normalized();
  const Vec3 c = b.is_empty() ? Vec3(Vec3::Zero()) : Vec3(b.center());
  double lowest = c.dot(up);
  for (int i = 0; i < 8 && !b.is_empty(); ++i) lowest = std::min(lowest, b.corner(i).dot(up));
  Affine a = Affine::Identity();
  a.translate(c - (c.dot(up) - lowest) * up);
  a.rotate(Eigen::Quaterniond::FromTwoVectors(Vec3::UnitY(), up));
  return a;
}

// Exactly the identity (isApprox with precision 0 compares exactly).
bool is_identity(const Affine& a) { return a.matrix().isApprox(Eigen::Matrix4d::Identity(), 0); }

std::string shortest(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

// Where an error about object o is: the scene (or input) file, and the object's JSON path when the
// input is a scene file (a model or mesh rendered alone is named by the file once).
std::string where(const World& w, const ObjectDesc& o) {
  return o.path == w.name ? w.name : w.name + ": " + o.path;
}

// Turns objects into prototypes and surfaces, reading each file once (through the FileCache):
// objects naming the same .qsm share its Model, objects naming the same mesh copy it from one
// read.
class Loader {
 public:
  Loader(const WorldOptions& options, FileCache& files) : options_(options), files_(files) {}

  // Object o as one prototype and one surface per transform, extending the world's bounds and
  // its geometry bytes (12 per vertex, triangle and normal: three floats or three indices).
  void add(World& w, const ObjectDesc& o) {
    Prototype p;
    p.type = o.shape.type;
    p.path = o.path;
    const bool bakeable = (p.type == ShapeType::Mesh || p.type == ShapeType::Plane) && !o.instanced;
    load_shape(w, o, p);
    const auto index = std::uint32_t(w.prototypes.size());
    for (const Affine& t : o.transforms) {
      Surface s;
      s.prototype = index;
      s.material = o.material;
      s.path = o.path;
      s.instanced = o.instanced || (!bakeable && !is_identity(t));
      if (!bakeable) {
        s.to_world = t;
        s.normal_to_world = t.linear().inverse().transpose();
        s.from_world = t.inverse();
      }
      w.surfaces.push_back(s);
    }
    if (bakeable) {
      bake(p.mesh, o.transforms.front());
      p.baked = true;
      for (const auto& v : p.mesh.vertices)
        if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
          fail(where(w, o), std::string("its transform puts vertices ") + util::kNotAFiniteFloat);
    }
    if (p.type == ShapeType::Mesh || p.type == ShapeType::Plane) {
      p.bounds = mesh_bounds(p.mesh);
      w.geometry_bytes +=
          p.mesh.vertices.size() * 12 + p.mesh.triangles.size() * 12 + p.mesh.normals.size() * 12;
    }
    // Planes stay out of the bounds: they are sized from them, and would swamp the framing.
    if (p.type != ShapeType::Plane)
      for (const Affine& t : o.transforms)
        w.bounds.extend(transformed(p.bounds, p.baked ? Affine::Identity() : t));
    w.prototypes.push_back(std::move(p));
  }

  static double default_plane_size(const World& w) {
    return w.bounds.is_empty() ? 100.0 : 50.0 * w.bounds.size().stableNorm();
  }

 private:
  // The shape of o in its object space: a quadrics model cut at the object's error level (or the
  // default one), blended unless the object or the options say not, a mesh with vertex normals
  // unless shaded flat, a plane sized from the bounds so far, a sphere.
  void load_shape(World& w, const ObjectDesc& o, Prototype& p) {
    switch (p.type) {
      case ShapeType::Quadrics: {
        p.model = files_.model(o.shape.file);
        p.error = o.shape.error ? o.shape.error : options_.default_error;
        const bool blend = o.shape.blend && options_.blend;
        p.cells = files_.cut(o.shape.file, p.error, blend, options_.blend_margin);
        // Each cut counted once per world, however many objects share it.
        if (counted_.insert(p.cells.get()).second) w.geometry_bytes += p.cells->memory_bytes();
        p.bounds = p.cells->input_bounds();
        break;
      }
      case ShapeType::Mesh: {
        p.mesh = *files_.mesh(o.shape.file);
        if (p.mesh.triangles.empty()) fail(o.shape.file.string(), "mesh has no triangles");
        if (!o.shape.smooth)
          p.mesh.normals.clear();
        else if (p.mesh.normals.size() != p.mesh.vertices.size())
          compute_vertex_normals(p.mesh);
        break;
      }
      case ShapeType::Plane: {
        // A float square: its half side must be a normal float (its corners would otherwise be
        // infinite, or all one point), which bounds the scale of a scene with a default plane
        // or a ground to about 1e-36..1e36 (quadrics alone hold any double).
        const double size = o.shape.size ? *o.shape.size : default_plane_size(w);
        if (!(0.5 * size >= FLT_MIN && 0.5 * size <= FLT_MAX))
          fail(where(w, o), "a plane of side " + shortest(size) +
                                " is beyond float range (half its side must be within " +
                                shortest(double(FLT_MIN)) + " and " + shortest(double(FLT_MAX)) +
                                ")");
        p.mesh = plane_mesh(size);
        break;
      }
      case ShapeType::Sphere:
        p.center = o.shape.center;
        p.radius = o.shape.radius;
        p.bounds = Box3(p.center - Vec3::Constant(p.radius), p.center + Vec3::Constant(p.radius));
        break;
    }
  }

  const WorldOptions& options_;
  FileCache& files_;
  std::set<const core::CellSet*> counted_;  // cuts whose bytes geometry_bytes holds
};

}  // namespace

std::shared_ptr<const core::Model> FileCache::model(const std::filesystem::path& file) {
  auto& m = models_[file.string()];
  if (!m) m = std::make_shared<const core::Model>(core::load_model(file));
  return m;
}

std::shared_ptr<const io::TriangleMesh> FileCache::mesh(const std::filesystem::path& file) {
  auto& m = meshes_[file.string()];
  if (!m) m = std::make_shared<const io::TriangleMesh>(io::read_mesh(file));
  return m;
}

// A model file cut at one level, blended or not, is shared by every object naming the four (its
// cells and blend then exist once, however many objects use them).
std::shared_ptr<const core::CellSet> FileCache::cut(const std::filesystem::path& file,
                                                    std::optional<double> error, bool blend,
                                                    double margin) {
  auto& cells = cuts_[{file.string(), error, blend, margin}];
  if (!cells) cells = core::CellSet::cut(*model(file), error, blend, margin);
  return cells;
}

World load_world(const SceneDesc& scene, const WorldOptions& options) {
  FileCache files;
  return load_world(scene, options, files);
}

World load_world(const SceneDesc& scene, const WorldOptions& options, FileCache& files) {
  World w;
  w.name = scene.name;
  Loader loader(options, files);
  // Planes last: their default size follows the other objects' bounds. The ground (`--ground`,
  // named so in messages) is one more plane, under those bounds.
  for (const ObjectDesc& o : scene.objects)
    if (o.shape.type != ShapeType::Plane) loader.add(w, o);
  w.render_from_world = Similarity::normalizing(w.bounds);  // planes stay out of the bounds
  for (const ObjectDesc& o : scene.objects)
    if (o.shape.type == ShapeType::Plane) loader.add(w, o);
  if (options.ground) {
    ObjectDesc g;
    g.shape.type = ShapeType::Plane;
    g.path = "--ground";
    g.material.color = {0.75, 0.75, 0.75};
    g.material.specular = 0;
    g.transforms.push_back(ground_transform(w.bounds, options.up));
    loader.add(w, g);
  }
  return w;
}

Box3 file_bounds(const std::filesystem::path& file, std::optional<double> error) {
  if (util::lower_extension(file) == ".qsm")
    return core::CellSet::cut(core::load_model(file), error, /*blend=*/false)->input_bounds();
  return mesh_bounds(io::read_mesh(file));
}

}  // namespace quadrics::renderer
