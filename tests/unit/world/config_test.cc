#include <gtest/gtest.h>

#include <numbers>
#include <string>

#include "glocal/common/config.h"
#include "glocal/world/world.h"

namespace glocal::world {
namespace {

// The message of the error at `path`, or "" when there is none.
std::string ErrorAt(const ConfigErrors& errors, const std::string& path) {
  for (const ConfigError& e : errors.errors()) {
    if (e.path == path) return e.message;
  }
  return "";
}

WorldConfig Generated(const std::string& type) {
  WorldConfig c;
  c.generator.type = type;
  return c;
}

TEST(WorldConfigTest, DefaultGeneratedConfigsAreValid) {
  for (const char* type : {"maze", "tunnels", "room"}) {
    const ConfigErrors errors = ValidateConfig(Generated(type), "world");
    EXPECT_TRUE(errors.ok()) << type << "\n" << errors.ToString();
  }
}

TEST(WorldConfigTest, ExactlyOneOfMeshAndGenerator) {
  const ConfigErrors neither = ValidateConfig(WorldConfig{}, "world");
  EXPECT_NE(ErrorAt(neither, "world.mesh").find("neither mesh nor generator.type"),
            std::string::npos)
      << neither.ToString();

  WorldConfig both = Generated("maze");
  both.mesh = "cave.ply";
  both.bounds.min = {-1, -1, -1};
  both.bounds.max = {1, 1, 1};
  both.start.position = {0, 0, 0};
  const ConfigErrors e = ValidateConfig(both, "world");
  const std::string message = ErrorAt(e, "world.mesh");
  EXPECT_NE(message.find("'cave.ply'"), std::string::npos) << e.ToString();
  EXPECT_NE(message.find("'maze'"), std::string::npos) << e.ToString();
  EXPECT_NE(message.find("exactly one"), std::string::npos) << e.ToString();
}

TEST(WorldConfigTest, GeneratorTypeMustBeKnown) {
  const ConfigErrors e = ValidateConfig(Generated("cave"), "world");
  EXPECT_NE(ErrorAt(e, "world.generator.type").find("maze, tunnels, room"), std::string::npos)
      << e.ToString();
}

TEST(WorldConfigTest, MeshWorldNeedsBoundsAndStart) {
  WorldConfig c;
  c.mesh = "cave.ply";
  c.generator.write_ply = "out.ply";
  const ConfigErrors e = ValidateConfig(c, "world");
  EXPECT_NE(ErrorAt(e, "world.bounds").find("required for a mesh world"), std::string::npos)
      << e.ToString();
  EXPECT_NE(ErrorAt(e, "world.start.position").find("required for a mesh world"), std::string::npos)
      << e.ToString();
  EXPECT_NE(ErrorAt(e, "world.generator.write_ply").find("only for generated worlds"),
            std::string::npos)
      << e.ToString();

  c.generator.write_ply.clear();
  c.bounds.min = {-1, -1, -1};
  c.bounds.max = {1, 1, 1};
  c.start.position = {0, 0, 0};
  EXPECT_TRUE(ValidateConfig(c, "world").ok()) << ValidateConfig(c, "world").ToString();
}

TEST(WorldConfigTest, VectorSizes) {
  WorldConfig c = Generated("room");
  c.T_W_mesh.translation = {1, 2};
  c.T_W_mesh.rpy_deg = {0, 0, 0, 0};
  c.start.position = {1};
  const ConfigErrors e = ValidateConfig(c, "world");
  EXPECT_EQ(ErrorAt(e, "world.T_W_mesh.translation"), "list of 2: must be [x, y, z]");
  EXPECT_EQ(ErrorAt(e, "world.T_W_mesh.rpy_deg"), "list of 4: must be [roll, pitch, yaw]");
  EXPECT_NE(ErrorAt(e, "world.start.position").find("list of 1"), std::string::npos)
      << e.ToString();
}

TEST(WorldConfigTest, BoundsBothOrNeitherAndOrdered) {
  WorldConfig c = Generated("room");
  c.bounds.min = {0, 0, 0};
  ConfigErrors e = ValidateConfig(c, "world");
  EXPECT_NE(ErrorAt(e, "world.bounds.max").find("missing while min is set"), std::string::npos)
      << e.ToString();

  c.bounds.max = {1, 1};
  e = ValidateConfig(c, "world");
  EXPECT_EQ(ErrorAt(e, "world.bounds.max"), "list of 2: must be [x, y, z]");

  c.bounds.max = {1, -1, 0};
  e = ValidateConfig(c, "world");
  EXPECT_EQ(ErrorAt(e, "world.bounds.min[0]"), "");
  EXPECT_EQ(ErrorAt(e, "world.bounds.min[1]"), "0: must be < max on y (-1)");
  EXPECT_EQ(ErrorAt(e, "world.bounds.min[2]"), "0: must be < max on z (0)");
}

TEST(WorldConfigTest, ScaleClearanceAndYaw) {
  WorldConfig c = Generated("maze");
  c.scale = 0.0;
  c.start_clearance_m = -1.0;
  c.start.yaw = 1.0;  // without a position
  const ConfigErrors e = ValidateConfig(c, "world");
  EXPECT_EQ(ErrorAt(e, "world.scale"), "0: must be > 0");
  EXPECT_EQ(ErrorAt(e, "world.start_clearance_m"), "-1: must be >= 0");
  EXPECT_NE(ErrorAt(e, "world.start.yaw").find("without start.position"), std::string::npos)
      << e.ToString();
}

TEST(WorldConfigTest, MazeParameters) {
  WorldConfig c = Generated("maze");
  c.generator.maze.min_corridor_width_m = 3.0;
  c.generator.maze.max_corridor_width_m = 2.0;
  c.generator.maze.loop_fraction = 1.5;
  c.generator.maze.height_m = -1;
  ConfigErrors e = ValidateConfig(c, "world");
  EXPECT_EQ(ErrorAt(e, "world.generator.maze.max_corridor_width_m"),
            "2: must be >= min_corridor_width_m (3)");
  EXPECT_EQ(ErrorAt(e, "world.generator.maze.loop_fraction"), "1.5: must be in [0, 1]");
  EXPECT_EQ(ErrorAt(e, "world.generator.maze.height_m"), "-1: must be > 0");

  // 5 m: one 4.4 m corridor is too wide, two 2.05 m ones too narrow.
  c.generator.maze = MazeConfig{};
  c.generator.maze.size_y_m = 5.0;
  e = ValidateConfig(c, "world");
  EXPECT_NE(ErrorAt(e, "world.generator.maze.size_y_m").find("no whole number of corridors"),
            std::string::npos)
      << e.ToString();
  EXPECT_EQ(ErrorAt(e, "world.generator.maze.size_x_m"), "");
}

TEST(WorldConfigTest, TunnelsParameters) {
  WorldConfig c = Generated("tunnels");
  c.generator.tunnels.min_diameter_m = 5.0;
  c.generator.tunnels.max_diameter_m = 4.0;
  c.generator.tunnels.junctions = 2;
  c.generator.tunnels.dead_ends = -1;
  ConfigErrors e = ValidateConfig(c, "world");
  EXPECT_EQ(ErrorAt(e, "world.generator.tunnels.max_diameter_m"),
            "4: must be >= min_diameter_m (5)");
  EXPECT_EQ(ErrorAt(e, "world.generator.tunnels.junctions"), "2: must be in [3, 1000]");
  EXPECT_EQ(ErrorAt(e, "world.generator.tunnels.dead_ends"), "-1: must be in [0, 1000]");

  c.generator.tunnels = TunnelsConfig{};
  c.generator.tunnels.surface_resolution_m = 1.0;
  c.generator.tunnels.size_z_m = 5.0;
  e = ValidateConfig(c, "world");
  EXPECT_NE(
      ErrorAt(e, "world.generator.tunnels.surface_resolution_m").find("min_diameter_m / 4 = 0.75"),
      std::string::npos)
      << e.ToString();

  c.generator.tunnels.surface_resolution_m = 0.5;
  e = ValidateConfig(c, "world");
  EXPECT_EQ(ErrorAt(e, "world.generator.tunnels.size_z_m"),
            "5: must be >= max_diameter_m (6) for the widest tube to fit");
}

TEST(WorldConfigTest, RoomParameters) {
  WorldConfig c = Generated("room");
  c.generator.room.pillar_size_m = 4.0;
  const ConfigErrors e = ValidateConfig(c, "world");
  EXPECT_NE(ErrorAt(e, "world.generator.room.pillar_size_m").find("leave room around it"),
            std::string::npos)
      << e.ToString();
}

TEST(PoseConfigTest, ToTransformIsRzRyRxInDegrees) {
  PoseConfig p;
  p.translation = {1, 2, 3};
  p.rpy_deg = {0, 0, 90};
  Transform T = p.ToTransform();
  EXPECT_TRUE((T * Vector3(1, 0, 0)).isApprox(Vector3(1, 3, 3), 1e-12));

  // Roll first, then yaw: z -> -y (roll 90) -> x (yaw 90).
  p.translation = {0, 0, 0};
  p.rpy_deg = {90, 0, 90};
  T = p.ToTransform();
  EXPECT_TRUE((T * Vector3(0, 0, 1)).isApprox(Vector3(1, 0, 0), 1e-12));
  // Pitch 90 turns x down: x -> -z.
  p.rpy_deg = {0, 90, 0};
  EXPECT_TRUE((p.ToTransform() * Vector3(1, 0, 0)).isApprox(Vector3(0, 0, -1), 1e-12));
}

}  // namespace
}  // namespace glocal::world
