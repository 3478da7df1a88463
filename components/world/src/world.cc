#include "glocal/world/world.h"

#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <utility>

#include "glocal/world/generators.h"
#include "glocal/world/mesh_index.h"
#include "internal.h"

namespace glocal::world {

namespace {

constexpr int kInsideRays = 15;

std::string Point(const Vector3& p) {
  std::string out = "(";
  for (int k = 0; k < 3; ++k) {
    out += internal::Num(p[k], 3);
    out += k < 2 ? ", " : ")";
  }
  return out;
}

void CheckFinite(ConfigErrors& e, const std::string& field, const std::vector<double>& values) {
  for (size_t i = 0; i < values.size(); ++i) {
    e.Check(std::isfinite(values[i]), field + "[" + std::to_string(i) + "]", values[i],
            "must be finite");
  }
}

Vector3 ToVector(const std::vector<double>& v) {
  assert(v.size() == 3);
  return Vector3(v[0], v[1], v[2]);
}

// Evenly spread directions (a Fibonacci sphere), none along an axis or a box diagonal.
std::array<Vector3, kInsideRays> ProbeDirections() {
  std::array<Vector3, kInsideRays> d;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < kInsideRays; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / kInsideRays;
    const double r = std::sqrt(1.0 - z * z);
    d[i] = Vector3(r * std::cos(golden * i + 0.1), r * std::sin(golden * i + 0.1), z);
  }
  return d;
}

Status CheckStart(const World& world, const WorldConfig& config) {
  const Vector3& p = world.start.position();
  if (!world.bounds.contains(p)) {
    return Error{"start " + Point(p) + " is outside the bounds " + Point(world.bounds.min()) +
                 " to " + Point(world.bounds.max())};
  }
  const Result<MeshIndex> created = MeshIndex::Create(world.mesh);
  if (!created.ok()) return Error{created.reason()};
  const MeshIndex& index = *created;
  // Triangles face the free side, so from inside an obstacle the first surface hit faces away.
  int away = 0;
  for (const Vector3& d : ProbeDirections()) {
    const std::optional<RayHit> hit = index.Raycast(p, d, std::numeric_limits<double>::infinity());
    away += hit && !hit->front_face;
  }
  if (2 * away > kInsideRays) {
    return Error{"start " + Point(p) + " is inside an obstacle: the first surface hit faces away " +
                 "from it in " + std::to_string(away) + " of " + std::to_string(kInsideRays) +
                 " directions (or the mesh's triangles do not face the free space)"};
  }
  const double distance = index.Distance(p);
  if (distance < config.start_clearance_m) {
    return Error{"start " + Point(p) + " is only " + internal::Num(distance, 3) +
                 " m from the mesh, closer than start_clearance_m (" +
                 internal::Num(config.start_clearance_m, 3) + " m)"};
  }
  return Status::Ok();
}

}  // namespace

void GeneratorConfig::Validate(ConfigErrors& e) const {
  if (!type.empty()) e.CheckOneOf("type", type, {"maze", "tunnels", "room"});
}

void PoseConfig::Validate(ConfigErrors& e) const {
  e.Check(translation.size() == 3, "translation", translation, "must be [x, y, z]");
  e.Check(rpy_deg.size() == 3, "rpy_deg", rpy_deg, "must be [roll, pitch, yaw]");
  CheckFinite(e, "translation", translation);
  CheckFinite(e, "rpy_deg", rpy_deg);
}

glocal::Transform PoseConfig::ToTransform() const {
  assert(translation.size() == 3 && rpy_deg.size() == 3);
  constexpr double kDeg = std::numbers::pi / 180.0;
  const Quaternion q = Eigen::AngleAxisd(rpy_deg[2] * kDeg, Vector3::UnitZ()) *
                       Eigen::AngleAxisd(rpy_deg[1] * kDeg, Vector3::UnitY()) *
                       Eigen::AngleAxisd(rpy_deg[0] * kDeg, Vector3::UnitX());
  return MakeTransform(ToVector(translation), q);
}

void BoxConfig::Validate(ConfigErrors& e) const {
  if (min.empty() && max.empty()) return;
  if (min.empty() || max.empty()) {
    e.Add(min.empty() ? "min" : "max", std::string("missing while ") +
                                           (min.empty() ? "max" : "min") +
                                           " is set: set both, or neither");
    return;
  }
  e.Check(min.size() == 3, "min", min, "must be [x, y, z]");
  e.Check(max.size() == 3, "max", max, "must be [x, y, z]");
  CheckFinite(e, "min", min);
  CheckFinite(e, "max", max);
  if (min.size() != 3 || max.size() != 3) return;
  static constexpr const char* kAxes[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    e.Check(
        min[k] < max[k], "min[" + std::to_string(k) + "]", min[k],
        std::string("must be < max on ") + kAxes[k] + " (" + ConfigErrors::Describe(max[k]) + ")");
  }
}

void StartConfig::Validate(ConfigErrors& e) const {
  e.Check(position.empty() || position.size() == 3, "position", position,
          "must be [x, y, z] (or empty: the generator's start)");
  CheckFinite(e, "position", position);
  e.Check(std::isfinite(yaw), "yaw", yaw, "must be finite");
}

void WorldConfig::Validate(ConfigErrors& e) const {
  const bool has_mesh = !mesh.empty();
  const bool generated = !generator.type.empty();
  if (has_mesh && generated) {
    e.Add("mesh", ConfigErrors::Describe(mesh) + ": set together with generator.type " +
                      ConfigErrors::Describe(generator.type) + "; set exactly one of them");
  }
  if (!has_mesh && !generated) {
    e.Add("mesh",
          "neither mesh nor generator.type is set; set exactly one (a PLY/OBJ/STL file, or a "
          "generator: maze | tunnels | room)");
  }
  e.Check(scale > 0.0 && std::isfinite(scale), "scale", scale, "must be > 0");
  e.Check(start_clearance_m >= 0.0 && std::isfinite(start_clearance_m), "start_clearance_m",
          start_clearance_m, "must be >= 0");
  if (has_mesh && !generated) {
    if (bounds.min.empty() && bounds.max.empty()) {
      e.Add("bounds",
            "required for a mesh world: set bounds.min and bounds.max (the task box is not "
            "taken from the mesh)");
    }
    if (start.position.empty()) {
      e.Add("start.position", "required for a mesh world: set the start [x, y, z]");
    }
    if (!generator.write_ply.empty()) {
      e.Add("generator.write_ply", ConfigErrors::Describe(generator.write_ply) +
                                       ": only for generated worlds (this one is a mesh file)");
    }
  }
  if (generated && start.position.empty() && start.yaw != 0.0) {
    e.Add("start.yaw", ConfigErrors::Describe(start.yaw) +
                           ": set without start.position; set both, or neither to use the "
                           "generator's start");
  }
}

Result<World> BuildWorld(const WorldConfig& config) {
  const ConfigErrors errors = ValidateConfig(config);
  if (!errors.ok()) return Error{"invalid world config:\n" + errors.ToString()};

  World world;
  const bool generated = !config.generator.type.empty();
  if (generated) {
    Result<World> made = GenerateWorld(config.generator);
    if (!made) return Error{"cannot generate the world: " + made.reason()};
    world = std::move(made).value();
  } else {
    Result<TriangleMesh> mesh = LoadMesh(config.mesh);
    if (!mesh) return mesh.error();
    world.mesh = std::move(mesh).value();
    world.description = "mesh '" + config.mesh + "'";
  }

  // Everything generated lives in the mesh frame and moves with the mesh.
  const glocal::Transform T = config.T_W_mesh.ToTransform();
  const double s = config.scale;
  world.mesh.Transform(T, s);
  for (Vector3& p : world.route) p = T * (s * p);
  world.route_clearance_m *= s;
  if (generated) {
    const Eigen::AlignedBox3d box = world.bounds;
    world.bounds.setEmpty();
    for (int c = 0; c < 8; ++c) {
      world.bounds.extend(T * (s * box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c))));
    }
    const Quaternion heading(T.rotation() * YawRotation(world.start.yaw()));
    world.start = Pose4Dof(T * (s * world.start.position()), YawOf(heading));
  }
  if (!config.bounds.min.empty()) {
    world.bounds = Eigen::AlignedBox3d(ToVector(config.bounds.min), ToVector(config.bounds.max));
  }
  if (!config.start.position.empty()) {
    world.start = Pose4Dof(ToVector(config.start.position), config.start.yaw);
  }

  if (world.mesh.empty()) return Error{"the world " + world.description + " has no triangles"};
  if (Status ok = CheckStart(world, config); !ok) {
    return Error{"world " + world.description + ": " + ok.reason()};
  }
  if (s != 1.0) world.description += ", scale " + internal::Num(s, 4);
  world.description += ", " + std::to_string(world.mesh.triangles.size()) + " triangles";
  if (!config.generator.write_ply.empty()) {
    if (Status w = WritePly(world.mesh, config.generator.write_ply); !w) return Error{w.reason()};
  }
  return world;
}

}  // namespace glocal::world
