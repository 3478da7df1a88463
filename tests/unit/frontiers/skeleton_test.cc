#include "glocal/frontiers/skeleton.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include "../sliding_window/test_support.h"
#include "glocal/common/config.h"
#include "glocal/sliding_window/sliding_window.h"
#include "glocal/voxel/esdf.h"
#include "glocal/voxel/queries.h"
#include "synthetic_maps.h"

namespace glocal::frontiers {
namespace {

using test::FreeShape;
using test::InBox;
using test::MakeEsdf;
using test::MakeTsdf;

using Eigen::Vector3d;
using Eigen::Vector3i;
using voxel::UnknownSpace;
using voxel::VoxelIndex;
using voxel::VoxelState;

constexpr double kVoxelM = 0.2;
constexpr double kEps = 1e-9;

// Every voxel centre of the layer's blocks for which pred holds, blocks in SortedBlocks order.
std::vector<Vector3d> CentresWhere(const voxel::EsdfLayer& esdf,
                                   const std::function<bool(const Vector3d&)>& pred) {
  const voxel::Grid& grid = esdf.grid();
  std::vector<Vector3d> out;
  for (const voxel::BlockIndex& b : esdf.SortedBlocks()) {
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      const Vector3d c = grid.Center(grid.GlobalOf(b, grid.Unlinear(i)));
      if (pred(c)) out.push_back(c);
    }
  }
  return out;
}

// Voxel centres whose ball clears the radius under the conservative policy.
std::vector<Vector3d> Traversable(const voxel::EsdfLayer& esdf, double radius_m) {
  return CentresWhere(esdf, [&](const Vector3d& c) {
    return voxel::IsSphereTraversable(esdf, c, radius_m, UnknownSpace::kConservative);
  });
}

// The skeleton's candidates: voxels that clear the radius plus a quarter voxel.
std::vector<Vector3d> Candidates(const voxel::EsdfLayer& esdf, double radius_m) {
  return Traversable(esdf, radius_m + 0.25 * kVoxelM);
}

size_t CountComponents(const SkeletonGraph& graph) {
  const std::vector<uint32_t> c = graph.Components();
  return c.empty() ? 0 : *std::max_element(c.begin(), c.end()) + 1;
}

// 18-connected components of voxel centres (all on the grid).
size_t CountVoxelComponents(const std::vector<Vector3d>& centres) {
  std::set<std::tuple<int, int, int>> left;
  for (const Vector3d& c : centres) {
    const Vector3i v = (c / kVoxelM).array().floor().cast<int>();
    left.emplace(v.x(), v.y(), v.z());
  }
  size_t components = 0;
  while (!left.empty()) {
    ++components;
    std::deque<std::tuple<int, int, int>> queue{*left.begin()};
    left.erase(left.begin());
    while (!queue.empty()) {
      const auto [x, y, z] = queue.front();
      queue.pop_front();
      for (int dz = -1; dz <= 1; ++dz) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int l1 = std::abs(dx) + std::abs(dy) + std::abs(dz);
            if (l1 == 0 || l1 > 2) continue;
            const auto it = left.find({x + dx, y + dy, z + dz});
            if (it == left.end()) continue;
            queue.push_back(*it);
            left.erase(it);
          }
        }
      }
    }
  }
  return components;
}

// Distance from p to the nearest voxel centre that is an obstacle under the conservative
// policy (occupied or unknown, also outside blocks), searched exhaustively within `reach`.
double ObstacleDistance(const voxel::EsdfLayer& esdf, const Vector3d& p, double reach) {
  const voxel::Grid& grid = esdf.grid();
  const VoxelIndex c = grid.VoxelOf(p);
  const int n = static_cast<int>(std::ceil(reach / kVoxelM)) + 1;
  double best = std::numeric_limits<double>::infinity();
  for (int dz = -n; dz <= n; ++dz) {
    for (int dy = -n; dy <= n; ++dy) {
      for (int dx = -n; dx <= n; ++dx) {
        const VoxelIndex v = c + Vector3i(dx, dy, dz);
        const voxel::EsdfVoxel* voxel = esdf.FindVoxel(v);
        if (voxel != nullptr && voxel->state == VoxelState::kFree) continue;
        best = std::min(best, (grid.Center(v) - p).norm());
      }
    }
  }
  return best;
}

// The graph's guarantees: vertices and edges clear the radius (by the queries and by brute
// force), and every candidate is within the spacing of a vertex that reaches it straight.
void ExpectSkeletonInvariants(const voxel::EsdfLayer& esdf, const SkeletonGraph& graph,
                              const SkeletonConfig& config) {
  const double r = config.robot_radius_m;
  EXPECT_EQ(graph.robot_radius_m(), r);
  for (uint32_t v = 0; v < graph.num_vertices(); ++v) {
    const SkeletonVertex& vertex = graph.vertex(v);
    ASSERT_TRUE(voxel::IsSphereTraversable(esdf, vertex.p_M, r, UnknownSpace::kConservative))
        << "vertex " << v << " at " << vertex.p_M.transpose();
    ASSERT_GE(vertex.clearance_m, r) << v;
    ASSERT_GE(ObstacleDistance(esdf, vertex.p_M, r + 0.5), r) << v;
    for (const SkeletonEdge& e : graph.Neighbours(v)) {
      const Vector3d& q = graph.vertex(e.to).p_M;
      ASSERT_TRUE(voxel::IsSegmentTraversable(esdf, vertex.p_M, q, r, UnknownSpace::kConservative))
          << "edge " << v << " - " << e.to;
      ASSERT_NEAR(e.length_m, (q - vertex.p_M).norm(), 1e-12);
      ASSERT_LE(e.length_m, config.max_edge_length_m + kEps);
    }
  }
  for (const Vector3d& c : Candidates(esdf, r)) {
    bool covered = false;
    for (uint32_t v : graph.VerticesWithin(c, config.vertex_spacing_m + kEps)) {
      if (voxel::IsSegmentTraversable(esdf, graph.vertex(v).p_M, c, r,
                                      UnknownSpace::kConservative)) {
        covered = true;
        break;
      }
    }
    ASSERT_TRUE(covered) << "candidate " << c.transpose() << " is not covered";
  }
}

bool SameGraph(const SkeletonGraph& a, const SkeletonGraph& b) {
  if (a.num_vertices() != b.num_vertices() || a.num_edges() != b.num_edges()) return false;
  for (uint32_t v = 0; v < a.num_vertices(); ++v) {
    if (a.vertex(v).p_M != b.vertex(v).p_M || a.vertex(v).clearance_m != b.vertex(v).clearance_m) {
      return false;
    }
    const auto ea = a.Neighbours(v);
    const auto eb = b.Neighbours(v);
    if (!std::equal(ea.begin(), ea.end(), eb.begin(), eb.end(),
                    [](const SkeletonEdge& x, const SkeletonEdge& y) {
                      return x.to == y.to && x.length_m == y.length_m;
                    })) {
      return false;
    }
  }
  return true;
}

// Straight corridors along x: 60 voxels (12 m) long, 15 voxels (3 m) tall.
FreeShape Corridor(int width_voxels) { return InBox({0, 0, 0}, {59, width_voxels - 1, 14}); }

TEST(SkeletonTest, StraightCorridorIsOneChainOfTraversableVertices) {
  const SkeletonConfig config;
  // 3 m wide: the centres clearing 0.9 m plus the margins form a band 5 voxels across.
  const voxel::EsdfLayer esdf = MakeEsdf({0, 0, 0}, {59, 14, 14}, Corridor(15));
  SkeletonStats stats;
  const SkeletonGraph graph = BuildSkeleton(esdf, config, &stats);
  ExpectSkeletonInvariants(esdf, graph, config);
  EXPECT_EQ(stats.components, 1u);
  EXPECT_EQ(CountComponents(graph), 1u);
  EXPECT_EQ(stats.cover_vertices + stats.bridge_vertices, graph.num_vertices());
  // The band spans x in [1.3, 10.7]: about one vertex per metre along it.
  EXPECT_GE(graph.num_vertices(), 9u);
  EXPECT_LE(graph.num_vertices(), 20u);
  double min_x = 1e9, max_x = -1e9;
  for (const SkeletonVertex& v : graph.vertices()) {
    min_x = std::min(min_x, v.p_M.x());
    max_x = std::max(max_x, v.p_M.x());
    EXPECT_NEAR(v.p_M.y(), 1.5, 0.21);  // on the corridor's centre line
  }
  EXPECT_LT(min_x, 2.3);
  EXPECT_GT(max_x, 9.7);
  std::cout << "corridor 3 m: " << stats.candidate_voxels << " candidate voxels, "
            << graph.num_vertices() << " vertices (" << stats.bridge_vertices << " bridges), "
            << graph.num_edges() << " edges" << std::endl;
}

TEST(SkeletonTest, ThinCorridorBandStaysConnectedAroundACorner) {
  const SkeletonConfig config;
  // 2.6 m wide and 3 m tall, an L: along x, then along y from its far end. The traversable band
  // is one voxel across.
  const FreeShape leg_x = InBox({0, 0, 0}, {49, 12, 14});
  const FreeShape leg_y = InBox({37, 0, 0}, {49, 49, 14});
  const FreeShape shape = [&](const VoxelIndex& v) { return leg_x(v) || leg_y(v); };
  const voxel::EsdfLayer esdf = MakeEsdf({0, 0, 0}, {49, 49, 14}, shape);
  SkeletonStats stats;
  const SkeletonGraph graph = BuildSkeleton(esdf, config, &stats);
  ExpectSkeletonInvariants(esdf, graph, config);
  ASSERT_EQ(CountVoxelComponents(Candidates(esdf, config.robot_radius_m)), 1u);
  EXPECT_EQ(CountComponents(graph), 1u);
  // Both legs are reached: vertices near both far ends.
  bool start_end = false, far_end = false;
  for (const SkeletonVertex& v : graph.vertices()) {
    start_end |= v.p_M.x() < 3.0;
    far_end |= v.p_M.y() > 7.0;
  }
  EXPECT_TRUE(start_end);
  EXPECT_TRUE(far_end);
  std::cout << "L corridor 2.6 m: " << stats.candidate_voxels << " candidate voxels, "
            << graph.num_vertices() << " vertices (" << stats.bridge_vertices << " bridges), "
            << graph.num_edges() << " edges" << std::endl;
}

TEST(SkeletonTest, WideRoomIsCoveredWithoutGaps) {
  const SkeletonConfig config;
  // 10 x 10 x 3 m: most of it is farther from any wall than the ESDF's 3 m, where a GVD has
  // no vertices at all.
  const voxel::EsdfLayer esdf = MakeEsdf({0, 0, 0}, {49, 49, 14}, InBox({0, 0, 0}, {49, 49, 14}));
  SkeletonStats stats;
  const SkeletonGraph graph = BuildSkeleton(esdf, config, &stats);
  ExpectSkeletonInvariants(esdf, graph, config);
  EXPECT_EQ(CountComponents(graph), 1u);
  // Every voxel that clears the radius (not just the candidates) is near a vertex: within the
  // spacing plus the step to the nearest candidate.
  double worst = 0.0;
  for (const Vector3d& c : Traversable(esdf, config.robot_radius_m)) {
    const std::vector<uint32_t> near = graph.VerticesWithin(c, 2.0);
    ASSERT_FALSE(near.empty()) << c.transpose();
    worst = std::max(worst, (graph.vertex(near.front()).p_M - c).norm());
  }
  EXPECT_LE(worst, config.vertex_spacing_m + kVoxelM * std::sqrt(3.0));
  // The centre of the room has vertices on a 1 m lattice (one per cell).
  EXPECT_FALSE(graph.VerticesWithin({5.0, 5.0, 1.5}, 0.9).empty());
  std::cout << "room 10 x 10 m: " << stats.candidate_voxels << " candidate voxels, "
            << graph.num_vertices() << " vertices (" << stats.bridge_vertices << " bridges), "
            << graph.num_edges() << " edges, worst distance to a vertex " << worst << " m"
            << std::endl;
}

TEST(SkeletonTest, CorridorTooNarrowForTheRadiusHasNoVertices) {
  SkeletonConfig config;
  config.robot_radius_m = 1.1;
  // 2.2 m wide: the centre line is 1.2 m from the walls' voxel centres, below 1.1 m plus the
  // half-diagonal.
  const voxel::EsdfLayer esdf = MakeEsdf({0, 0, 0}, {59, 10, 14}, Corridor(11));
  SkeletonStats stats;
  EXPECT_TRUE(BuildSkeleton(esdf, config, &stats).empty());
  EXPECT_EQ(stats.candidate_voxels, 0u);
  // A smaller robot fits.
  config.robot_radius_m = 0.8;
  const SkeletonGraph graph = BuildSkeleton(esdf, config);
  EXPECT_GT(graph.num_vertices(), 5u);
  ExpectSkeletonInvariants(esdf, graph, config);
  EXPECT_EQ(CountComponents(graph), 1u);
}

TEST(SkeletonTest, UnknownSpaceIsAnObstacle) {
  const SkeletonConfig config;
  // The 10 x 10 m room with an unobserved pillar-shaped pocket and its +x part (x >= 6 m) never
  // observed.
  const FreeShape pocket = InBox({10, 20, 0}, {14, 24, 14});
  const FreeShape observed = [&](const VoxelIndex& v) { return v.x() < 30 && !pocket(v); };
  const voxel::TsdfLayer tsdf =
      MakeTsdf({0, 0, 0}, {49, 49, 14}, InBox({0, 0, 0}, {49, 49, 14}), false, observed);
  const voxel::EsdfLayer esdf = MakeEsdf(tsdf);
  const SkeletonGraph graph = BuildSkeleton(esdf, config);
  ASSERT_GT(graph.num_vertices(), 0u);
  ExpectSkeletonInvariants(esdf, graph, config);
  const double r = config.robot_radius_m;
  for (const SkeletonVertex& v : graph.vertices()) {
    // Nothing within r of the pocket's voxel centres (x in [2.1, 2.9], y in [4.1, 4.9]).
    const Vector3d nearest(std::clamp(v.p_M.x(), 2.1, 2.9), std::clamp(v.p_M.y(), 4.1, 4.9),
                           v.p_M.z());
    EXPECT_GE((v.p_M - nearest).norm(), r) << v.p_M.transpose();
    EXPECT_LE(v.p_M.x(), 6.0 - r) << v.p_M.transpose();  // the unobserved half starts at 6 m
  }
  // Without the conservative field nothing counts as free for the skeleton.
  EXPECT_TRUE(BuildSkeleton(MakeEsdf(tsdf, /*conservative=*/false), config).empty());
}

TEST(SkeletonTest, BridgesJoinVerticesThatDoNotSeeEachOther) {
  // A thin diagonal corridor (about 2.7 m wide across) and edges no longer than the spacing:
  // neighbouring cells' vertices are often more than 1 m apart or out of sight, and only the
  // bridges through adjacent candidates keep the band in one piece.
  SkeletonConfig config;
  config.robot_radius_m = 1.1;
  config.max_edge_length_m = config.vertex_spacing_m;
  const FreeShape shape = [](const VoxelIndex& v) {
    return v.x() >= 0 && v.x() < 60 && v.z() >= 0 && v.z() < 15 && std::abs(v.x() - v.y()) <= 9;
  };
  const voxel::EsdfLayer esdf = MakeEsdf({0, -9, 0}, {59, 68, 14}, shape);
  SkeletonStats stats;
  const SkeletonGraph graph = BuildSkeleton(esdf, config, &stats);
  ExpectSkeletonInvariants(esdf, graph, config);
  ASSERT_EQ(CountVoxelComponents(Candidates(esdf, config.robot_radius_m)), 1u);
  EXPECT_GT(stats.bridge_vertices, 0u);
  EXPECT_EQ(CountComponents(graph), 1u);
  std::cout << "diagonal corridor, edges <= 1 m: " << stats.candidate_voxels
            << " candidate voxels, " << graph.num_vertices() << " vertices ("
            << stats.bridge_vertices << " bridges), " << graph.num_edges() << " edges" << std::endl;
}

TEST(SkeletonTest, DoesNotDependOnHashOrder) {
  const SkeletonConfig config;
  const FreeShape leg_x = InBox({-20, -7, 0}, {29, 7, 14});
  const FreeShape leg_y = InBox({10, -7, 0}, {24, 39, 14});
  const FreeShape shape = [&](const VoxelIndex& v) { return leg_x(v) || leg_y(v); };
  const voxel::EsdfLayer a = MakeEsdf(MakeTsdf({-20, -7, 0}, {29, 39, 14}, shape, false));
  const voxel::EsdfLayer b = MakeEsdf(MakeTsdf({-20, -7, 0}, {29, 39, 14}, shape, true));
  const SkeletonGraph ga = BuildSkeleton(a, config);
  const SkeletonGraph gb = BuildSkeleton(b, config);
  ASSERT_GT(ga.num_vertices(), 10u);
  EXPECT_TRUE(SameGraph(ga, gb));
  EXPECT_TRUE(SameGraph(ga, BuildSkeleton(a, config)));
  ExpectSkeletonInvariants(a, ga, config);
  EXPECT_EQ(CountComponents(ga), 1u);
}

TEST(SkeletonTest, GraphRowsAndRadiusQueries) {
  std::vector<SkeletonVertex> vertices;
  vertices.reserve(40);
  for (int i = 0; i < 40; ++i) {
    vertices.push_back({Vector3d(0.37 * i - 5.0, std::sin(i) * 3.0, 0.1 * (i % 7)), 1.5f});
  }
  const std::vector<std::pair<uint32_t, uint32_t>> edges = {{0, 1}, {1, 0}, {3, 1},
                                                            {1, 2}, {0, 1}, {39, 5}};
  const SkeletonGraph graph(vertices, edges, 1.1);
  EXPECT_EQ(graph.num_edges(), 4u);  // duplicates merged, either order
  ASSERT_EQ(graph.Neighbours(1).size(), 3u);
  EXPECT_EQ(graph.Neighbours(1)[0].to, 0u);
  EXPECT_EQ(graph.Neighbours(1)[1].to, 2u);
  EXPECT_EQ(graph.Neighbours(1)[2].to, 3u);
  EXPECT_EQ(graph.Neighbours(39)[0].to, 5u);
  EXPECT_NEAR(graph.Neighbours(39)[0].length_m, (vertices[39].p_M - vertices[5].p_M).norm(), 1e-12);
  EXPECT_TRUE(graph.Neighbours(20).empty());
  const std::vector<uint32_t> components = graph.Components();
  EXPECT_EQ(components[0], 0u);
  EXPECT_EQ(components[3], 0u);
  EXPECT_EQ(components[4], 1u);  // alone
  EXPECT_EQ(components[5], 2u);
  EXPECT_EQ(components[39], 2u);
  // Radius queries agree with brute force, sorted by distance.
  for (const Vector3d& p : {Vector3d(0, 0, 0), Vector3d(-4.0, 2.0, 0.3), Vector3d(9, -3, 0)}) {
    for (double radius : {0.0, 0.5, 1.7, 3.0, 40.0}) {
      std::vector<std::pair<double, uint32_t>> expected;
      for (uint32_t v = 0; v < vertices.size(); ++v) {
        const double d2 = (vertices[v].p_M - p).squaredNorm();
        if (d2 <= radius * radius) expected.emplace_back(d2, v);
      }
      std::sort(expected.begin(), expected.end());
      std::vector<uint32_t> ids;
      ids.reserve(expected.size());
      for (const auto& [d2, v] : expected) ids.push_back(v);
      EXPECT_EQ(graph.VerticesWithin(p, radius), ids) << p.transpose() << " r " << radius;
      // Capped: the nearest ones of the same order.
      for (const size_t cap : {size_t{0}, size_t{1}, size_t{3}}) {
        const std::vector<uint32_t> nearest(ids.begin(), ids.begin() + std::min(cap, ids.size()));
        EXPECT_EQ(graph.VerticesWithin(p, radius, cap), nearest)
            << p.transpose() << " r " << radius << " cap " << cap;
      }
    }
  }
}

TEST(SkeletonDeathTest, BadEdgesAndConfigsAbort) {
  const std::vector<SkeletonVertex> vertices(3);
  const std::vector<std::pair<uint32_t, uint32_t>> loop = {{1, 1}};
  const std::vector<std::pair<uint32_t, uint32_t>> out_of_range = {{0, 3}};
  EXPECT_DEATH(SkeletonGraph(vertices, loop, 1.0), "self-loop or out of range");
  EXPECT_DEATH(SkeletonGraph(vertices, out_of_range, 1.0), "self-loop or out of range");
  SkeletonConfig config;
  config.max_edge_length_m = 0.5;
  const voxel::EsdfLayer esdf{voxel::LayerConfig{}};
  EXPECT_DEATH(BuildSkeleton(esdf, config), "max_edge_length_m");
}

TEST(SkeletonTest, ConfigValidationNamesFieldAndBound) {
  EXPECT_TRUE(ValidateConfig(SkeletonConfig{}).ok());
  SkeletonConfig config;
  config.robot_radius_m = -1.0;
  config.vertex_spacing_m = std::numeric_limits<double>::quiet_NaN();
  config.max_edge_length_m = 100.0;
  const ConfigErrors errors = ValidateConfig(config, "skeleton");
  ASSERT_EQ(errors.errors().size(), 3u) << errors.ToString();
  EXPECT_EQ(errors.errors()[0].path, "skeleton.robot_radius_m");
  EXPECT_EQ(errors.errors()[0].message, "-1: must be in (0, 10]");
  EXPECT_EQ(errors.errors()[1].path, "skeleton.vertex_spacing_m");
  EXPECT_EQ(errors.errors()[2].path, "skeleton.max_edge_length_m");
}

// The real thing: the sliding window after 20 s of the maze route, its conservative ESDF.
TEST(SkeletonTest, MazeWindowSkeletonIsConnectedWhereTheFreeSpaceIs) {
  sliding_window::SlidingWindow window(sliding_window::test::WindowConfig("time"));
  ASSERT_NO_FATAL_FAILURE(sliding_window::test::FlyMazeRoute(20.0, [&](const auto& scan) {
    ASSERT_TRUE(window.AddScan(scan.stamp, scan.T_O_S, scan.points_S).ok());
  }));
  const voxel::EsdfLayer esdf = MakeEsdf(window.tsdf());
  const SkeletonConfig config;
  SkeletonStats stats;
  const SkeletonGraph graph = BuildSkeleton(esdf, config, &stats);
  ASSERT_GT(graph.num_vertices(), 20u);
  ExpectSkeletonInvariants(esdf, graph, config);
  const size_t voxel_components = CountVoxelComponents(Candidates(esdf, config.robot_radius_m));
  // A straight edge may join candidate sets that touch only through near-candidates, so the
  // graph can have fewer components, never more.
  EXPECT_LE(CountComponents(graph), voxel_components);
  std::cout << "maze window (20 s): " << esdf.num_blocks() << " blocks, " << stats.candidate_voxels
            << " candidate voxels in " << voxel_components << " 18-connected pieces, "
            << graph.num_vertices() << " vertices (" << stats.bridge_vertices << " bridges), "
            << graph.num_edges() << " edges, " << CountComponents(graph) << " components"
            << std::endl;
}

}  // namespace
}  // namespace glocal::frontiers
