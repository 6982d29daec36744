#pragma once
// The scene file format (scenes/*.json), as parsed values. Nothing here touches Embree or
// loads geometry: world.hpp turns a SceneDesc into surfaces.
#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "quadric_core/vecmath.hpp"

namespace quadrics::renderer {
using Affine = Eigen::Transform<double, 3, Eigen::Affine, Eigen::DontAlign>;

// Unset eye/look_at are filled in by framing the scene's bounds (camera.hpp).
struct CameraDesc {
  std::optional<Vec3> eye;
  std::optional<Vec3> look_at;
  Vec3 up{0, 1, 0};
  double fov = 40;  // vertical field of view, degrees
};

struct ImageDesc {
  int width = 800;
  int height = 600;
  int spp = 4;  // samples per pixel, stratified
  // Linear RGB behind the objects in PNG/JPEG output (EXR keeps alpha = coverage instead).
  Vec3 background{0.6, 0.6, 0.62};
};

enum class LightType { Directional, Point };

struct LightDesc {
  LightType type = LightType::Directional;
  Vec3 direction{-0.4, -1, -0.6};  // directional: the way the light travels
  Vec3 position{0, 0, 0};          // point light; irradiance falls off as intensity / r^2
  Vec3 color{1, 1, 1};
  double intensity = 1;
  bool shadows = true;
};

struct MaterialDesc {
  Vec3 color{0.8, 0.8, 0.8};  // linear diffuse albedo
  double specular = 0.25;     // Blinn-Phong highlight weight
  double shininess = 48;      // Blinn-Phong exponent
};

enum class ShapeType { Quadrics, Mesh, Plane, Sphere };
const char* to_string(ShapeType t);

struct ShapeDesc {
  ShapeType type = ShapeType::Mesh;
  std::filesystem::path file;   // quadrics, mesh (resolved against the scene's directory)
  std::optional<double> error;  // quadrics: error level to cut the hierarchy at
  bool smooth = true;           // mesh: interpolate vertex normals
  bool blend = true;            // quadrics: one continuous surface (core::Blend), or clipped
  Vec3 center{0, 0, 0};         // sphere
  double radius = 1;            // sphere
  std::optional<double> size;   // plane: side of the square (default: 50 x scene diagonal)
};

// One object of the file, or one `instances` entry: the shape placed once per transform
// (plain objects have exactly one transform). `path` is its JSON path, for messages.
struct ObjectDesc {
  ShapeDesc shape;
  MaterialDesc material;
  std::vector<Affine> transforms;
  bool instanced = false;  // `instances`: traced through Embree instancing
  std::string path;
};

struct AmbientOcclusionDesc {
  int samples = 0;                 // 0 = off
  std::optional<double> distance;  // default: 0.2 x scene diagonal
};

struct SceneDesc {
  std::string name;  // the file, for messages
  CameraDesc camera;
  ImageDesc image;
  std::vector<LightDesc> lights;  // empty: a default key light over the camera's shoulder
  double ambient = 0.15;
  AmbientOcclusionDesc ao;
  std::vector<ObjectDesc> objects;
};

// Parses scene JSON text. `name` prefixes every message ("scenes/x.json: objects[2].transform:
// expected 16 numbers, got 12"); relative file paths are resolved against `base_dir`. Unknown
// keys are errors. Throws quadrics::Error.
SceneDesc parse_scene(std::string_view text, const std::string& name,
                      const std::filesystem::path& base_dir);
// Reads and parses a scene file.
SceneDesc load_scene(const std::filesystem::path& file);
// A scene holding one file: `.qsm` as quadrics, `.off/.ply/.obj` as a mesh, `.json` as a scene.
SceneDesc scene_for_input(const std::filesystem::path& file);

}  // namespace quadrics::renderer
