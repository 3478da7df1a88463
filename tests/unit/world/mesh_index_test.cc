#include "glocal/world/mesh_index.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "glocal/common/random.h"
#include "glocal/world/generators.h"
#include "glocal/world/world.h"
#include "test_util.h"

namespace glocal::world {
namespace {

using testing::MakeIndex;
using testing::OneTriangle;
using testing::RandomDirection;
using testing::Sample;

TEST(MeshIndexTest, RejectsBadMeshes) {
  Result<MeshIndex> r = MeshIndex::Create(TriangleMesh());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.reason().find("no triangles"), std::string::npos) << r.reason();

  TriangleMesh bad_index = Sample();
  bad_index.triangles[5] = Eigen::Vector3i(0, 1, 99);
  r = MeshIndex::Create(bad_index);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.reason().find("triangle 5 refers to vertex 99"), std::string::npos) << r.reason();

  TriangleMesh nan_vertex = Sample();
  nan_vertex.vertices[3].x() = std::numeric_limits<float>::quiet_NaN();
  r = MeshIndex::Create(nan_vertex);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.reason().find("vertex 3 is not finite"), std::string::npos) << r.reason();

  const Result<MeshIndex> good = MeshIndex::Create(Sample());
  ASSERT_TRUE(good.ok()) << good.reason();
  EXPECT_EQ(good->num_triangles(), Sample().triangles.size());
}

TEST(MeshIndexTest, DistanceMatchesBruteForce) {
  TriangleMesh mesh = Sample();
  mesh.Append(ExtrudedPlanMesh({-3, -1, 1, 4}, {-2, 0, 2}, {0, 1, 0, 0, 0, 1}, -1, 2));
  const MeshIndex index = MakeIndex(mesh);
  Rng rng(11, "test/distance");
  for (int i = 0; i < 300; ++i) {
    const Vector3 p(rng.Uniform(-6, 12), rng.Uniform(-4, 12), rng.Uniform(-9, 12));
    const double expected = mesh.DistanceTo(p);
    // The same closest-point routine on the same float vertices: equal up to rounding.
    EXPECT_NEAR(index.Distance(p), expected, 1e-9);
    // Bounded queries report the bound when nothing is closer.
    EXPECT_NEAR(index.Distance(p, 0.5 * expected), 0.5 * expected, 1e-9);
    EXPECT_NEAR(index.Distance(p, 2.0 * expected), expected, 1e-9);
  }
}

TEST(MeshIndexTest, RaycastMatchesBruteForce) {
  TriangleMesh mesh = Sample();
  const MeshIndex index = MakeIndex(mesh);
  Rng rng(12, "test/rays");
  int hits = 0;
  for (int i = 0; i < 500; ++i) {
    const Vector3 origin(rng.Uniform(-3, 4), rng.Uniform(-2, 3), rng.Uniform(-1, 4));
    const Vector3 d = RandomDirection(rng);
    const std::optional<double> expected = testing::BruteForceRaycast(mesh, origin, d);
    const std::optional<RayHit> hit = index.Raycast(origin, 3.0 * d, 1e3);
    ASSERT_EQ(hit.has_value(), expected.has_value()) << i;
    if (!hit) continue;
    ++hits;
    EXPECT_NEAR(hit->distance_m, *expected, 1e-4);
    const bool inside_box =
        Eigen::AlignedBox3d(Vector3(-1.25, -0.5, 0.0), Vector3(2.0, 1.5, 3.125)).contains(origin);
    if (inside_box) {
      EXPECT_FALSE(hit->front_face);  // the box faces point outwards
    }
  }
  EXPECT_GT(hits, 100);
  EXPECT_FALSE(index.Raycast(Vector3(0, 0, 100), Vector3::UnitZ(), 1e3).has_value());
  // The box top is 6.875 below (0, 0, 10): out of a 6 m ray's reach.
  EXPECT_FALSE(index.Raycast(Vector3(0, 0, 10), -Vector3::UnitZ(), 6.0).has_value());
  const std::optional<RayHit> top = index.Raycast(Vector3(0, 0, 10), -Vector3::UnitZ(), 7.0);
  ASSERT_TRUE(top.has_value());
  EXPECT_NEAR(top->distance_m, 10.0 - 3.125, 1e-5);
  EXPECT_TRUE(top->front_face);
  const std::optional<RayHit> unbounded =
      index.Raycast(Vector3(0, 0, 10), -Vector3::UnitZ(), std::numeric_limits<double>::infinity());
  ASSERT_TRUE(unbounded.has_value());
  EXPECT_EQ(unbounded->distance_m, top->distance_m);
}

TEST(MeshIndexTest, CastManyMatchesRaycastAndReportsMissesAsInfinity) {
  // One triangle in the plane x = 2: most directions miss.
  TriangleMesh wall;
  wall.vertices = {{2.0f, -1.0f, -1.0f}, {2.0f, 1.0f, -1.0f}, {2.0f, 0.0f, 1.0f}};
  wall.triangles = {{0, 1, 2}};
  const MeshIndex index = MakeIndex(wall);
  Rng rng(3, "test/cast_many");
  std::vector<Eigen::Vector3f> directions;
  for (int i = 0; i < 37; ++i) directions.push_back(RandomDirection(rng).cast<float>());
  directions.push_back(Eigen::Vector3f::UnitX());  // the last, partial packet
  std::vector<float> ranges(directions.size());
  const Vector3 origin(0.0, 0.0, 0.0);
  index.CastMany(origin, directions, 10.0, ranges);
  int hits = 0;
  for (size_t i = 0; i < directions.size(); ++i) {
    const std::optional<RayHit> single = index.Raycast(origin, directions[i].cast<double>(), 10.0);
    if (single) {
      ++hits;
      EXPECT_FLOAT_EQ(ranges[i], static_cast<float>(single->distance_m)) << i;
    } else {
      EXPECT_TRUE(std::isinf(ranges[i]) && ranges[i] > 0) << i;
    }
  }
  EXPECT_GE(hits, 1);
  EXPECT_LT(hits, static_cast<int>(directions.size()));
  EXPECT_NEAR(ranges.back(), 2.0f, 1e-6f);

  // Out of range: +inf as well.
  index.CastMany(origin, directions, 1.5, ranges);
  EXPECT_TRUE(std::isinf(ranges.back()));
}

TEST(MeshIndexTest, AgreesWithBruteForceAndSingleRaysInTheMaze) {
  WorldConfig config;
  config.generator.type = "maze";
  const Result<World> maze = BuildWorld(config);
  ASSERT_TRUE(maze.ok()) << maze.reason();
  const MeshIndex index = MakeIndex(maze->mesh);
  Rng rng(13, "test/maze_index");
  const Eigen::AlignedBox3d& box = maze->bounds;
  for (int i = 0; i < 300; ++i) {
    const Vector3 p(rng.Uniform(box.min().x(), box.max().x()),
                    rng.Uniform(box.min().y(), box.max().y()),
                    rng.Uniform(box.min().z(), box.max().z()));
    const double brute = maze->mesh.DistanceTo(p);
    EXPECT_NEAR(index.Distance(p, 2.0), std::min(brute, 2.0), 1e-9) << p.transpose();
  }
  // Packets and single rays agree on every ray of a scan-like fan.
  std::vector<Eigen::Vector3f> directions;
  for (int i = 0; i < 500; ++i) directions.push_back(RandomDirection(rng).cast<float>());
  std::vector<float> ranges(directions.size());
  for (size_t k = 0; k < maze->route.size(); k += std::max<size_t>(1, maze->route.size() / 20)) {
    const Vector3& origin = maze->route[k];
    index.CastMany(origin, directions, 10.5, ranges);
    for (size_t i = 0; i < directions.size(); ++i) {
      const std::optional<RayHit> single =
          index.Raycast(origin, directions[i].cast<double>(), 10.5);
      ASSERT_EQ(single.has_value(), !std::isinf(ranges[i])) << k << " " << i;
      if (single) {
        EXPECT_NEAR(ranges[i], single->distance_m, 1e-5 * single->distance_m);
      }
    }
  }
  // The route keeps its clearance.
  for (const Vector3& p : maze->route) {
    EXPECT_GE(index.Distance(p, 10.0), maze->route_clearance_m - 1e-6);
  }
}

TEST(MeshIndexTest, PolylineClearanceIsTheSampledMinimum) {
  const MeshIndex index = MakeIndex(OneTriangle());
  // Passes 0.3 above the triangle's interior at its lowest.
  const std::vector<Vector3> line = {Vector3(-2, 0.2, 1.0), Vector3(0.2, 0.2, 0.3),
                                     Vector3(3, 0.2, 2.0)};
  EXPECT_NEAR(index.PolylineClearance(line, 0.01), 0.3, 1e-6);
  EXPECT_EQ(index.PolylineClearance({}, 0.1), std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace glocal::world
