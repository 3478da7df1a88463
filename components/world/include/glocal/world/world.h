#pragma once

// A simulated world: a triangle mesh, the task box the exploration must cover, a start pose,
// and (for generated worlds) a collision-free route through all corridors. Described by the
// mission's `world:` section:
//
//   world:
//     mesh: worlds/meshes/cave.ply        # or:  generator: {type: maze, seed: 1, maze: {...}}
//     scale: 1.0
//     T_W_mesh: {translation: [0, 0, 0], rpy_deg: [0, 0, 0]}
//     bounds: {min: [-20, -20, -1.5], max: [20, 20, 1.5]}   # generated worlds: optional
//     start: {position: [0, 0, 0], yaw: 0}                 # generated worlds: optional

#include <cstdint>
#include <string>
#include <vector>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/common/transform.h"
#include "glocal/world/mesh.h"

namespace glocal::world {

// The paper's Maze: 40 x 40 x 3 m of narrow corridors with loops and dead ends.
struct MazeConfig {
  double size_x_m = 40.0;
  double size_y_m = 40.0;
  double height_m = 3.0;
  double min_corridor_width_m = 2.5;
  double max_corridor_width_m = 4.0;
  double wall_thickness_m = 0.3;
  double loop_fraction = 0.15;  // share of the remaining interior walls removed to make loops

  template <class V>
  void VisitFields(V& v) {
    v("size_x_m", size_x_m, "outer size along x");
    v("size_y_m", size_y_m, "outer size along y");
    v("height_m", height_m, "floor to ceiling");
    v("min_corridor_width_m", min_corridor_width_m, "narrowest corridor");
    v("max_corridor_width_m", max_corridor_width_m, "widest corridor");
    v("wall_thickness_m", wall_thickness_m, "thickness of the walls");
    v("loop_fraction", loop_fraction,
      "fraction of the spanning tree's remaining walls opened, [0, 1]");
  }
  void Validate(ConfigErrors& e) const;
};

// The paper's Tunnels: a bifurcated underground network, tubes with height changes.
struct TunnelsConfig {
  double size_x_m = 123.0;
  double size_y_m = 106.0;
  double size_z_m = 10.0;
  double min_diameter_m = 3.0;
  double max_diameter_m = 6.0;
  int32_t junctions = 14;             // branching points of the network
  int32_t dead_ends = 6;              // branches that end blind
  double surface_resolution_m = 0.5;  // grid spacing the tube surfaces are meshed at

  template <class V>
  void VisitFields(V& v) {
    v("size_x_m", size_x_m, "extent of the network along x");
    v("size_y_m", size_y_m, "extent along y");
    v("size_z_m", size_z_m, "height range of the tube axes plus the largest radius");
    v("min_diameter_m", min_diameter_m, "narrowest tube");
    v("max_diameter_m", max_diameter_m, "widest tube");
    v("junctions", junctions, "branching points");
    v("dead_ends", dead_ends, "blind branches");
    v("surface_resolution_m", surface_resolution_m,
      "grid spacing of the tube surface mesh (<= min_diameter_m / 4)");
  }
  void Validate(ConfigErrors& e) const;
};

// A closed box room with a pillar: small and fast, for tests.
struct RoomConfig {
  double size_x_m = 8.0;
  double size_y_m = 6.0;
  double height_m = 3.0;
  double pillar_size_m = 1.0;  // square pillar off-centre; 0: none

  template <class V>
  void VisitFields(V& v) {
    v("size_x_m", size_x_m, "inner size along x");
    v("size_y_m", size_y_m, "inner size along y");
    v("height_m", height_m, "floor to ceiling");
    v("pillar_size_m", pillar_size_m, "side of a square pillar (0: none)");
  }
  void Validate(ConfigErrors& e) const;
};

struct GeneratorConfig {
  std::string type;       // maze | tunnels | room
  uint64_t seed = 1;      // the world's own seed: the same world whatever the run's seed
  std::string write_ply;  // non-empty: also write the generated mesh (world frame) to this file
  MazeConfig maze;
  TunnelsConfig tunnels;
  RoomConfig room;

  template <class V>
  void VisitFields(V& v) {
    v("type", type, "maze | tunnels | room");
    v("seed", seed, "seed of the generator (same seed, same world)");
    v("write_ply", write_ply, "write the generated mesh to this PLY file (empty: do not)");
    v("maze", maze, "maze parameters");
    v("tunnels", tunnels, "tunnel network parameters");
    v("room", room, "room parameters");
  }
  void Validate(ConfigErrors& e) const;
};

struct PoseConfig {
  std::vector<double> translation = {0.0, 0.0, 0.0};
  std::vector<double> rpy_deg = {0.0, 0.0, 0.0};

  template <class V>
  void VisitFields(V& v) {
    v("translation", translation, "[x, y, z] in m");
    v("rpy_deg", rpy_deg, "[roll, pitch, yaw] in degrees, applied as Rz(yaw) Ry(pitch) Rx(roll)");
  }
  void Validate(ConfigErrors& e) const;
  glocal::Transform ToTransform() const;
};

struct BoxConfig {
  std::vector<double> min;  // empty: the generator's box
  std::vector<double> max;

  template <class V>
  void VisitFields(V& v) {
    v("min", min, "[x, y, z] lower corner in m (world frame)");
    v("max", max, "[x, y, z] upper corner in m");
  }
  void Validate(ConfigErrors& e) const;
};

struct StartConfig {
  std::vector<double> position;  // empty: the generator's start
  double yaw = 0.0;

  template <class V>
  void VisitFields(V& v) {
    v("position", position, "[x, y, z] of the body at t = 0 in m (world frame)");
    v("yaw", yaw, "heading at t = 0 in rad (set only together with position)");
  }
  void Validate(ConfigErrors& e) const;
};

struct WorldConfig {
  std::string mesh;  // file path (absolute, or relative to the file that set it)
  GeneratorConfig generator;
  double scale = 1.0;
  PoseConfig T_W_mesh;
  BoxConfig bounds;
  StartConfig start;
  double start_clearance_m = 0.5;  // the start must be at least this far from any triangle

  template <class V>
  void VisitFields(V& v) {
    v("mesh", mesh, "PLY/OBJ/STL file of the world (or set generator.type)");
    v("generator", generator, "seeded world generator (or set mesh)");
    v("scale", scale, "mesh units to metres");
    v("T_W_mesh", T_W_mesh, "pose of the mesh in the world frame, applied after scaling");
    v("bounds", bounds, "task box the exploration must cover");
    v("start", start, "start pose of the body");
    v("start_clearance_m", start_clearance_m, "minimum distance from the start to the mesh");
  }
  // Structure only (exactly one of mesh / generator.type, vector sizes, min < max); checks that
  // need the geometry are in BuildWorld.
  void Validate(ConfigErrors& e) const;
};

struct World {
  TriangleMesh mesh;               // world frame
  Eigen::AlignedBox3d bounds;      // task box, world frame
  Pose4Dof start;                  // body at t = 0, world frame
  std::vector<Vector3> route;      // generated worlds: collision-free route through every corridor
  double route_clearance_m = 0.0;  // minimum distance from the route to the mesh
  std::string description;         // "maze 40x40x3 m seed 1, 12x12 cells" ...
};

// Loads or generates the world, applies scale and T_W_mesh, fills bounds and start (the
// generator's unless configured), and checks it: the start inside the bounds, not inside an
// obstacle (the first surface hit faces away from it in most of 15 directions; triangles face
// the free space) and at least start_clearance_m from the mesh. Each failure names what was
// wrong. A relative `mesh` path is taken from the current directory; callers resolve it.
Result<World> BuildWorld(const WorldConfig& config);

}  // namespace glocal::world
