#include "glocal/world/world.h"

#include <gtest/gtest.h>

#include <numbers>
#include <string>

#include "glocal/world/generators.h"
#include "glocal/world/mesh_index.h"
#include "test_util.h"

namespace glocal::world {
namespace {

using testing::CanonicalTriangles;
using testing::MaxTriangleDifference;
using testing::TempFile;

WorldConfig Room() {
  WorldConfig c;
  c.generator.type = "room";
  return c;
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(BuildWorldTest, GeneratedRoom) {
  Result<World> w = BuildWorld(Room());
  ASSERT_TRUE(w.ok()) << w.reason();
  EXPECT_EQ(w->description, "room 8x6x3 m, pillar 1 m at x 1.5, 32 triangles");
  EXPECT_TRUE(w->start.position().isZero());
  EXPECT_FALSE(w->route.empty());
}

TEST(BuildWorldTest, InvalidConfigListsEveryError) {
  WorldConfig c = Room();
  c.scale = -1.0;
  c.generator.room.height_m = 0.0;
  Result<World> w = BuildWorld(c);
  ASSERT_FALSE(w.ok());
  EXPECT_TRUE(Contains(w.reason(), "invalid world config")) << w.reason();
  EXPECT_TRUE(Contains(w.reason(), "scale: -1: must be > 0")) << w.reason();
  EXPECT_TRUE(Contains(w.reason(), "generator.room.height_m: 0: must be > 0")) << w.reason();
}

TEST(BuildWorldTest, StartOutsideTheBounds) {
  WorldConfig c = Room();
  c.start.position = {10, 0, 0};
  Result<World> w = BuildWorld(c);
  ASSERT_FALSE(w.ok());
  EXPECT_TRUE(Contains(w.reason(),
                       "start (10, 0, 0) is outside the bounds (-4, -3, -1.5) to "
                       "(4, 3, 1.5)"))
      << w.reason();
}

TEST(BuildWorldTest, StartInsideAnObstacle) {
  WorldConfig c = Room();
  c.start.position = {RoomPillarCentreX(c.generator.room), 0.1, 0.2};
  Result<World> w = BuildWorld(c);
  ASSERT_FALSE(w.ok());
  EXPECT_TRUE(Contains(w.reason(), "start (1.5, 0.1, 0.2) is inside an obstacle")) << w.reason();

  // The same holds in a maze wall: the outer wall at x in [-20, -19.7].
  WorldConfig maze;
  maze.generator.type = "maze";
  maze.start.position = {-19.85, 0.3, 0};
  w = BuildWorld(maze);
  ASSERT_FALSE(w.ok());
  EXPECT_TRUE(Contains(w.reason(), "inside an obstacle")) << w.reason();
}

TEST(BuildWorldTest, StartTooCloseToTheMesh) {
  WorldConfig c = Room();
  c.start.position = {3.8, 0, 0};
  Result<World> w = BuildWorld(c);
  ASSERT_FALSE(w.ok());
  EXPECT_TRUE(Contains(w.reason(),
                       "start (3.8, 0, 0) is only 0.2 m from the mesh, closer than "
                       "start_clearance_m (0.5 m)"))
      << w.reason();
  c.start_clearance_m = 0.1;
  EXPECT_TRUE(BuildWorld(c).ok());
}

TEST(BuildWorldTest, OverridesBoundsAndStart) {
  WorldConfig c = Room();
  c.bounds.min = {-1, -1, -1};
  c.bounds.max = {1, 1, 1};
  c.start.position = {-0.5, 0.5, 0};
  c.start.yaw = 1.0;
  Result<World> w = BuildWorld(c);
  ASSERT_TRUE(w.ok()) << w.reason();
  EXPECT_TRUE(w->bounds.isApprox(Eigen::AlignedBox3d(Vector3(-1, -1, -1), Vector3(1, 1, 1))));
  EXPECT_TRUE(w->start.IsApprox(Pose4Dof(Vector3(-0.5, 0.5, 0), 1.0)));
}

TEST(BuildWorldTest, ScaleAndTransformApplyToEverything) {
  Result<World> plain = GenerateRoom(RoomConfig{});
  ASSERT_TRUE(plain.ok());
  WorldConfig c = Room();
  c.scale = 2.0;
  c.T_W_mesh.translation = {10, -5, 1};
  c.T_W_mesh.rpy_deg = {0, 0, 90};
  Result<World> w = BuildWorld(c);
  ASSERT_TRUE(w.ok()) << w.reason();
  const Transform T = c.T_W_mesh.ToTransform();
  const auto map = [&](const Vector3& p) { return Vector3(T * (2.0 * p)); };

  ASSERT_EQ(w->mesh.vertices.size(), plain->mesh.vertices.size());
  for (size_t i = 0; i < w->mesh.vertices.size(); ++i) {
    EXPECT_TRUE(w->mesh.vertices[i].cast<double>().isApprox(
        map(plain->mesh.vertices[i].cast<double>()), 1e-6));
  }
  ASSERT_EQ(w->route.size(), plain->route.size());
  for (size_t i = 0; i < w->route.size(); ++i) {
    EXPECT_LT((w->route[i] - map(plain->route[i])).norm(), 1e-9);
  }
  // The 8 x 6 room, doubled and turned a quarter: 12 x 16 around (10, -5).
  EXPECT_TRUE(w->bounds.min().isApprox(Vector3(4, -13, -2), 1e-9));
  EXPECT_TRUE(w->bounds.max().isApprox(Vector3(16, 3, 4), 1e-9));
  EXPECT_TRUE(w->start.IsApprox(Pose4Dof(Vector3(10, -5, 1), std::numbers::pi / 2), 1e-9));
  EXPECT_NEAR(w->route_clearance_m, 2.0 * plain->route_clearance_m, 1e-9);
  EXPECT_NEAR(testing::MakeIndex(w->mesh).PolylineClearance(w->route, 0.1), w->route_clearance_m,
              1e-5);
  EXPECT_TRUE(Contains(w->description, "scale 2")) << w->description;
}

TEST(BuildWorldTest, MeshWorldFromFile) {
  Result<World> room = GenerateRoom(RoomConfig{});
  ASSERT_TRUE(room.ok());
  TempFile file(".ply");
  ASSERT_TRUE(WritePly(room->mesh, file.path()).ok());

  WorldConfig c;
  c.mesh = file.str();
  c.T_W_mesh.translation = {0, 0, 1.5};
  c.bounds.min = {-4, -3, 0};
  c.bounds.max = {4, 3, 3};
  c.start.position = {0, 0, 1.5};
  Result<World> w = BuildWorld(c);
  ASSERT_TRUE(w.ok()) << w.reason();
  EXPECT_EQ(w->mesh.triangles.size(), room->mesh.triangles.size());
  EXPECT_TRUE(
      w->mesh.Bounds().isApprox(Eigen::AlignedBox3d(Vector3(-4, -3, 0), Vector3(4, 3, 3)), 1e-6));
  EXPECT_TRUE(w->route.empty());
  EXPECT_EQ(w->description, "mesh '" + file.str() + "', 32 triangles");

  c.mesh = "/nonexistent/cave.ply";
  w = BuildWorld(c);
  ASSERT_FALSE(w.ok());
  EXPECT_TRUE(Contains(w.reason(), "/nonexistent/cave.ply")) << w.reason();
}

TEST(BuildWorldTest, WritesTheGeneratedMesh) {
  TempFile file(".ply");
  WorldConfig c = Room();
  c.generator.write_ply = file.str();
  c.T_W_mesh.translation = {1, 2, 3};
  Result<World> w = BuildWorld(c);
  ASSERT_TRUE(w.ok()) << w.reason();
  Result<TriangleMesh> written = LoadMesh(file.path());
  ASSERT_TRUE(written.ok()) << written.reason();
  EXPECT_LE(MaxTriangleDifference(CanonicalTriangles(w->mesh), CanonicalTriangles(*written)), 1e-6);

  c.generator.write_ply = "/nonexistent/dir/world.ply";
  w = BuildWorld(c);
  ASSERT_FALSE(w.ok());
  EXPECT_TRUE(Contains(w.reason(), "/nonexistent/dir/world.ply")) << w.reason();
}

TEST(BuildWorldTest, GeneratorFailureIsReported) {
  WorldConfig c = Room();
  c.generator.room.height_m = 1.0;
  Result<World> w = BuildWorld(c);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.reason().rfind("cannot generate the world: room: the route", 0), 0u) << w.reason();
}

}  // namespace
}  // namespace glocal::world
