#pragma once

// Seeded world generators. Each returns a closed world in its own "mesh" frame (BuildWorld then
// applies scale and T_W_mesh): the mesh, the task box, the start and a route through every
// corridor that keeps at least kMinRouteClearanceM from the mesh. The same config and seed give
// the same world bit for bit. A generated mesh is the boundary of the free space, every triangle
// facing into it; solid rock and walls have no surface of their own beyond that boundary.

#include <cstdint>
#include <vector>

#include "glocal/common/result.h"
#include "glocal/common/transform.h"
#include "glocal/world/world.h"

namespace glocal::world {

// Generated routes keep at least this distance from the mesh, or generation fails.
inline constexpr double kMinRouteClearanceM = 0.8;
// Routes are checked by sampling them this densely.
inline constexpr double kRouteSampleStepM = 0.1;

// Generates the world that config.type names, seeded with config.seed.
Result<World> GenerateWorld(const GeneratorConfig& config);

// ---- Maze: a grid of cells; walls between cells from a randomized spanning tree plus loops.

struct MazeLayout {
  // Free width of each column (along x) and row (along y) between the faces of its walls.
  std::vector<double> column_widths_m;
  std::vector<double> row_widths_m;
  // Low edge of each wall line: x_walls_m[k] is where wall line k (k = 0..columns, 0 and
  // columns being the outer walls) begins; the wall is wall_thickness_m thick.
  std::vector<double> x_walls_m;
  std::vector<double> y_walls_m;
  double wall_thickness_m = 0.0;
  // open_east[i + columns * j]: cells (i, j) and (i + 1, j) are connected (i < columns - 1).
  // open_north[i + columns * j]: cells (i, j) and (i, j + 1) are connected (j < rows - 1).
  std::vector<uint8_t> open_east;
  std::vector<uint8_t> open_north;
  int32_t start_column = 0;  // the cell the route begins in (at or next to the origin)
  int32_t start_row = 0;
  int32_t loops = 0;  // walls removed beyond the spanning tree

  int32_t columns() const { return static_cast<int32_t>(column_widths_m.size()); }
  int32_t rows() const { return static_cast<int32_t>(row_widths_m.size()); }
  Vector3 CellCentre(int32_t column, int32_t row) const;
};

Result<MazeLayout> MakeMazeLayout(const MazeConfig& config, uint64_t seed);
Result<World> GenerateMaze(const MazeConfig& config, uint64_t seed);

// ---- Tunnels: a graph of junctions joined by tubes, meshed as the boundary of their union.

struct TunnelNode {
  Vector3 position;
  double radius_m = 0.0;  // chamber at a junction; 0 at a dead end (the tube's round end)
  bool dead_end = false;
};

struct TunnelEdge {
  int32_t from = 0;
  int32_t to = 0;
  double radius_m = 0.0;
  std::vector<Vector3> axis;  // from nodes[from] to nodes[to]
};

struct TunnelsLayout {
  std::vector<TunnelNode> nodes;  // nodes[0] is at the centre of the extent: the start
  std::vector<TunnelEdge> edges;
  int32_t loops = 0;      // edges beyond a spanning tree
  int32_t dead_ends = 0;  // nodes with a single tube
};

Result<TunnelsLayout> MakeTunnelsLayout(const TunnelsConfig& config, uint64_t seed);
Result<World> GenerateTunnels(const TunnelsConfig& config, uint64_t seed);

// ---- Room: a closed box with an optional square pillar.

// Centre of the pillar (x; y is 0): between the start and the +x wall, leaving equal
// clearance on both sides of the route that loops around it.
double RoomPillarCentreX(const RoomConfig& config);
Result<World> GenerateRoom(const RoomConfig& config);

// ---- Building blocks, exposed for tests.

// Appends an axis-aligned box with outward-facing triangles (12 triangles).
void AppendBox(const Eigen::AlignedBox3d& box, TriangleMesh& mesh);

// The closed boundary of the free space of a plan extruded from z0 to z1: the plan is a grid
// of rectangles [x_edges[i], x_edges[i + 1]] x [y_edges[j], y_edges[j + 1]], solid where
// solid[i + (x_edges.size() - 1) * j] is set; everything outside the grid is solid. Floor,
// ceiling and walls face the free space; collinear faces are merged.
TriangleMesh ExtrudedPlanMesh(const std::vector<double>& x_edges,
                              const std::vector<double>& y_edges, const std::vector<uint8_t>& solid,
                              double z0, double z1);

}  // namespace glocal::world
