#include "glocal/world/generators.h"

#include <array>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "glocal/world/mesh_index.h"
#include "internal.h"

namespace glocal::world {

namespace internal {

Result<World> CheckRoute(World world, const std::string& what, const std::string& hint) {
  const Result<MeshIndex> index = MeshIndex::Create(world.mesh);
  if (!index.ok()) return Error{what + ": " + index.reason()};
  world.route_clearance_m = index->PolylineClearance(world.route, kRouteSampleStepM);
  if (world.route_clearance_m < kMinRouteClearanceM) {
    return Error{what + ": the route through it keeps only " + Num(world.route_clearance_m, 3) +
                 " m from the mesh, below the " + Num(kMinRouteClearanceM) +
                 " m a vehicle needs; " + hint};
  }
  return world;
}

std::string Num(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, value);
  std::string s(buffer);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

}  // namespace internal

void AppendBox(const Eigen::AlignedBox3d& box, TriangleMesh& mesh) {
  const int base = static_cast<int>(mesh.vertices.size());
  // Corner c has x from bit 0, y from bit 1, z from bit 2.
  for (int c = 0; c < 8; ++c) {
    mesh.vertices.emplace_back(static_cast<float>((c & 1) ? box.max().x() : box.min().x()),
                               static_cast<float>((c & 2) ? box.max().y() : box.min().y()),
                               static_cast<float>((c & 4) ? box.max().z() : box.min().z()));
  }
  // Each face counter-clockwise seen from outside.
  static constexpr int kFaces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : kFaces) {
    mesh.triangles.emplace_back(base + f[0], base + f[1], base + f[2]);
    mesh.triangles.emplace_back(base + f[0], base + f[2], base + f[3]);
  }
}

namespace {

// A planar rectangle, its triangles counter-clockwise seen from the side `normal` points to.
void AppendQuad(const std::array<Vector3, 4>& corners, const Vector3& normal, TriangleMesh& mesh) {
  const int base = static_cast<int>(mesh.vertices.size());
  for (const Vector3& c : corners) mesh.vertices.push_back(c.cast<float>());
  if ((corners[1] - corners[0]).cross(corners[2] - corners[0]).dot(normal) > 0.0) {
    mesh.triangles.emplace_back(base, base + 1, base + 2);
    mesh.triangles.emplace_back(base, base + 2, base + 3);
  } else {
    mesh.triangles.emplace_back(base, base + 2, base + 1);
    mesh.triangles.emplace_back(base, base + 3, base + 2);
  }
}

}  // namespace

TriangleMesh ExtrudedPlanMesh(const std::vector<double>& x_edges,
                              const std::vector<double>& y_edges, const std::vector<uint8_t>& solid,
                              double z0, double z1) {
  const int ni = static_cast<int>(x_edges.size()) - 1;
  const int nj = static_cast<int>(y_edges.size()) - 1;
  assert(ni >= 1 && nj >= 1 && solid.size() == static_cast<size_t>(ni) * nj && z0 < z1);
  const auto free = [&](int i, int j) {
    return i >= 0 && j >= 0 && i < ni && j < nj && solid[i + ni * j] == 0;
  };
  TriangleMesh mesh;
  // Runs of consecutive cells along `count` for which `face(k)` holds; `emit(first, last)`.
  const auto runs = [](int count, const auto& face, const auto& emit) {
    for (int k = 0; k < count;) {
      if (!face(k)) {
        ++k;
        continue;
      }
      int last = k;
      while (last + 1 < count && face(last + 1)) ++last;
      emit(k, last);
      k = last + 1;
    }
  };
  for (int j = 0; j < nj; ++j) {
    runs(
        ni, [&](int i) { return free(i, j); },
        [&](int a, int b) {
          const double x0 = x_edges[a], x1 = x_edges[b + 1], y0 = y_edges[j], y1 = y_edges[j + 1];
          AppendQuad(
              {Vector3(x0, y0, z0), Vector3(x1, y0, z0), Vector3(x1, y1, z0), Vector3(x0, y1, z0)},
              Vector3::UnitZ(), mesh);
          AppendQuad(
              {Vector3(x0, y0, z1), Vector3(x1, y0, z1), Vector3(x1, y1, z1), Vector3(x0, y1, z1)},
              -Vector3::UnitZ(), mesh);
        });
  }
  // Walls where a free cell meets a solid one (or the border), facing into the free cell.
  for (int side : {-1, 1}) {
    for (int i = 0; i < ni; ++i) {
      const double x = side > 0 ? x_edges[i + 1] : x_edges[i];
      runs(
          nj, [&](int j) { return free(i, j) && !free(i + side, j); },
          [&](int a, int b) {
            AppendQuad({Vector3(x, y_edges[a], z0), Vector3(x, y_edges[b + 1], z0),
                        Vector3(x, y_edges[b + 1], z1), Vector3(x, y_edges[a], z1)},
                       Vector3(-side, 0, 0), mesh);
          });
    }
    for (int j = 0; j < nj; ++j) {
      const double y = side > 0 ? y_edges[j + 1] : y_edges[j];
      runs(
          ni, [&](int i) { return free(i, j) && !free(i, j + side); },
          [&](int a, int b) {
            AppendQuad({Vector3(x_edges[a], y, z0), Vector3(x_edges[b + 1], y, z0),
                        Vector3(x_edges[b + 1], y, z1), Vector3(x_edges[a], y, z1)},
                       Vector3(0, -side, 0), mesh);
          });
    }
  }
  return mesh;
}

Result<World> GenerateWorld(const GeneratorConfig& config) {
  if (config.type == "maze") return GenerateMaze(config.maze, config.seed);
  if (config.type == "tunnels") return GenerateTunnels(config.tunnels, config.seed);
  if (config.type == "room") return GenerateRoom(config.room);
  return Error{"generator.type '" + config.type + "' is not one of maze, tunnels, room"};
}

}  // namespace glocal::world
