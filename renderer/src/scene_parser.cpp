// Scene JSON parser: every value is checked where it is read, and every message carries the
// file and the JSON path of the offending value. Files named by the scene are resolved and
// checked to exist here, so a wrong path is reported at its JSON path, before anything loads.
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "renderer/sampling.hpp"
#include "renderer/scene_desc.hpp"
#include "util/error.hpp"
#include "util/memory.hpp"
#include "util/text.hpp"

namespace quadrics::renderer {

const char* to_string(ShapeType t) {
  switch (t) {
    case ShapeType::Quadrics:
      return "quadrics";
    case ShapeType::Mesh:
      return "mesh";
    case ShapeType::Plane:
      return "plane";
    case ShapeType::Sphere:
      return "sphere";
  }
  return "unknown";
}

namespace {

// What one placement of an instances grid costs (Embree instance, transforms, BVH leaf), as
// measured: about 1 GB a million.
constexpr double kBytesPerInstance = 1024;

using Json = nlohmann::json;

// What a value is, as messages say it: "expected a number, got a string".
const char* type_name(const Json& j) {
  switch (j.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::discarded:
      return "nothing";
    case Json::value_t::binary:
      return "binary data";
    default:
      return "a number";
  }
}

// One scene document: `name` (the file) opens every message, `base` resolves relative paths. The
// readers below take the value and its JSON path ("objects[2].transform"), check the value's
// type and range, and fail naming that path.
class Parser {
 public:
  Parser(std::string name, std::filesystem::path base)
      : name_(std::move(name)), base_(std::move(base)) {}

  // Throws "<file>: <path>: <problem>", or "<file>: <problem>" for the document itself.
  [[noreturn]] void fail(const std::string& path, const std::string& problem) const {
    quadrics::fail(path.empty() ? name_ : name_ + ": " + path, problem);
  }

  // Rejects keys outside `allowed` ("comment" is always allowed, as JSON has no comments).
  void check_object(const Json& j, const std::string& path,
                    std::initializer_list<const char*> allowed) const {
    if (!j.is_object()) fail(path, std::string("expected an object, got ") + type_name(j));
    std::set<std::string> ok(allowed.begin(), allowed.end());
    ok.insert("comment");
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!ok.count(it.key())) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        fail(join(path, it.key()), "unknown key (expected one of: " + list + ")");
      }
    }
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string index(const std::string& path, std::size_t i) {
    return path + "[" + std::to_string(i) + "]";
  }

  double number(const Json& j, const std::string& path) const {
    if (!j.is_number()) fail(path, std::string("expected a number, got ") + type_name(j));
    return j.get<double>();
  }
  double positive(const Json& j, const std::string& path) const {
    const double v = number(j, path);
    if (!(v > 0)) fail(path, "expected a positive number, got " + j.dump());
    return v;
  }
  double non_negative(const Json& j, const std::string& path) const {
    const double v = number(j, path);
    if (!(v >= 0)) fail(path, "expected a non-negative number, got " + j.dump());
    return v;
  }
  int integer(const Json& j, const std::string& path, int lo, int hi) const {
    if (!j.is_number_integer() && !j.is_number_unsigned())
      fail(path,
           std::string("expected an integer, got ") + (j.is_number() ? j.dump() : type_name(j)));
    const auto v = j.get<long long>();
    if (v < lo || v > hi)
      fail(path, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                     "], got " + std::to_string(v));
    return int(v);
  }
  bool boolean(const Json& j, const std::string& path) const {
    if (!j.is_boolean()) fail(path, std::string("expected true or false, got ") + type_name(j));
    return j.get<bool>();
  }
  std::string string(const Json& j, const std::string& path) const {
    if (!j.is_string()) fail(path, std::string("expected a string, got ") + type_name(j));
    return j.get<std::string>();
  }
  std::vector<double> numbers(const Json& j, const std::string& path, std::size_t count) const {
    if (!j.is_array())
      fail(path, "expected an array of " + std::to_string(count) + " numbers, got " + type_name(j));
    if (j.size() != count)
      fail(path, "expected " + std::to_string(count) + " numbers, got " + std::to_string(j.size()));
    std::vector<double> v;
    for (std::size_t i = 0; i < count; ++i) v.push_back(number(j[i], index(path, i)));
    return v;
  }
  Vec3 vec3(const Json& j, const std::string& path) const {
    const auto v = numbers(j, path, 3);
    return {v[0], v[1], v[2]};
  }
  Vec3 direction(const Json& j, const std::string& path) const {
    const Vec3 v = vec3(j, path);
    if (!(v.norm() > 0)) fail(path, "expected a non-zero direction");
    return v;
  }
  Vec3 color(const Json& j, const std::string& path) const {
    const Vec3 c = vec3(j, path);
    if (!(c.minCoeff() >= 0)) fail(path, "expected non-negative color components");
    return c;
  }
  // A file named by the scene, relative to the scene's directory unless absolute; it must exist.
  std::filesystem::path file(const Json& j, const std::string& path) const {
    const std::filesystem::path f = string(j, path);
    const std::filesystem::path resolved = f.is_absolute() ? f : base_ / f;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(resolved, ec))
      fail(path, "no such file '" + resolved.string() + "'");
    return resolved;
  }

  // 16 numbers, row-major, of an affine 4x4 matrix.
  Affine matrix(const Json& j, const std::string& path) const {
    const auto v = numbers(j, path, 16);
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = v[std::size_t(4 * r + c)];
    if (m(3, 0) != 0 || m(3, 1) != 0 || m(3, 2) != 0 || m(3, 3) != 1)
      fail(path, "not an affine matrix: the last row must be 0 0 0 1 (row-major)");
    Affine a;
    a.matrix() = m;
    return a;
  }

  // A transform is a 16-number row-major matrix, or {translate, rotate, scale} applied as
  // scale, then rotate (degrees about x, then y, then z), then translate; or {matrix}.
  Affine transform(const Json& j, const std::string& path) const {
    Affine a = Affine::Identity();
    if (j.is_array()) {
      a = matrix(j, path);
    } else {
      check_object(j, path, {"translate", "rotate", "scale", "matrix"});
      if (j.contains("matrix")) {
        if (j.size() > (j.contains("comment") ? 2u : 1u))
          fail(path, "\"matrix\" cannot be combined with translate, rotate or scale");
        a = matrix(j["matrix"], join(path, "matrix"));
      }
      if (j.contains("translate")) a.translate(vec3(j["translate"], join(path, "translate")));
      if (j.contains("rotate")) {
        const Vec3 r = vec3(j["rotate"], join(path, "rotate")) * (M_PI / 180);
        a.rotate(Eigen::AngleAxisd(r.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(r.y(), Vec3::UnitY()) *
                 Eigen::AngleAxisd(r.x(), Vec3::UnitX()));
      }
      if (j.contains("scale")) {
        const Json& s = j["scale"];
        const std::string sp = join(path, "scale");
        a.scale(s.is_array() ? vec3(s, sp) : Vec3::Constant(number(s, sp)));
      }
    }
    // Singular relative to the columns' lengths (|det| is at most their product), so a
    // transform that only scales, by 1e-20 or 1e20, is not called singular (the renderer traces
    // any scale in its render frame); one that flattens a direction, or overflows, is.
    Eigen::Matrix3d unit = a.linear();
    bool degenerate = false;
    for (int c = 0; c < 3; ++c) {
      const double length = unit.col(c).stableNorm();
      if (!(length > 0) || !std::isfinite(length))
        degenerate = true;
      else
        unit.col(c) /= length;
    }
    if (degenerate || !(std::abs(unit.determinant()) > 1e-12)) {
      char det[32];
      std::snprintf(det, sizeof det, "%g", a.linear().determinant());
      fail(path, std::string("singular transform (determinant ") + det + ")");
    }
    return a;
  }

  MaterialDesc material(const Json& j, const std::string& path) const {
    check_object(j, path, {"color", "specular", "shininess"});
    MaterialDesc m;
    if (j.contains("color")) m.color = color(j["color"], join(path, "color"));
    if (j.contains("specular")) m.specular = non_negative(j["specular"], join(path, "specular"));
    if (j.contains("shininess")) m.shininess = positive(j["shininess"], join(path, "shininess"));
    return m;
  }

  // An inline material, or the name of one in "materials" (parsed before the objects).
  MaterialDesc material_ref(const Json& j, const std::string& path) const {
    if (j.is_object()) return material(j, path);
    const std::string n = string(j, path);
    const auto it = materials_.find(n);
    if (it == materials_.end()) fail(path, "unknown material \"" + n + "\"");
    return it->second;
  }

  ShapeType shape_type(const Json& j, const std::string& path) const {
    const std::string t = string(j, path);
    if (t == "quadrics") return ShapeType::Quadrics;
    if (t == "mesh") return ShapeType::Mesh;
    if (t == "plane") return ShapeType::Plane;
    if (t == "sphere") return ShapeType::Sphere;
    fail(path,
         "unknown object type \"" + t + "\" (expected quadrics, mesh, plane, sphere or instances)");
  }

  // A plain object: its shape, material and one transform. The keys allowed depend on the type;
  // the default material is the clay of single-file renders, planes a matte light grey.
  ObjectDesc object(const Json& j, const std::string& path) const {
    if (!j.is_object()) fail(path, std::string("expected an object, got ") + type_name(j));
    if (!j.contains("type")) fail(path, "missing \"type\"");
    ObjectDesc o;
    o.path = path;
    ShapeDesc& s = o.shape;
    s.type = shape_type(j["type"], join(path, "type"));
    switch (s.type) {
      case ShapeType::Quadrics:
        check_object(j, path, {"type", "file", "error", "blend", "material", "transform"});
        break;
      case ShapeType::Mesh:
        check_object(j, path, {"type", "file", "smooth", "material", "transform"});
        break;
      case ShapeType::Plane:
        check_object(j, path, {"type", "size", "material", "transform"});
        break;
      case ShapeType::Sphere:
        check_object(j, path, {"type", "center", "radius", "material", "transform"});
        break;
    }
    if (s.type == ShapeType::Quadrics || s.type == ShapeType::Mesh) {
      if (!j.contains("file")) fail(path, "missing \"file\"");
      s.file = file(j["file"], join(path, "file"));
    }
    if (j.contains("error")) {
      s.error = number(j["error"], join(path, "error"));
      if (!(*s.error >= 0 && *s.error <= 1))
        fail(join(path, "error"),
             "expected a fraction of the diagonal in [0, 1], got " + j["error"].dump());
    }
    if (j.contains("smooth")) s.smooth = boolean(j["smooth"], join(path, "smooth"));
    if (j.contains("blend")) s.blend = boolean(j["blend"], join(path, "blend"));
    if (j.contains("size")) s.size = positive(j["size"], join(path, "size"));
    if (j.contains("center")) s.center = vec3(j["center"], join(path, "center"));
    if (j.contains("radius")) s.radius = positive(j["radius"], join(path, "radius"));
    if (s.type == ShapeType::Plane)
      o.material.color = {0.75, 0.75, 0.75}, o.material.specular = 0;
    else
      o.material.color = {0.8, 0.62, 0.45};
    if (j.contains("material")) o.material = material_ref(j["material"], join(path, "material"));
    o.transforms.push_back(j.contains("transform")
                               ? transform(j["transform"], join(path, "transform"))
                               : Affine::Identity());
    return o;
  }

  // `instances`: the placements (explicit transforms and/or a grid), each composed as
  // transform * placement * object.transform.
  ObjectDesc instances(const Json& j, const std::string& path) const {
    check_object(j, path, {"type", "object", "transforms", "grid", "transform"});
    if (!j.contains("object")) fail(path, "missing \"object\" (the shape to instance)");
    ObjectDesc o = object(j["object"], join(path, "object"));
    o.path = path;
    o.instanced = true;
    const Affine local = o.transforms.front();
    const Affine outer = j.contains("transform")
                             ? transform(j["transform"], join(path, "transform"))
                             : Affine::Identity();
    std::vector<Affine> placements;
    if (j.contains("transforms")) {
      const Json& t = j["transforms"];
      const std::string tp = join(path, "transforms");
      if (!t.is_array())
        fail(tp, std::string("expected an array of transforms, got ") + type_name(t));
      for (std::size_t i = 0; i < t.size(); ++i)
        placements.push_back(transform(t[i], index(tp, i)));
    }
    if (j.contains("grid")) grid(j["grid"], join(path, "grid"), placements);
    if (placements.empty()) fail(path, "no placements: give \"transforms\" or \"grid\"");
    o.transforms.clear();
    for (const Affine& p : placements) o.transforms.push_back(outer * p * local);
    return o;
  }

  // A regular grid of placements centered on `center`, optionally each turned about +y by a
  // pseudo-random angle (deterministic in `seed` and the instance's index).
  void grid(const Json& j, const std::string& path, std::vector<Affine>& out) const {
    check_object(j, path, {"count", "spacing", "center", "random_yaw", "seed"});
    if (!j.contains("count")) fail(path, "missing \"count\" ([nx, ny, nz])");
    const Json& c = j["count"];
    const std::string cp = join(path, "count");
    if (!c.is_array() || c.size() != 3) fail(cp, "expected 3 integers");
    const int nx = integer(c[0], index(cp, 0), 1, 10000),
              ny = integer(c[1], index(cp, 1), 1, 10000),
              nz = integer(c[2], index(cp, 2), 1, 10000);
    // Each placement becomes an Embree instance (a transform and a BVH leaf): a typo in a count
    // must not ask for unbounded memory.
    if (double(nx) * ny * nz > 1e7) fail(cp, "more than 10 million instances");
    util::check_fits_in_memory(cp, double(nx) * ny * nz, kBytesPerInstance, "instances");
    const Vec3 spacing =
        j.contains("spacing") ? vec3(j["spacing"], join(path, "spacing")) : Vec3(1, 1, 1);
    const Vec3 center =
        j.contains("center") ? vec3(j["center"], join(path, "center")) : Vec3(0, 0, 0);
    const bool yaw = j.contains("random_yaw") && boolean(j["random_yaw"], join(path, "random_yaw"));
    const auto seed =
        std::uint64_t(j.contains("seed") ? integer(j["seed"], join(path, "seed"), 0, 1 << 30) : 1);
    std::uint64_t k = 0;
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x, ++k) {
          const Vec3 offset((x - 0.5 * (nx - 1)) * spacing.x(), (y - 0.5 * (ny - 1)) * spacing.y(),
                            (z - 0.5 * (nz - 1)) * spacing.z());
          Affine a = Affine::Identity();
          a.translate(center + offset);
          if (yaw)
            a.rotate(Eigen::AngleAxisd(2 * M_PI * uniform01(hash64(seed, k)), Vec3::UnitY()));
          out.push_back(a);
        }
  }

  CameraDesc camera(const Json& j, const std::string& path) const {
    check_object(j, path, {"eye", "look_at", "up", "fov"});
    CameraDesc c;
    if (j.contains("eye")) c.eye = vec3(j["eye"], join(path, "eye"));
    if (j.contains("look_at")) c.look_at = vec3(j["look_at"], join(path, "look_at"));
    if (j.contains("up")) c.up = direction(j["up"], join(path, "up"));
    if (j.contains("fov")) {
      c.fov = number(j["fov"], join(path, "fov"));
      if (!(c.fov > 0 && c.fov < 180))
        fail(join(path, "fov"), "expected degrees in (0, 180), got " + j["fov"].dump());
    }
    if (c.eye && c.look_at && !((*c.eye - *c.look_at).norm() > 0))
      fail(path, "eye and look_at coincide");
    return c;
  }

  ImageDesc image(const Json& j, const std::string& path) const {
    check_object(j, path, {"width", "height", "spp", "background"});
    ImageDesc im;
    if (j.contains("width")) im.width = integer(j["width"], join(path, "width"), 1, 32768);
    if (j.contains("height")) im.height = integer(j["height"], join(path, "height"), 1, 32768);
    if (j.contains("spp")) im.spp = integer(j["spp"], join(path, "spp"), 1, 4096);
    if (j.contains("background")) im.background = color(j["background"], join(path, "background"));
    return im;
  }

  LightDesc light(const Json& j, const std::string& path) const {
    if (!j.is_object()) fail(path, std::string("expected an object, got ") + type_name(j));
    if (!j.contains("type")) fail(path, "missing \"type\" (directional or point)");
    LightDesc l;
    const std::string t = string(j["type"], join(path, "type"));
    if (t == "directional") {
      l.type = LightType::Directional;
      check_object(j, path, {"type", "direction", "color", "intensity", "shadows"});
      if (!j.contains("direction")) fail(path, "missing \"direction\"");
      l.direction = direction(j["direction"], join(path, "direction")).normalized();
    } else if (t == "point") {
      l.type = LightType::Point;
      check_object(j, path, {"type", "position", "color", "intensity", "shadows"});
      if (!j.contains("position")) fail(path, "missing \"position\"");
      l.position = vec3(j["position"], join(path, "position"));
    } else {
      fail(join(path, "type"), "unknown light type \"" + t + "\" (expected directional or point)");
    }
    if (j.contains("color")) l.color = color(j["color"], join(path, "color"));
    if (j.contains("intensity"))
      l.intensity = non_negative(j["intensity"], join(path, "intensity"));
    if (j.contains("shadows")) l.shadows = boolean(j["shadows"], join(path, "shadows"));
    return l;
  }

  // The document. Materials are read before the objects that name them, whatever the key order.
  SceneDesc scene(const Json& j) {
    check_object(j, "", {"camera", "image", "lights", "ambient", "ao", "materials", "objects"});
    SceneDesc s;
    s.name = name_;
    if (j.contains("camera")) s.camera = camera(j["camera"], "camera");
    if (j.contains("image")) s.image = image(j["image"], "image");
    if (j.contains("ambient")) s.ambient = non_negative(j["ambient"], "ambient");
    if (j.contains("ao")) {
      const Json& a = j["ao"];
      check_object(a, "ao", {"samples", "distance"});
      if (a.contains("samples")) s.ao.samples = integer(a["samples"], "ao.samples", 0, 1024);
      if (a.contains("distance")) s.ao.distance = positive(a["distance"], "ao.distance");
    }
    if (j.contains("lights")) {
      const Json& l = j["lights"];
      if (!l.is_array()) fail("lights", std::string("expected an array, got ") + type_name(l));
      for (std::size_t i = 0; i < l.size(); ++i)
        s.lights.push_back(light(l[i], index("lights", i)));
    }
    if (j.contains("materials")) {
      const Json& m = j["materials"];
      if (!m.is_object())
        fail("materials",
             std::string("expected an object (name -> material), got ") + type_name(m));
      for (auto it = m.begin(); it != m.end(); ++it)
        materials_[it.key()] = material(it.value(), "materials." + it.key());
    }
    if (!j.contains("objects")) fail("", "missing \"objects\"");
    const Json& o = j["objects"];
    if (!o.is_array()) fail("objects", std::string("expected an array, got ") + type_name(o));
    if (o.empty()) fail("objects", "no objects");
    for (std::size_t i = 0; i < o.size(); ++i) {
      const std::string p = index("objects", i);
      const Json& obj = o[i];
      const bool inst = obj.is_object() && obj.contains("type") && obj["type"] == "instances";
      s.objects.push_back(inst ? instances(obj, p) : object(obj, p));
    }
    return s;
  }

 private:
  std::string name_;
  std::filesystem::path base_;
  std::map<std::string, MaterialDesc> materials_;
};

}  // namespace

SceneDesc parse_scene(std::string_view text, const std::string& name,
                      const std::filesystem::path& base_dir) {
  Json j;
  try {
    j = Json::parse(text.begin(), text.end());
  } catch (const Json::exception& e) {
    // nlohmann's message reads "[json.exception.parse_error.101] parse error at line 3, ..."; a
    // number beyond double range (1e999) is its out_of_range.406 "number overflow parsing
    // '1e999'", which escaped unnamed (the fuzzer found it).
    std::string what = e.what();
    const auto pos = what.find("] ");
    fail(name, "invalid JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
  }
  return Parser(name, base_dir).scene(j);
}

SceneDesc load_scene(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file.string(), "cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scene(text.str(), file.string(), file.parent_path());
}

// A model or mesh rendered alone is a scene of one object, named by the file (its JSON path is the
// file too, so messages name it once), with the default camera, lights and clay material.
SceneDesc scene_for_input(const std::filesystem::path& file) {
  const std::string ext = util::lower_extension(file);
  if (ext == ".json") return load_scene(file);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) fail(file.string(), "no such file");
  SceneDesc s;
  s.name = file.string();
  ObjectDesc o;
  o.path = file.string();
  o.shape.file = file;
  o.material.color = {0.8, 0.62, 0.45};
  o.transforms.push_back(Affine::Identity());
  if (ext == ".qsm")
    o.shape.type = ShapeType::Quadrics;
  else if (ext == ".off" || ext == ".ply" || ext == ".obj")
    o.shape.type = ShapeType::Mesh;
  else
    fail(file.string(),
         "unknown input type '" + ext + "' (expected .json, .qsm, .off, .ply or .obj)");
  s.objects.push_back(std::move(o));
  return s;
}

}  // namespace quadrics::renderer
