#include "glocal/voxel/projective_integrator.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>

#include <gtest/gtest.h>

#include "glocal/common/random.h"

namespace glocal::voxel {
namespace {

// Distance along a unit ray from o to an analytic surface, if hit.
using Shape = std::function<std::optional<double>(const Vector3& o, const Vector3& d)>;
// Signed Euclidean distance to the surface, positive on the sensor's (free) side.
using Sdf = std::function<double(const Vector3& p)>;

struct Scene {
  Shape ray;
  Sdf sdf;
};

// The inside of an axis-aligned box room, seen from inside.
Scene BoxRoom(const Vector3& lo, const Vector3& hi) {
  Scene s;
  s.ray = [lo, hi](const Vector3& o, const Vector3& d) -> std::optional<double> {
    double t = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      if (d[k] > 1e-12) t = std::min(t, (hi[k] - o[k]) / d[k]);
      if (d[k] < -1e-12) t = std::min(t, (lo[k] - o[k]) / d[k]);
    }
    return t;
  };
  s.sdf = [lo, hi](const Vector3& p) {
    const Vector3 a = p - lo, b = hi - p;
    return std::min(a.minCoeff(), b.minCoeff());
  };
  return s;
}

// A solid sphere seen from outside.
Scene Sphere(const Vector3& c, double radius) {
  Scene s;
  s.ray = [c, radius](const Vector3& o, const Vector3& d) -> std::optional<double> {
    const Vector3 oc = o - c;
    const double b = oc.dot(d);
    const double disc = b * b - (oc.squaredNorm() - radius * radius);
    if (disc < 0) return std::nullopt;
    const double t = -b - std::sqrt(disc);
    if (t <= 0) return std::nullopt;
    return t;
  };
  s.sdf = [c, radius](const Vector3& p) { return (p - c).norm() - radius; };
  return s;
}

// The ground plane z = 0 seen from above.
Scene Ground() {
  Scene s;
  s.ray = [](const Vector3& o, const Vector3& d) -> std::optional<double> {
    if (d.z() >= -1e-9) return std::nullopt;
    return -o.z() / d.z();
  };
  s.sdf = [](const Vector3& p) { return p.z(); };
  return s;
}

// A lidar scan of the scene: one ray per range-image pixel centre, returns within max_range.
std::vector<Eigen::Vector3f> Scan(const Scene& scene, const Transform& T_L_S,
                                  const ProjectiveIntegratorConfig& config,
                                  double max_range = 10.5) {
  std::vector<Eigen::Vector3f> points;
  const double fov = config.vertical_fov_deg * std::numbers::pi / 180.0;
  for (int c = 0; c < config.columns; ++c) {
    const double az = 2.0 * std::numbers::pi * c / config.columns;
    for (int r = 0; r < config.rows; ++r) {
      const double el = -0.5 * fov + fov * r / (config.rows - 1);
      const Vector3 d_S(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Vector3 d_L = T_L_S.rotation() * d_S;
      const std::optional<double> t = scene.ray(T_L_S.translation(), d_L);
      if (t && *t <= max_range) points.push_back((d_S * *t).cast<float>());
    }
  }
  return points;
}

Transform Pose(const Vector3& p, double yaw, double pitch = 0.0) {
  return MakeTransform(p, Quaternion(Eigen::AngleAxisd(yaw, Vector3::UnitZ()) *
                                     Eigen::AngleAxisd(pitch, Vector3::UnitY())));
}

bool LayersEqual(const TsdfLayer& a, const TsdfLayer& b, std::string* why) {
  const auto ia = a.SortedBlocks(), ib = b.SortedBlocks();
  if (ia != ib) {
    *why = "block sets differ: " + std::to_string(ia.size()) + " vs " + std::to_string(ib.size());
    return false;
  }
  for (const BlockIndex& index : ia) {
    const TsdfBlock& x = *a.Find(index);
    const TsdfBlock& y = *b.Find(index);
    if (x.used != y.used) {
      *why = "used counts differ";
      return false;
    }
    for (size_t i = 0; i < x.size(); ++i) {
      if (!(x.at(static_cast<int32_t>(i)) == y.at(static_cast<int32_t>(i)))) {
        *why = "voxel " + std::to_string(i) + " of a block differs";
        return false;
      }
    }
  }
  return true;
}

// The TSDF against the analytic surface. The projective TSDF measures distance along the rays,
// which exceeds the Euclidean distance at oblique incidence, so its values are compared where
// that does not matter: (1) its zero crossings (between 6-neighbour observed voxels of opposite
// sign, linearly interpolated — the surface a mesher extracts) lie within half a voxel of the
// true surface wherever some scan saw that surface at >= 20 degrees from grazing (below that,
// rows 1.45 degrees apart are more than a voxel apart on the surface); (2) every observed voxel
// farther than a voxel from the surface has the true sign. Returns the crossings checked.
constexpr double kSteepDeg = 20.0;
size_t ExpectSurfaceWithinHalfVoxel(const TsdfLayer& layer, const Sdf& sdf,
                                    const std::vector<Vector3>& sensors) {
  const auto seen_steeply = [&](const Vector3& p) {
    const double h = 1e-4;
    Vector3 n;
    for (int k = 0; k < 3; ++k) {
      n[k] = (sdf(p + h * Vector3::Unit(k)) - sdf(p - h * Vector3::Unit(k))) / (2 * h);
    }
    n.normalize();
    for (const Vector3& o : sensors) {
      if (std::abs(n.dot((p - o).normalized())) >= std::sin(kSteepDeg * std::numbers::pi / 180)) {
        return true;
      }
    }
    return false;
  };
  const Grid& grid = layer.grid();
  size_t signs = 0;
  std::vector<double> errors;
  size_t wrong_sign = 0;
  for (const BlockIndex& b : layer.SortedBlocks()) {
    const TsdfBlock& block = *layer.Find(b);
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      const TsdfVoxel& v = block.at(i);
      if (!v.observed()) continue;
      const VoxelIndex index = grid.GlobalOf(b, grid.Unlinear(i));
      const Vector3 c = grid.Center(index);
      const double truth = sdf(c);
      if (std::abs(truth) > grid.voxel_size()) {
        ++signs;
        if ((truth > 0) != (v.distance_m() > 0)) ++wrong_sign;
      }
      for (int k = 0; k < 3; ++k) {
        const TsdfVoxel* n = layer.FindVoxel(index + VoxelIndex::Unit(k));
        if (n == nullptr || !n->observed()) continue;
        const double d1 = v.distance_m(), d2 = n->distance_m();
        if ((d1 > 0) == (d2 > 0)) continue;
        const Vector3 p = c + Vector3::Unit(k) * grid.voxel_size() * (d1 / (d1 - d2));
        if (!seen_steeply(p)) continue;
        errors.push_back(std::abs(sdf(p)));
      }
    }
  }
  const double worst = errors.empty() ? 0.0 : *std::max_element(errors.begin(), errors.end());
  EXPECT_LT(worst, 0.5 * grid.voxel_size()) << "over " << errors.size() << " zero crossings";
  EXPECT_EQ(wrong_sign, 0u) << "of " << signs << " voxels more than a voxel from the surface";
  return errors.size();
}

TEST(IntegratorTest, WeightConstantIsTheExpectedRayCountAtOneMetre) {
  const ProjectiveIntegrator integrator(ProjectiveIntegratorConfig{});
  // (0.2 * 200 / 2pi) * (0.2 * 32 / 0.785) = 6.366 * 8.149
  EXPECT_NEAR(integrator.WeightConstant(0.2), 51.9, 0.1);
}

TEST(IntegratorTest, RangeImageKeepsTheMinimumAndCountsBadPoints) {
  ProjectiveIntegratorConfig config;
  const ProjectiveIntegrator integrator(config);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Row 16 is at elevation -22.5 + 45 * 16 / 31 deg.
  const float t = static_cast<float>(std::tan((-22.5 + 45.0 * 16 / 31) * std::numbers::pi / 180));
  const std::vector<Eigen::Vector3f> points = {
      {5.0f, 0.0f, 5.0f * t},  {3.0f, 0.0f, 3.0f * t},  // same pixel: 3 m wins
      {0.0f, 4.0f, 4.0f * t},                           // azimuth 90 deg: column 50
      {nan, 1.0f, 1.0f},                                // non-finite
      {0.0f, -0.5f, 0.5f * t},                          // too close, at column 150
      {1.0f, 0.0f, 5.0f}};                              // 79 deg up: outside the field of view
  RangeImageStats stats;
  const RangeImage image = integrator.MakeRangeImage(points, &stats);
  EXPECT_EQ(stats.points, 6u);
  EXPECT_EQ(stats.non_finite, 1u);
  EXPECT_EQ(stats.too_close, 1u);
  EXPECT_EQ(stats.out_of_fov, 1u);
  EXPECT_NEAR(image.at(16, 0), 3.0f, 1e-3);
  EXPECT_NEAR(image.at(16, 50), 4.0f, 1e-3);
  // The too-close point makes its pixel unusable: the integrator cannot place that obstacle, so
  // it must not clear through it either.
  EXPECT_EQ(image.at(16, 150), RangeImage::kInvalid);
  EXPECT_EQ(stats.pixels_with_return, 2u);
  // Too few returns for missing pixels to clear.
  EXPECT_FALSE(image.clears);
  EXPECT_EQ(image.at(0, 100), RangeImage::kInvalid);
}

TEST(IntegratorTest, MissingReturnsClearOnlyWithEnoughReturns) {
  ProjectiveIntegratorConfig config;
  config.min_returns_fraction_for_clearing = 0.4;
  const ProjectiveIntegrator integrator(config);
  // Ground seen from 1.5 m by a lidar pitched down: the beams of the front half hit the ground,
  // those of the rear half point up and return nothing.
  const Scene ground = Ground();
  const Transform T = Pose({0, 0, 1.5}, 0.0, 0.6);
  const auto points = Scan(ground, T, config);
  const RangeImage image = integrator.MakeRangeImage(points);
  ASSERT_GE(points.size(), static_cast<size_t>(0.4 * 32 * 200));
  ASSERT_LT(points.size(), static_cast<size_t>(0.7 * 32 * 200));
  EXPECT_TRUE(image.clears);
  ProjectiveIntegratorConfig strict = config;
  strict.min_returns_fraction_for_clearing = 0.7;
  EXPECT_FALSE(ProjectiveIntegrator(strict).MakeRangeImage(points).clears);

  // With clearing, voxels far above the ground along a missing ray are observed free.
  TsdfLayer layer(LayerConfig{});
  integrator.IntegrateScan(points, T, layer);
  const Grid& grid = layer.grid();
  // Behind, along the top beam (22.5 deg up in S, pointing up and returning nothing):
  const double el = 22.5 * std::numbers::pi / 180.0;
  const Vector3 free_point = T * Vector3(-6.0 * std::cos(el), 0.0, 6.0 * std::sin(el));
  ASSERT_GT(free_point.z(), 1.0);
  const TsdfVoxel* v = layer.FindVoxel(grid.VoxelOf(free_point));
  ASSERT_NE(v, nullptr);
  ASSERT_TRUE(v->observed());
  EXPECT_NEAR(v->distance_m(), config.truncation_m, 1e-4);
}

TEST(IntegratorTest, BoxRoomMatchesTheAnalyticDistanceNearTheWalls) {
  ProjectiveIntegratorConfig config;
  const ProjectiveIntegrator integrator(config);
  const Scene room = BoxRoom({-4.0, -3.0, 0.0}, {4.0, 3.0, 3.0});
  TsdfLayer layer(LayerConfig{});
  Rng rng(3, "box_room");
  std::vector<Vector3> sensors;
  for (int i = 0; i < 12; ++i) {
    const Transform T =
        Pose({rng.Uniform(-2.0, 2.0), rng.Uniform(-1.5, 1.5), rng.Uniform(1.0, 2.0)},
             rng.Uniform(-3.1, 3.1), rng.Uniform(-0.3, 0.3));
    integrator.IntegrateScan(Scan(room, T, config), T, layer);
    sensors.push_back(T.translation());
  }
  EXPECT_GT(ExpectSurfaceWithinHalfVoxel(layer, room.sdf, sensors), 3000u);
}

TEST(IntegratorTest, SphereMatchesTheAnalyticDistanceNearItsSurface) {
  ProjectiveIntegratorConfig config;
  const ProjectiveIntegrator integrator(config);
  const Vector3 centre(0.3, -0.2, 1.1);
  const Scene sphere = Sphere(centre, 1.5);
  TsdfLayer layer(LayerConfig{});
  std::vector<Vector3> sensors;
  for (int i = 0; i < 8; ++i) {
    const double a = 2.0 * std::numbers::pi * i / 8;
    const Vector3 p = centre + Vector3(5.0 * std::cos(a), 5.0 * std::sin(a), 0.5);
    const Transform T = Pose(p, a + std::numbers::pi);  // facing the sphere
    integrator.IntegrateScan(Scan(sphere, T, config), T, layer);
    sensors.push_back(p);
  }
  EXPECT_GT(ExpectSurfaceWithinHalfVoxel(layer, sphere.sdf, sensors), 300u);
}

TEST(IntegratorTest, GroundPlaneMatchesTheAnalyticDistance) {
  ProjectiveIntegratorConfig config;
  const ProjectiveIntegrator integrator(config);
  const Scene ground = Ground();
  TsdfLayer layer(LayerConfig{});
  std::vector<Vector3> sensors;
  for (int i = 0; i < 6; ++i) {
    const Transform T = Pose({1.5 * i, -1.0 * i, 2.0}, 0.7 * i, 0.35);
    integrator.IntegrateScan(Scan(ground, T, config), T, layer);
    sensors.push_back(T.translation());
  }
  EXPECT_GT(ExpectSurfaceWithinHalfVoxel(layer, ground.sdf, sensors), 2000u);
}

struct Recorded {
  std::vector<Eigen::Vector3f> points;
  Transform T;
};

std::vector<Recorded> RoomScans(int n, uint64_t seed, const ProjectiveIntegratorConfig& config) {
  // A room with a pillar (a sphere here), so rays have varied ranges and some miss.
  const Scene room = BoxRoom({-5.0, -4.0, -0.2}, {6.0, 4.0, 2.8});
  const Scene ball = Sphere({1.0, 1.0, 1.0}, 0.8);
  Scene both;
  both.ray = [&](const Vector3& o, const Vector3& d) {
    std::optional<double> a = room.ray(o, d), b = ball.ray(o, d);
    if (!b) return a;
    return std::optional<double>(std::min(*a, *b));
  };
  Rng rng(seed, "room_scans");
  std::vector<Recorded> scans;
  for (int i = 0; i < n; ++i) {
    const Transform T =
        Pose({rng.Uniform(-3.0, 4.0), rng.Uniform(-3.0, 3.0), rng.Uniform(0.5, 2.0)},
             rng.Uniform(-3.1, 3.1), rng.Uniform(-0.4, 0.4));
    // A 9 m range cut-off: some rays in the 11 m room miss, so missing returns clear too.
    scans.push_back({Scan(both, T, config, 9.0), T});
  }
  return scans;
}

TEST(IntegratorTest, DeintegrationIsAnExactInverseInAnyOrder) {
  ProjectiveIntegratorConfig config;
  const ProjectiveIntegrator integrator(config);
  const std::vector<Recorded> scans = RoomScans(24, 11, config);
  Rng rng(5, "deintegration_order");

  // Integrate all in a random order, keeping what each integration touched.
  std::vector<size_t> order(scans.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  for (size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[rng.UniformIndex(i + 1)]);
  TsdfLayer all(LayerConfig{});
  std::vector<RangeImage> images(scans.size());
  std::vector<std::vector<BlockIndex>> blocks(scans.size());
  for (size_t i : order) {
    images[i] = integrator.MakeRangeImage(scans[i].points);
    blocks[i] = integrator
                    .Integrate(images[i], scans[i].T,
                               integrator.TouchedBlocks(images[i], scans[i].T, all.grid()), all)
                    .blocks;
  }

  // Remove a random half, in another random order.
  std::vector<bool> removed(scans.size(), false);
  for (size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[rng.UniformIndex(i + 1)]);
  for (size_t k = 0; k < scans.size() / 2; ++k) {
    const size_t i = order[k];
    removed[i] = true;
    integrator.Deintegrate(images[i], scans[i].T, blocks[i], all);
  }

  // Only the rest, in index order.
  TsdfLayer rest(LayerConfig{});
  for (size_t i = 0; i < scans.size(); ++i) {
    if (!removed[i]) integrator.IntegrateScan(scans[i].points, scans[i].T, rest);
  }
  std::string why;
  EXPECT_TRUE(LayersEqual(all, rest, &why)) << why;
  EXPECT_GT(rest.num_blocks(), 10u);

  // Removing the rest too leaves nothing at all.
  for (size_t i = 0; i < scans.size(); ++i) {
    if (!removed[i]) integrator.Deintegrate(images[i], scans[i].T, blocks[i], all);
  }
  EXPECT_EQ(all.num_blocks(), 0u);
}

TEST(IntegratorTest, ThreadCountDoesNotChangeTheResult) {
  ProjectiveIntegratorConfig one;
  one.threads = 1;
  ProjectiveIntegratorConfig three = one;
  three.threads = 3;
  const std::vector<Recorded> scans = RoomScans(10, 12, one);
  TsdfLayer a(LayerConfig{}), b(LayerConfig{});
  uint64_t updates_a = 0, updates_b = 0;
  for (const Recorded& s : scans) {
    updates_a += ProjectiveIntegrator(one).IntegrateScan(s.points, s.T, a).voxel_updates;
    updates_b += ProjectiveIntegrator(three).IntegrateScan(s.points, s.T, b).voxel_updates;
  }
  std::string why;
  EXPECT_TRUE(LayersEqual(a, b, &why)) << why;
  EXPECT_EQ(updates_a, updates_b);
  EXPECT_GT(updates_a, 100000u);
}

TEST(IntegratorTest, UsedCountsMatchTheObservedVoxels) {
  ProjectiveIntegratorConfig config;
  const ProjectiveIntegrator integrator(config);
  TsdfLayer layer(LayerConfig{});
  for (const Recorded& s : RoomScans(4, 13, config)) integrator.IntegrateScan(s.points, s.T, layer);
  layer.ForEachBlock([](const TsdfBlock& block) {
    int32_t observed = 0;
    for (const TsdfVoxel& v : block.voxels()) observed += v.observed();
    EXPECT_EQ(block.used, observed);
    EXPECT_GT(block.used, 0);
  });
}

TEST(IntegratorTest, InvalidConfigIsReportedByField) {
  ProjectiveIntegratorConfig config;
  config.rows = 1;
  config.max_ray_m = 0.5;
  config.threads = 0;
  const std::string text = ValidateConfig(config, "integrator").ToString();
  EXPECT_NE(text.find("integrator.rows"), std::string::npos) << text;
  EXPECT_NE(text.find("integrator.max_ray_m"), std::string::npos) << text;
  EXPECT_NE(text.find("integrator.threads"), std::string::npos) << text;
}

}  // namespace
}  // namespace glocal::voxel
