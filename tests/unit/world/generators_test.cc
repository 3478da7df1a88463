#include "glocal/world/generators.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "glocal/world/mesh_index.h"
#include "test_util.h"

namespace glocal::world {
namespace {

using testing::CastFrom;
using testing::ClosureStats;

bool SameGeometry(const TriangleMesh& a, const TriangleMesh& b) {
  return a.vertices == b.vertices && a.triangles == b.triangles;
}

bool RouteVisits(const std::vector<Vector3>& route, const Vector3& p, double tolerance = 1e-9) {
  return std::any_of(route.begin(), route.end(),
                     [&](const Vector3& q) { return (q - p).norm() <= tolerance; });
}

// Every face's normal points away from the box centre.
TEST(BuildingBlocksTest, AppendBoxFacesOutwards) {
  TriangleMesh m;
  const Eigen::AlignedBox3d box(Vector3(1, 2, 3), Vector3(2, 4, 7));
  AppendBox(box, m);
  ASSERT_EQ(m.triangles.size(), 12u);
  for (const Eigen::Vector3i& t : m.triangles) {
    const Vector3 a = m.vertices[t[0]].cast<double>();
    const Vector3 n =
        (m.vertices[t[1]].cast<double>() - a).cross(m.vertices[t[2]].cast<double>() - a);
    const Vector3 centroid =
        (a + m.vertices[t[1]].cast<double>() + m.vertices[t[2]].cast<double>()) / 3;
    EXPECT_GT(n.dot(centroid - box.center()), 0.0);
  }
}

TEST(BuildingBlocksTest, ExtrudedPlanEnclosesTheFreeCells) {
  // A 3 x 3 plan with a solid centre: a ring-shaped room around a pillar.
  const TriangleMesh m =
      ExtrudedPlanMesh({0, 1, 2, 3}, {0, 1, 2, 3}, {0, 0, 0, 0, 1, 0, 0, 0, 0}, 0, 2);
  const MeshIndex index = testing::MakeIndex(m);
  const Eigen::AlignedBox3d box(Vector3(0, 0, 0), Vector3(3, 3, 2));
  // Rays from the ring all hit the free side; from inside the pillar only the back sides.
  const ClosureStats ring =
      CastFrom(index, {Vector3(0.5, 0.5, 1), Vector3(2.5, 1.5, 0.3)}, 1, 200, box, 1);
  EXPECT_EQ(ring.missed, 0);
  EXPECT_EQ(ring.back_faces, 0);
  EXPECT_EQ(ring.outside, 0);
  Rng rng(2, "test/pillar");
  for (int i = 0; i < 100; ++i) {
    const Vector3 d = testing::RandomDirection(rng);
    const std::optional<RayHit> hit = index.Raycast(Vector3(1.5, 1.5, 1), d, 100);
    if (hit) {
      EXPECT_FALSE(hit->front_face);
    }
  }
  EXPECT_NEAR(m.DistanceTo(Vector3(0.5, 0.5, 1.0)), 0.5, 1e-9);
  // Floor and ceiling: 4 runs each (the pillar splits its row); walls: 4 outer and 4 pillar
  // sides, one merged quad each.
  EXPECT_EQ(m.triangles.size(), 2u * (2 * 4 + 4 + 4));
}

TEST(MazeTest, LayoutCorridorWidthsAndSize) {
  const MazeConfig config;
  for (uint64_t seed : {1u, 2u, 3u}) {
    Result<MazeLayout> m = MakeMazeLayout(config, seed);
    ASSERT_TRUE(m.ok()) << m.reason();
    EXPECT_EQ(m->columns(), 11);
    EXPECT_EQ(m->rows(), 11);
    for (const auto* widths : {&m->column_widths_m, &m->row_widths_m}) {
      double total = 0.0;
      for (double w : *widths) {
        EXPECT_GE(w, config.min_corridor_width_m - 1e-12);
        EXPECT_LE(w, config.max_corridor_width_m + 1e-12);
        total += w;
      }
      EXPECT_NEAR(total + (widths->size() + 1) * config.wall_thickness_m, config.size_x_m, 1e-9);
    }
    EXPECT_DOUBLE_EQ(m->x_walls_m.front(), -20.0);
    EXPECT_NEAR(m->x_walls_m.back() + config.wall_thickness_m, 20.0, 1e-9);
    // The start cell is centred on the origin.
    EXPECT_TRUE(m->CellCentre(m->start_column, m->start_row).isZero(1e-9));
  }
}

TEST(MazeTest, LayoutIsConnectedWithLoops) {
  const MazeConfig config;
  Result<MazeLayout> m = MakeMazeLayout(config, 4);
  ASSERT_TRUE(m.ok()) << m.reason();
  const int nx = m->columns();
  const int ny = m->rows();
  std::vector<uint8_t> seen(nx * ny, 0);
  std::deque<std::pair<int, int>> queue{{0, 0}};
  seen[0] = 1;
  int passages = 0;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      passages +=
          (i < nx - 1 && m->open_east[i + nx * j]) + (j < ny - 1 && m->open_north[i + nx * j]);
    }
  }
  while (!queue.empty()) {
    const auto [i, j] = queue.front();
    queue.pop_front();
    const auto visit = [&](int a, int b) {
      if (!seen[a + nx * b]) {
        seen[a + nx * b] = 1;
        queue.emplace_back(a, b);
      }
    };
    if (i + 1 < nx && m->open_east[i + nx * j]) visit(i + 1, j);
    if (i > 0 && m->open_east[(i - 1) + nx * j]) visit(i - 1, j);
    if (j + 1 < ny && m->open_north[i + nx * j]) visit(i, j + 1);
    if (j > 0 && m->open_north[i + nx * (j - 1)]) visit(i, j - 1);
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), nx * ny);
  // A spanning tree has n - 1 passages; the rest are the loops.
  EXPECT_EQ(passages - (nx * ny - 1), m->loops);
  const int interior_walls = (nx - 1) * ny + nx * (ny - 1);
  EXPECT_EQ(m->loops, std::lround(config.loop_fraction * (interior_walls - (nx * ny - 1))));
}

TEST(MazeTest, DeterministicPerSeed) {
  const MazeConfig config;
  Result<World> a = GenerateMaze(config, 7);
  Result<World> b = GenerateMaze(config, 7);
  Result<World> c = GenerateMaze(config, 8);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_TRUE(SameGeometry(a->mesh, b->mesh));
  EXPECT_EQ(a->route, b->route);
  EXPECT_FALSE(SameGeometry(a->mesh, c->mesh));
}

TEST(MazeTest, WorldIsClosedAndRouteKeepsClearance) {
  const MazeConfig config;
  Result<World> w = GenerateMaze(config, 1);
  ASSERT_TRUE(w.ok()) << w.reason();
  EXPECT_TRUE(
      w->bounds.isApprox(Eigen::AlignedBox3d(Vector3(-20, -20, -1.5), Vector3(20, 20, 1.5))));
  EXPECT_TRUE(w->bounds.contains(w->mesh.Bounds()));
  EXPECT_TRUE(w->start.position().isZero());
  const MeshIndex index = testing::MakeIndex(w->mesh);
  EXPECT_GE(index.Distance(w->start.position()), 0.5 * config.min_corridor_width_m - 1e-6);

  // The route starts at the start, passes every cell and keeps its clearance.
  ASSERT_FALSE(w->route.empty());
  EXPECT_TRUE(w->route.front().isZero());
  Result<MazeLayout> m = MakeMazeLayout(config, 1);
  ASSERT_TRUE(m.ok());
  for (int j = 0; j < m->rows(); ++j) {
    for (int i = 0; i < m->columns(); ++i) {
      EXPECT_TRUE(RouteVisits(w->route, m->CellCentre(i, j))) << i << ", " << j;
    }
  }
  EXPECT_GE(w->route_clearance_m, kMinRouteClearanceM);
  // route_clearance_m is the brute-force minimum over the sampled route.
  double brute = std::numeric_limits<double>::infinity();
  for (size_t i = 1; i < w->route.size(); ++i) {
    const Vector3 a = w->route[i - 1];
    const Vector3 b = w->route[i];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / kRouteSampleStepM)));
    for (int s = 0; s <= n; ++s) brute = std::min(brute, w->mesh.DistanceTo(a + (b - a) * s / n));
  }
  EXPECT_NEAR(w->route_clearance_m, brute, 1e-6);

  const ClosureStats s = CastFrom(index, w->route, 5, 40, w->bounds, 3);
  EXPECT_GT(s.rays, 2000);
  EXPECT_EQ(s.missed, 0);
  EXPECT_EQ(s.back_faces, 0);
  EXPECT_EQ(s.outside, 0);
}

TEST(MazeTest, EvenCellCountsKeepTheOriginFree) {
  // 7.3 m with 3-3.5 m corridors fits exactly 2 cells; 10.6 m fits 3.
  for (const auto& [sx, sy] : {std::pair{7.3, 7.3}, std::pair{7.3, 10.6}, std::pair{10.6, 7.3}}) {
    MazeConfig config;
    config.size_x_m = sx;
    config.size_y_m = sy;
    config.min_corridor_width_m = 3.0;
    config.max_corridor_width_m = 3.5;
    Result<World> w = GenerateMaze(config, 5);
    ASSERT_TRUE(w.ok()) << w.reason();
    const MeshIndex index = testing::MakeIndex(w->mesh);
    EXPECT_GE(index.Distance(Vector3::Zero()), 1.4) << sx << " x " << sy;
    EXPECT_GE(w->route_clearance_m, kMinRouteClearanceM);
    const ClosureStats s = CastFrom(index, w->route, 1, 30, w->bounds, 4);
    EXPECT_EQ(s.missed + s.back_faces + s.outside, 0);
  }
}

TEST(MazeTest, TooLowForTheRouteFails) {
  MazeConfig config;
  config.height_m = 1.2;
  Result<World> w = GenerateMaze(config, 1);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.reason().find("maze: the route through it keeps only 0.6 m"), std::string::npos)
      << w.reason();
}

TEST(RoomTest, ClosedRoomWithPillarAndLoop) {
  const RoomConfig config;
  Result<World> w = GenerateRoom(config);
  ASSERT_TRUE(w.ok()) << w.reason();
  EXPECT_TRUE(w->bounds.isApprox(Eigen::AlignedBox3d(Vector3(-4, -3, -1.5), Vector3(4, 3, 1.5))));
  EXPECT_TRUE(w->start.position().isZero());
  EXPECT_EQ(w->start.yaw(), 0.0);
  const MeshIndex index = testing::MakeIndex(w->mesh);
  // The pillar stands ahead (+x) of the start, 1 m away.
  const double xc = RoomPillarCentreX(config);
  EXPECT_NEAR(xc, 1.5, 1e-12);
  const std::optional<RayHit> ahead = index.Raycast(Vector3::Zero(), Vector3::UnitX(), 10);
  ASSERT_TRUE(ahead.has_value());
  EXPECT_NEAR(ahead->distance_m, 1.0, 1e-6);
  EXPECT_NEAR(index.Distance(Vector3::Zero()), 1.0, 1e-6);
  // The route is a closed loop around the pillar.
  EXPECT_TRUE(w->route.front().isZero());
  EXPECT_TRUE(w->route.back().isZero());
  double winding = 0.0;
  for (size_t i = 1; i < w->route.size(); ++i) {
    const Vector3 a = w->route[i - 1] - Vector3(xc, 0, 0);
    const Vector3 b = w->route[i] - Vector3(xc, 0, 0);
    winding += std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
  }
  EXPECT_NEAR(std::abs(winding), 2.0 * std::numbers::pi, 1e-9);
  EXPECT_NEAR(w->route_clearance_m, 1.0, 1e-6);
  const ClosureStats s = CastFrom(index, w->route, 1, 200, w->bounds, 5);
  EXPECT_EQ(s.missed + s.back_faces + s.outside, 0);
}

TEST(RoomTest, WithoutPillarAndTooSmall) {
  RoomConfig config;
  config.pillar_size_m = 0.0;
  Result<World> w = GenerateRoom(config);
  ASSERT_TRUE(w.ok()) << w.reason();
  EXPECT_EQ(w->mesh.triangles.size(), 12u);
  EXPECT_NE(w->description.find("no pillar"), std::string::npos);

  config.height_m = 1.0;
  w = GenerateRoom(config);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.reason().find("room: the route through it keeps only 0.5 m"), std::string::npos)
      << w.reason();
}

TEST(TunnelsTest, LayoutIsAConnectedNetworkWithDeadEnds) {
  const TunnelsConfig config;
  Result<TunnelsLayout> l = MakeTunnelsLayout(config, 1);
  ASSERT_TRUE(l.ok()) << l.reason();
  ASSERT_EQ(l->nodes.size(), static_cast<size_t>(config.junctions + config.dead_ends));
  EXPECT_EQ(l->dead_ends, config.dead_ends);
  EXPECT_GE(l->loops, 1);
  EXPECT_TRUE(l->nodes[0].position.isZero());
  std::vector<int> degree(l->nodes.size(), 0);
  for (const TunnelEdge& e : l->edges) {
    ++degree[e.from];
    ++degree[e.to];
    EXPECT_GE(e.radius_m, 0.5 * config.min_diameter_m);
    EXPECT_LE(e.radius_m, 0.5 * config.max_diameter_m);
    EXPECT_EQ(e.axis.front(), l->nodes[e.from].position);
    EXPECT_EQ(e.axis.back(), l->nodes[e.to].position);
  }
  for (size_t i = 0; i < l->nodes.size(); ++i) {
    // Dead ends are blind; every junction is passed through (no unplanned dead ends).
    if (l->nodes[i].dead_end) {
      EXPECT_EQ(degree[i], 1) << i;
    } else {
      EXPECT_GE(degree[i], 2) << i;
    }
  }
  // Spanning tree + loops.
  EXPECT_EQ(static_cast<int>(l->edges.size()), static_cast<int>(l->nodes.size()) - 1 + l->loops);
}

TEST(TunnelsTest, DeterministicPerSeed) {
  const TunnelsConfig config;
  Result<World> a = GenerateTunnels(config, 1);
  Result<World> b = GenerateTunnels(config, 1);
  Result<World> c = GenerateTunnels(config, 2);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok()) << a.reason() << b.reason() << c.reason();
  EXPECT_TRUE(SameGeometry(a->mesh, b->mesh));
  EXPECT_EQ(a->route, b->route);
  EXPECT_FALSE(SameGeometry(a->mesh, c->mesh));
}

TEST(TunnelsTest, WorldIsClosedSizedAndRouteKeepsClearance) {
  const TunnelsConfig config;
  Result<World> w = GenerateTunnels(config, 3);
  ASSERT_TRUE(w.ok()) << w.reason();
  EXPECT_LT(w->mesh.triangles.size(), 300000u);
  EXPECT_GT(w->mesh.triangles.size(), 10000u);

  // Sizes: the tubes fill the configured extent.
  const Vector3 half(0.5 * config.size_x_m, 0.5 * config.size_y_m, 0.5 * config.size_z_m);
  const Eigen::AlignedBox3d extent(-half, half);
  const Eigen::AlignedBox3d mesh_box = w->mesh.Bounds();
  const double h = config.surface_resolution_m;
  EXPECT_TRUE(extent.contains(mesh_box.min() + Vector3::Constant(h)));
  EXPECT_TRUE(extent.contains(mesh_box.max() - Vector3::Constant(h)));
  EXPECT_GE(mesh_box.sizes().x(), 0.95 * config.size_x_m);
  EXPECT_GE(mesh_box.sizes().y(), 0.95 * config.size_y_m);
  EXPECT_TRUE(w->bounds.contains(extent));
  EXPECT_TRUE(w->bounds.contains(mesh_box));

  // The start is on a tube axis at the centre.
  EXPECT_TRUE(w->start.position().isZero());
  const MeshIndex index = testing::MakeIndex(w->mesh);
  EXPECT_GE(index.Distance(w->start.position()), 0.5 * config.min_diameter_m - h);

  // The route walks every tube and changes height.
  Result<TunnelsLayout> l = MakeTunnelsLayout(config, 3);
  ASSERT_TRUE(l.ok());
  for (const TunnelEdge& e : l->edges) {
    EXPECT_TRUE(RouteVisits(w->route, e.axis[e.axis.size() / 2])) << e.from << "-" << e.to;
  }
  EXPECT_TRUE(w->route.front().isZero());
  double z_lo = 0.0;
  double z_hi = 0.0;
  for (const Vector3& p : w->route) {
    z_lo = std::min(z_lo, p.z());
    z_hi = std::max(z_hi, p.z());
  }
  EXPECT_GT(z_hi - z_lo, 2.0);
  EXPECT_GE(w->route_clearance_m, kMinRouteClearanceM);
  // Index distances along the route agree with brute force on a sample.
  for (size_t i = 0; i < w->route.size(); i += w->route.size() / 40) {
    EXPECT_GE(w->mesh.DistanceTo(w->route[i]), w->route_clearance_m - 1e-6);
  }

  // No lidar ray escapes through a joint: thousands of rays from the route all hit the inside.
  const ClosureStats s = CastFrom(index, w->route, w->route.size() / 60, 60, w->bounds, 6);
  EXPECT_GT(s.rays, 3000);
  EXPECT_EQ(s.missed, 0);
  EXPECT_EQ(s.back_faces, 0);
  EXPECT_EQ(s.outside, 0);
}

TEST(TunnelsTest, TooManyDeadEndsForTheExtentFails) {
  TunnelsConfig config;
  config.size_x_m = 30.0;
  config.size_y_m = 30.0;
  config.junctions = 3;
  config.dead_ends = 40;
  Result<TunnelsLayout> l = MakeTunnelsLayout(config, 1);
  ASSERT_FALSE(l.ok());
  EXPECT_NE(l.reason().find("of 40 dead ends fit"), std::string::npos) << l.reason();
}

TEST(GenerateWorldTest, DispatchesOnType) {
  GeneratorConfig c;
  c.type = "room";
  Result<World> w = GenerateWorld(c);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->description.rfind("room 8x6x3 m", 0), 0u) << w->description;
  c.type = "maze";
  c.seed = 9;
  w = GenerateWorld(c);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->description.rfind("maze 40x40x3 m seed 9, 11x11 cells", 0), 0u) << w->description;
  c.type = "volcano";
  EXPECT_FALSE(GenerateWorld(c).ok());
}

}  // namespace
}  // namespace glocal::world
