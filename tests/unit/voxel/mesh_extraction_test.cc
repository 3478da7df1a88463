#include "glocal/voxel/mesh_extraction.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <numbers>
#include <set>
#include <utility>
#include <vector>

#include "glocal/common/config.h"

namespace glocal::voxel {
namespace {

constexpr double kTruncationM = 0.6;

using Sdf = std::function<double(const Eigen::Vector3d&)>;

// Writes sdf at the centre of every voxel of [min, max] (voxel indices, inclusive) as one
// observation of unit weight, truncated like the integrator: above +truncation clamped, below
// -truncation left unobserved. `reverse` visits the voxels in the opposite order.
void WriteSdf(TsdfLayer& layer, const Eigen::Vector3i& min, const Eigen::Vector3i& max,
              const Sdf& sdf, bool reverse = false) {
  const Grid& grid = layer.grid();
  std::vector<VoxelIndex> voxels;
  for (int32_t z = min.z(); z <= max.z(); ++z) {
    for (int32_t y = min.y(); y <= max.y(); ++y) {
      for (int32_t x = min.x(); x <= max.x(); ++x) voxels.emplace_back(x, y, z);
    }
  }
  if (reverse) std::reverse(voxels.begin(), voxels.end());
  for (const VoxelIndex& v : voxels) {
    const double d = sdf(grid.Center(v));
    if (d < -kTruncationM) continue;
    TsdfBlock& block = layer.Allocate(grid.BlockOf(v));
    TsdfVoxel& voxel = block.at(grid.Linear(grid.LocalOf(v)));
    voxel.observations = 1;
    voxel.weight = kWeightScale;
    voxel.weighted_distance =
        std::llround(std::min(d, kTruncationM) * kDistanceScale) * int64_t{kWeightScale};
    ++block.used;
  }
}

Sdf Sphere(const Eigen::Vector3d& centre, double radius) {
  return [centre, radius](const Eigen::Vector3d& p) { return (p - centre).norm() - radius; };
}

// Voxel index box that holds a sphere and its truncation band.
std::pair<Eigen::Vector3i, Eigen::Vector3i> SphereBox(const Grid& grid,
                                                      const Eigen::Vector3d& centre,
                                                      double radius) {
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(radius + kTruncationM + 0.5);
  return {grid.VoxelOf(centre - margin), grid.VoxelOf(centre + margin)};
}

Eigen::Vector3d Normal(const world::TriangleMesh& mesh, const Eigen::Vector3i& t) {
  const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
  const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
  const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
  return (b - a).cross(c - a);
}

Eigen::Vector3d Centroid(const world::TriangleMesh& mesh, const Eigen::Vector3i& t) {
  return (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]).cast<double>() / 3.0;
}

// Closed and consistently oriented: every directed edge occurs once and its reverse once, so
// every undirected edge is shared by exactly two triangles, which traverse it oppositely.
void ExpectClosedAndOriented(const world::TriangleMesh& mesh) {
  std::map<std::pair<int32_t, int32_t>, int32_t> directed;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int32_t i = 0; i < 3; ++i) ++directed[{t[i], t[(i + 1) % 3]}];
  }
  int32_t bad = 0;
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) ++bad;
  }
  EXPECT_EQ(bad, 0) << "of " << directed.size() << " directed edges";
  // One closed surface of genus 0 (a sphere): V - E + F = 2.
  std::set<int32_t> used;
  for (const Eigen::Vector3i& t : mesh.triangles) used.insert({t[0], t[1], t[2]});
  EXPECT_EQ(used.size(), mesh.vertices.size()) << "unreferenced vertices";
  const int64_t euler = static_cast<int64_t>(mesh.vertices.size()) -
                        static_cast<int64_t>(directed.size() / 2) +
                        static_cast<int64_t>(mesh.triangles.size());
  EXPECT_EQ(euler, 2);
}

void ExpectSphereMesh(const world::TriangleMesh& mesh, const Eigen::Vector3d& centre,
                      double radius) {
  ASSERT_FALSE(mesh.empty());
  double worst = 0.0;
  for (const Eigen::Vector3f& v : mesh.vertices) {
    worst = std::max(worst, std::abs((v.cast<double>() - centre).norm() - radius));
  }
  EXPECT_LT(worst, 0.01);
  ExpectClosedAndOriented(mesh);
  int32_t inward = 0;
  int32_t non_degenerate = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d n = Normal(mesh, t);
    if (n.norm() < 1e-9) continue;  // zero crossings exactly on a voxel centre
    ++non_degenerate;
    if (n.dot(Centroid(mesh, t) - centre) <= 0.0) ++inward;
  }
  EXPECT_EQ(inward, 0);
  EXPECT_GT(non_degenerate, 0);
  // The mesh's area approximates the sphere's (the chords lie slightly inside it).
  double area = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) area += 0.5 * Normal(mesh, t).norm();
  const double sphere_area = 4.0 * std::numbers::pi * radius * radius;
  EXPECT_NEAR(area, sphere_area, 0.03 * sphere_area);
}

TEST(MeshExtractionTest, SphereIsAccurateClosedAndFacesOutward) {
  TsdfLayer layer(LayerConfig{});
  const Eigen::Vector3d centre(1.63, 1.58, 1.71);
  const double radius = 1.2;
  const auto [min, max] = SphereBox(layer.grid(), centre, radius);
  WriteSdf(layer, min, max, Sphere(centre, radius));
  const world::TriangleMesh mesh = ExtractMesh(layer, MeshConfig{});
  ExpectSphereMesh(mesh, centre, radius);
}

TEST(MeshExtractionTest, SphereAcrossNegativeCoordinatesAndBlocksHasNoHoles) {
  // Blocks of 4 voxels (0.8 m): the sphere crosses dozens of block boundaries and the origin,
  // so most cubes need voxels of neighbouring blocks, some of them at negative indices.
  LayerConfig config;
  config.voxels_per_side = 4;
  TsdfLayer layer(config);
  const Eigen::Vector3d centre(-0.07, 0.11, -0.19);
  const double radius = 1.5;
  const auto [min, max] = SphereBox(layer.grid(), centre, radius);
  WriteSdf(layer, min, max, Sphere(centre, radius));
  ASSERT_GT(layer.num_blocks(), 64u);
  const world::TriangleMesh mesh = ExtractMesh(layer, MeshConfig{});
  ExpectSphereMesh(mesh, centre, radius);
  bool negative = false;
  for (const Eigen::Vector3f& v : mesh.vertices) negative = negative || (v.array() < 0.0f).all();
  EXPECT_TRUE(negative);
}

TEST(MeshExtractionTest, PlaneVerticesAndNormalsMatchTheAnalyticPlane) {
  TsdfLayer layer(LayerConfig{});
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 0.93).normalized();
  const double offset = 0.237;
  const Sdf plane = [n, offset](const Eigen::Vector3d& p) { return n.dot(p) - offset; };
  WriteSdf(layer, Eigen::Vector3i(-20, -20, -20), Eigen::Vector3i(19, 19, 19), plane);
  const world::TriangleMesh mesh = ExtractMesh(layer, MeshConfig{});
  ASSERT_FALSE(mesh.empty());
  double worst = 0.0;
  for (const Eigen::Vector3f& v : mesh.vertices) {
    worst = std::max(worst, std::abs(plane(v.cast<double>())));
  }
  // A plane is linear along every edge: only the distance quantization remains.
  EXPECT_LT(worst, 1e-3);
  double min_cos = 1.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d normal = Normal(mesh, t);
    if (normal.norm() < 1e-9) continue;
    min_cos = std::min(min_cos, normal.normalized().dot(n));
  }
  EXPECT_GT(min_cos, 0.99);
  // The mesh covers the plane within the box of voxel centres [-3.9, 3.9]^3, less one cube.
  double area = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) area += 0.5 * Normal(mesh, t).norm();
  EXPECT_GT(area, 7.0 * 7.0);
}

TEST(MeshExtractionTest, UnobservedAndLowWeightVoxelsProduceNoTriangles) {
  EXPECT_TRUE(ExtractMesh(TsdfLayer(LayerConfig{}), MeshConfig{}).empty());

  // A horizontal plane at z = 0.05 with a hole of unobserved voxels and a patch of light ones.
  TsdfLayer layer(LayerConfig{});
  const Sdf plane = [](const Eigen::Vector3d& p) { return p.z() - 0.05; };
  WriteSdf(layer, Eigen::Vector3i(-16, -16, -4), Eigen::Vector3i(15, 15, 3), plane);
  const Grid& grid = layer.grid();
  for (int32_t x = -5; x <= 4; ++x) {
    for (int32_t y = -5; y <= 4; ++y) {
      for (int32_t z = -4; z <= 3; ++z) {
        *layer.FindVoxel(VoxelIndex(x, y, z)) = TsdfVoxel{};            // hole: x, y in [-1.0, 1.0)
        TsdfVoxel& light = *layer.FindVoxel(VoxelIndex(x + 10, y, z));  // x in [1.0, 3.0)
        light.weight /= 4;
        light.weighted_distance /= 4;
      }
    }
  }
  // Cubes reach one voxel centre beyond a region: no vertex strictly inside it, shrunk by the
  // half voxel to the neighbouring centres.
  const auto count_in = [&grid](const world::TriangleMesh& mesh, double x0, double x1) {
    int32_t inside = 0;
    const double h = grid.voxel_size() / 2.0;
    for (const Eigen::Vector3f& v : mesh.vertices) {
      inside += v.x() > x0 + h && v.x() < x1 - h && v.y() > -1.0 + h && v.y() < 1.0 - h;
    }
    return inside;
  };
  const world::TriangleMesh all = ExtractMesh(layer, MeshConfig{});
  ASSERT_FALSE(all.empty());
  EXPECT_EQ(count_in(all, -1.0, 1.0), 0);
  EXPECT_GT(count_in(all, 1.0, 3.0), 0);

  MeshConfig heavy;
  heavy.min_weight = 0.5;
  const world::TriangleMesh without_light = ExtractMesh(layer, heavy);
  EXPECT_EQ(count_in(without_light, 1.0, 3.0), 0);
  EXPECT_LT(without_light.triangles.size(), all.triangles.size());
  // Elsewhere the two meshes agree.
  EXPECT_GT(count_in(without_light, -3.0, -1.0), 0);
}

TEST(MeshExtractionTest, MissingNeighbourBlockLeavesItsBoundaryCubesOut) {
  // A plane through two blocks side by side along x; the cubes between them need both.
  TsdfLayer layer(LayerConfig{});
  const Sdf plane = [](const Eigen::Vector3d& p) { return p.z() - 1.61; };
  WriteSdf(layer, Eigen::Vector3i(0, 0, 0), Eigen::Vector3i(31, 15, 15), plane);
  ASSERT_EQ(layer.num_blocks(), 2u);
  const world::TriangleMesh both = ExtractMesh(layer, MeshConfig{});
  // 31 x 15 cubes of two triangles each (the plane is axis aligned).
  EXPECT_EQ(both.triangles.size(), 2u * 31u * 15u);
  ASSERT_TRUE(layer.Remove(BlockIndex(1, 0, 0)));
  const world::TriangleMesh one = ExtractMesh(layer, MeshConfig{});
  EXPECT_EQ(one.triangles.size(), 2u * 15u * 15u);
  for (const Eigen::Vector3f& v : one.vertices) EXPECT_LE(v.x(), 3.1f + 1e-5f);
}

TEST(MeshExtractionTest, OutputDoesNotDependOnWriteOrder) {
  const Eigen::Vector3d centre(-0.4, 0.3, 0.2);
  LayerConfig config;
  config.voxels_per_side = 8;
  TsdfLayer forward(config);
  TsdfLayer backward(config);
  const auto [min, max] = SphereBox(forward.grid(), centre, 1.0);
  WriteSdf(forward, min, max, Sphere(centre, 1.0));
  WriteSdf(backward, min, max, Sphere(centre, 1.0), /*reverse=*/true);
  const world::TriangleMesh a = ExtractMesh(forward, MeshConfig{});
  const world::TriangleMesh b = ExtractMesh(backward, MeshConfig{});
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.triangles, b.triangles);
  // A copy (whose hash map is rebuilt in another order) too.
  const TsdfLayer copy = backward;
  EXPECT_EQ(ExtractMesh(copy, MeshConfig{}).vertices, a.vertices);
}

TEST(MeshExtractionTest, SurfacePointsAreTheNearSurfaceVoxelsInBlockOrder) {
  LayerConfig config;
  config.voxels_per_side = 8;
  TsdfLayer layer(config);
  const Eigen::Vector3d centre(0.05, -0.1, 0.15);
  const double radius = 1.3;
  const auto [min, max] = SphereBox(layer.grid(), centre, radius);
  WriteSdf(layer, min, max, Sphere(centre, radius));
  const float bound = 0.25f;
  const std::vector<Eigen::Vector3f> points = SurfacePoints(layer, bound, 0.0f);

  // Brute force over the written box, in the documented order.
  const Grid& grid = layer.grid();
  std::vector<Eigen::Vector3f> expected;
  for (const BlockIndex& b : layer.SortedBlocks()) {
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      const VoxelIndex v = grid.GlobalOf(b, grid.Unlinear(i));
      const TsdfVoxel* voxel = layer.FindVoxel(v);
      if (voxel->observed() && std::abs(voxel->distance_m()) < bound) {
        expected.push_back(grid.Center(v).cast<float>());
      }
    }
  }
  ASSERT_GT(points.size(), 100u);
  EXPECT_EQ(points, expected);
  for (const Eigen::Vector3f& p : points) {
    EXPECT_LT(std::abs((p.cast<double>() - centre).norm() - radius), bound + 1e-3);
  }
  EXPECT_TRUE(SurfacePoints(layer, bound, 2.0f).empty());  // every voxel has weight 1
}

TEST(MeshExtractionTest, ConfigValidation) {
  EXPECT_TRUE(ValidateConfig(MeshConfig{}).ok());
  MeshConfig bad;
  bad.min_weight = -1.0;
  const ConfigErrors errors = ValidateConfig(bad, "mesh");
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_EQ(errors.errors()[0].path, "mesh.min_weight");
  EXPECT_DEATH(ExtractMesh(TsdfLayer(LayerConfig{}), bad), "min_weight");
}

}  // namespace
}  // namespace glocal::voxel
