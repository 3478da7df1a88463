#include "glocal/voxel/export.h"

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "glocal/common/random.h"
#include "glocal/world/mesh.h"

namespace glocal::voxel {
namespace {

class TempFile {
 public:
  explicit TempFile(const std::string& suffix) {
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(name.begin(), name.end(), '/', '_');
    path_ = std::filesystem::temp_directory_path() /
            ("glocal_voxel_" + std::to_string(::getpid()) + "_" + name + suffix);
  }
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// A directory that does not exist, so nothing can be created in it (even as root).
const std::filesystem::path kUnwritable = "/nonexistent_glocal_dir/sub/map";

std::vector<Eigen::Vector3f> RandomPoints(size_t n) {
  Rng rng(7, "export_test");
  std::vector<Eigen::Vector3f> points;
  for (size_t i = 0; i < n; ++i) {
    points.emplace_back(static_cast<float>(rng.Uniform(-50, 50)),
                        static_cast<float>(rng.Uniform(-50, 50)),
                        static_cast<float>(rng.Uniform(-5, 5)));
  }
  return points;
}

// A few voxels in two blocks, one of them at negative indices, plus an allocated block with
// no observed voxel.
TsdfLayer SmallLayer() {
  TsdfLayer layer(LayerConfig{});
  const Grid& grid = layer.grid();
  const std::vector<std::pair<VoxelIndex, double>> voxels = {
      {{3, 4, 5}, 0.125}, {{0, 0, 0}, -0.5}, {{-1, -17, 2}, 0.3}, {{-16, -1, -1}, -0.0625}};
  for (const auto& [v, d] : voxels) {
    TsdfBlock& block = layer.Allocate(grid.BlockOf(v));
    TsdfVoxel& voxel = block.at(grid.Linear(grid.LocalOf(v)));
    voxel.observations = 2;
    voxel.weight = 2 * kWeightScale;
    voxel.weighted_distance = std::llround(d * kDistanceScale) * 2 * int64_t{kWeightScale};
    ++block.used;
  }
  layer.Allocate(BlockIndex(5, 5, 5));
  return layer;
}

// A sphere of radius 1 m written directly (distance quantized and truncated, unit weight).
TsdfLayer SphereLayer() {
  TsdfLayer layer(LayerConfig{});
  const Grid& grid = layer.grid();
  const Eigen::Vector3d centre(0.3, -0.2, 0.1);
  for (int32_t z = -10; z < 10; ++z) {
    for (int32_t y = -10; y < 10; ++y) {
      for (int32_t x = -10; x < 10; ++x) {
        const VoxelIndex v(x, y, z);
        const double d = std::min((grid.Center(v) - centre).norm() - 1.0, 0.6);
        if (d < -0.6) continue;
        TsdfBlock& block = layer.Allocate(grid.BlockOf(v));
        TsdfVoxel& voxel = block.at(grid.Linear(grid.LocalOf(v)));
        voxel.observations = 1;
        voxel.weight = kWeightScale;
        voxel.weighted_distance = std::llround(d * kDistanceScale) * int64_t{kWeightScale};
        ++block.used;
      }
    }
  }
  return layer;
}

TEST(ExportTest, PcdRoundTripBinaryAndAscii) {
  const std::vector<Eigen::Vector3f> points = RandomPoints(1000);
  for (const bool binary : {true, false}) {
    TempFile file(binary ? ".bin.pcd" : ".ascii.pcd");
    const Status written = WritePcd(points, file.path(), binary);
    ASSERT_TRUE(written.ok()) << written.reason();
    pcl::PointCloud<pcl::PointXYZ> cloud;
    ASSERT_EQ(pcl::io::loadPCDFile(file.path().string(), cloud), 0);
    ASSERT_EQ(cloud.size(), points.size());
    // Binary is exact; ASCII keeps 8 significant digits.
    const float tolerance = binary ? 0.0f : 1e-5f;
    for (size_t i = 0; i < points.size(); ++i) {
      EXPECT_LE((cloud[i].getVector3fMap() - points[i]).cwiseAbs().maxCoeff(), tolerance) << i;
    }
  }
}

TEST(ExportTest, EmptyPcdReadsBackEmpty) {
  TempFile file(".pcd");
  ASSERT_TRUE(WritePcd({}, file.path()).ok());
  pcl::PointCloud<pcl::PointXYZ> cloud;
  ASSERT_EQ(pcl::io::loadPCDFile(file.path().string(), cloud), 0);
  EXPECT_TRUE(cloud.empty());
}

TEST(ExportTest, TsdfPcdHoldsObservedVoxelCentresWithTheirDistance) {
  const TsdfLayer layer = SmallLayer();
  TempFile file(".pcd");
  const Status written = WriteTsdfPcd(layer, file.path());
  ASSERT_TRUE(written.ok()) << written.reason();
  pcl::PointCloud<pcl::PointXYZI> cloud;
  ASSERT_EQ(pcl::io::loadPCDFile(file.path().string(), cloud), 0);

  // Blocks in IndexLess order (z first): (-1, -1, -1), (-1, -2, 0), (0, 0, 0).
  const Grid& grid = layer.grid();
  const std::vector<std::pair<VoxelIndex, float>> expected = {
      {{-16, -1, -1}, -0.0625f}, {{-1, -17, 2}, 0.3f}, {{0, 0, 0}, -0.5f}, {{3, 4, 5}, 0.125f}};
  ASSERT_EQ(cloud.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(cloud[i].getVector3fMap(), grid.Center(expected[i].first).cast<float>()) << i;
    EXPECT_NEAR(cloud[i].intensity, expected[i].second, 1.0f / kDistanceScale) << i;
    EXPECT_EQ(cloud[i].intensity, layer.FindVoxel(expected[i].first)->distance_m()) << i;
  }
}

TEST(ExportTest, MeshPlyRoundTrip) {
  const TsdfLayer layer = SphereLayer();
  const world::TriangleMesh mesh = ExtractMesh(layer, MeshConfig{});
  ASSERT_FALSE(mesh.empty());
  TempFile file(".ply");
  const Status written = WriteMeshPly(layer, MeshConfig{}, file.path());
  ASSERT_TRUE(written.ok()) << written.reason();
  const Result<world::TriangleMesh> loaded = world::LoadMesh(file.path());
  ASSERT_TRUE(loaded.ok()) << loaded.reason();
  ASSERT_EQ(loaded->triangles.size(), mesh.triangles.size());
  // The loader may re-index vertices; compare the triangles' corners in order.
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int32_t c = 0; c < 3; ++c) {
      EXPECT_EQ(loaded->vertices[loaded->triangles[t][c]], mesh.vertices[mesh.triangles[t][c]]);
    }
  }
}

TEST(ExportTest, UnwritablePathGivesAnErrorNamingIt) {
  const std::vector<Eigen::Vector3f> points = RandomPoints(10);
  const TsdfLayer layer = SmallLayer();
  for (const bool binary : {true, false}) {
    const Status s = WritePcd(points, kUnwritable.string() + ".pcd", binary);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.reason().find(kUnwritable.string() + ".pcd"), std::string::npos) << s.reason();
  }
  const Status tsdf = WriteTsdfPcd(layer, kUnwritable.string() + "_tsdf.pcd");
  ASSERT_FALSE(tsdf.ok());
  EXPECT_NE(tsdf.reason().find(kUnwritable.string() + "_tsdf.pcd"), std::string::npos)
      << tsdf.reason();
  const Status ply = WriteMeshPly(SphereLayer(), MeshConfig{}, kUnwritable.string() + ".ply");
  ASSERT_FALSE(ply.ok());
  EXPECT_NE(ply.reason().find(kUnwritable.string() + ".ply"), std::string::npos) << ply.reason();
  // SmallLayer's voxels are isolated, so its mesh is empty: that is an error too (named).
  const Status empty_mesh = WriteMeshPly(layer, MeshConfig{}, "/tmp/never_written.ply");
  ASSERT_FALSE(empty_mesh.ok());
  EXPECT_NE(empty_mesh.reason().find("/tmp/never_written.ply"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists("/tmp/never_written.ply"));
}

}  // namespace
}  // namespace glocal::voxel
