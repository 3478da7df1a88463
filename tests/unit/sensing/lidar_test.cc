#include "glocal/sensing/lidar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "test_meshes.h"

namespace glocal::sensing {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRangeTolerance_m = 1e-3;

world::MeshIndex MakeIndex(const Eigen::AlignedBox3d& box) {
  auto index = world::MeshIndex::Create(test::BoxRoom(box));
  EXPECT_TRUE(index.ok()) << index.reason();
  return std::move(index).value();
}

Transform BodyPose(const Vector3& position, double yaw) {
  return MakeTransform(position, YawRotation(yaw));
}

struct ScanCheck {
  int returns = 0;  // beams with an analytic return that came back
  int misses = 0;   // beams without one (out of range) that did not
  double max_error_m = 0.0;
};

// Walks the beams in order and matches each against the next point: a beam whose analytic
// range lies in [min, max] must have produced the next point, at that range and along the
// beam's own direction in S; a beam outside must not. Beams within the tolerance of a limit
// may go either way.
ScanCheck CheckScanAgainstBox(const Lidar& lidar, const Eigen::AlignedBox3d& box,
                              const Transform& T_W_S, const std::vector<Eigen::Vector3f>& points,
                              double range_tolerance_m = kRangeTolerance_m) {
  ScanCheck check;
  const LidarConfig& c = lidar.config();
  size_t next = 0;
  for (size_t i = 0; i < lidar.rays(); ++i) {
    const Vector3 d_S = lidar.directions_S()[i].cast<double>().normalized();
    const double t = test::RayBoxDistance(box, T_W_S.translation(), T_W_S.linear() * d_S);
    const bool matches =
        next < points.size() && points[next].cast<double>().normalized().dot(d_S) > 1.0 - 1e-7;
    const bool must_return = t >= c.min_range_m + 1e-3 && t <= c.max_range_m - 1e-3;
    const bool must_not = t < c.min_range_m - 1e-3 || t > c.max_range_m + 1e-3;
    if (must_return) {
      EXPECT_TRUE(matches) << "beam " << i << " at " << t << " m gave no point";
      if (!matches) return check;
    }
    if (must_not) {
      EXPECT_FALSE(matches) << "beam " << i << " at " << t << " m gave a point";
    }
    if (matches) {
      const double range = points[next].cast<double>().norm();
      EXPECT_NEAR(range, t, range_tolerance_m) << "beam " << i;
      check.max_error_m = std::max(check.max_error_m, std::abs(range - t));
      ++check.returns;
      ++next;
    } else {
      ++check.misses;
    }
  }
  EXPECT_EQ(next, points.size()) << "points left over";
  return check;
}

TEST(LidarTest, BeamLayoutAndOrder) {
  const Lidar lidar(LidarConfig{});
  ASSERT_EQ(lidar.rays(), 32u * 200u);
  const auto d = lidar.directions_S();
  const auto elevation = [](const Eigen::Vector3f& v) { return std::asin(v.z()); };
  const auto azimuth = [](const Eigen::Vector3f& v) { return std::atan2(v.y(), v.x()); };
  EXPECT_NEAR(elevation(d[0]), -22.5 * kDeg, 1e-6);
  EXPECT_NEAR(elevation(d[31]), 22.5 * kDeg, 1e-6);
  EXPECT_NEAR(elevation(d[1]) - elevation(d[0]), 45.0 / 31.0 * kDeg, 1e-6);
  EXPECT_NEAR(azimuth(d[0]), 0.0, 1e-7);
  EXPECT_NEAR(azimuth(d[31]), 0.0, 1e-7);
  EXPECT_NEAR(azimuth(d[32]), 1.8 * kDeg, 1e-6);        // next column, counter-clockwise
  EXPECT_NEAR(azimuth(d[50 * 32]), 90.0 * kDeg, 1e-6);  // +y: left
  for (const auto& v : d) EXPECT_NEAR(v.norm(), 1.0f, 1e-6f);

  LidarConfig one;
  one.num_beams = 1;
  const Lidar ring(one);
  EXPECT_NEAR(ring.directions_S()[0].z(), 0.0f, 1e-7f);
}

TEST(LidarTest, MountIsPitchDownAboutY) {
  LidarConfig config;
  config.mount_translation_m = {0.1, -0.2, 0.3};
  const Lidar lidar(config);
  const Vector3 x_B = lidar.T_B_S().linear() * Vector3::UnitX();
  EXPECT_NEAR(x_B.x(), std::cos(15 * kDeg), 1e-12);
  EXPECT_NEAR(x_B.y(), 0.0, 1e-12);
  EXPECT_NEAR(x_B.z(), -std::sin(15 * kDeg), 1e-12);  // forward beams look down
  EXPECT_TRUE((lidar.T_B_S().linear() * Vector3::UnitY()).isApprox(Vector3::UnitY()));
  EXPECT_TRUE(lidar.T_B_S().translation().isApprox(Vector3(0.1, -0.2, 0.3)));
}

TEST(LidarTest, EveryBeamMatchesAnalyticBoxRoom) {
  const Eigen::AlignedBox3d room(Vector3(-3.0, -2.0, -1.0), Vector3(7.0, 6.0, 3.0));  // 10x8x4
  const world::MeshIndex index = MakeIndex(room);
  LidarConfig config;
  config.mount_translation_m = {0.1, 0.0, 0.05};
  const Lidar lidar(config);
  Rng rng(1, "test/lidar");
  std::vector<Eigen::Vector3f> points;
  for (const double yaw : {0.6, -2.2}) {
    const Transform T_W_S = BodyPose(Vector3(1.3, 0.7, 0.4), yaw) * lidar.T_B_S();
    lidar.Capture(index, T_W_S, rng, points);
    EXPECT_EQ(points.size(), lidar.rays());  // the farthest corner is 8.2 m away
    const ScanCheck check = CheckScanAgainstBox(lidar, room, T_W_S, points);
    EXPECT_EQ(check.returns, static_cast<int>(lidar.rays()));
    RecordProperty("max_error_m_yaw_" + std::to_string(static_cast<int>(yaw * 10)),
                   std::to_string(check.max_error_m));
  }
}

TEST(LidarTest, HorizontalForwardBeamHitsTheFloorInFront) {
  // 33 beams: beam 16 is at elevation 0.
  const Eigen::AlignedBox3d room(Vector3(-4.0, -3.0, -1.0), Vector3(6.0, 5.0, 3.0));
  const world::MeshIndex index = MakeIndex(room);
  LidarConfig config;
  config.num_beams = 33;
  const Lidar lidar(config);
  Rng rng(1, "test/lidar");
  std::vector<Eigen::Vector3f> points;
  const auto point_along = [&](const Eigen::Vector3f& d_S) -> std::optional<Eigen::Vector3f> {
    for (const auto& p : points) {
      if (p.normalized().dot(d_S) > 1.0f - 1e-6f) return p;
    }
    return std::nullopt;
  };
  const Eigen::Vector3f forward_S = lidar.directions_S()[16];
  const Eigen::Vector3f left_S = lidar.directions_S()[50 * 33 + 16];
  const Eigen::Vector3f back_S = lidar.directions_S()[100 * 33 + 16];
  ASSERT_TRUE(forward_S.isApprox(Eigen::Vector3f::UnitX()));
  ASSERT_TRUE(left_S.isApprox(Eigen::Vector3f::UnitY(), 1e-6f));

  // Body at the origin, 1 m above the floor, facing +y (yaw 90 degrees).
  const Transform T_W_S = BodyPose(Vector3::Zero(), 90 * kDeg) * lidar.T_B_S();
  lidar.Capture(index, T_W_S, rng, points);
  const auto forward = point_along(forward_S);
  ASSERT_TRUE(forward.has_value());
  const double floor_range = 1.0 / std::sin(15 * kDeg);       // 3.864 m, in front of the y = 5 wall
  EXPECT_NEAR(forward->x(), floor_range, kRangeTolerance_m);  // in S: straight ahead
  EXPECT_NEAR(forward->y(), 0.0, 1e-5);
  EXPECT_NEAR(forward->z(), 0.0, 1e-5);
  // Left of a body facing +y is -x: the x = -4 wall, level (the pitch does not tilt y).
  const auto left = point_along(left_S);
  ASSERT_TRUE(left.has_value());
  EXPECT_NEAR(left->norm(), 4.0, kRangeTolerance_m);
  // Backwards the beam looks 15 degrees up, at the y = -3 wall.
  const auto back = point_along(back_S);
  ASSERT_TRUE(back.has_value());
  EXPECT_NEAR(back->norm(), 3.0 / std::cos(15 * kDeg), kRangeTolerance_m);
  CheckScanAgainstBox(lidar, room, T_W_S, points);
}

TEST(LidarTest, NoReturnsBeyondMaxRange) {
  // A 40 x 40 x 4 m hall: most beams would travel farther than 10.5 m.
  const Eigen::AlignedBox3d hall(Vector3(-20.0, -20.0, -2.0), Vector3(20.0, 20.0, 2.0));
  const world::MeshIndex index = MakeIndex(hall);
  LidarConfig config;
  config.mount_pitch_down_deg = 0.0;
  config.num_beams = 33;
  const Lidar lidar(config);
  Rng rng(1, "test/lidar");
  std::vector<Eigen::Vector3f> points;
  // 10.4 m from the x = 20 wall: the level forward beam is just within range.
  const Transform T_W_S = BodyPose(Vector3(9.6, 0.0, 0.0), 0.0) * lidar.T_B_S();
  lidar.Capture(index, T_W_S, rng, points);
  const ScanCheck check = CheckScanAgainstBox(lidar, hall, T_W_S, points);
  EXPECT_GT(check.returns, 0);
  EXPECT_GT(check.misses, 1000);
  for (const auto& p : points) EXPECT_LE(p.norm(), 10.5f);
  ASSERT_FALSE(points.empty());
  bool forward_found = false;
  for (const auto& p : points) {
    if (p.normalized().dot(Eigen::Vector3f::UnitX()) > 1.0f - 1e-6f) {
      forward_found = true;
      EXPECT_NEAR(p.norm(), 10.4f, 1e-3f);
    }
  }
  EXPECT_TRUE(forward_found);
  // 10.6 m away: the same beam gives nothing.
  const Transform farther = BodyPose(Vector3(9.4, 0.0, 0.0), 0.0) * lidar.T_B_S();
  lidar.Capture(index, farther, rng, points);
  for (const auto& p : points) EXPECT_LT(p.normalized().dot(Eigen::Vector3f::UnitX()), 0.999f);
  CheckScanAgainstBox(lidar, hall, farther, points);
}

TEST(LidarTest, NoReturnsCloserThanMinRange) {
  const Eigen::AlignedBox3d room(Vector3(-2.0, -1.5, -1.0), Vector3(3.0, 2.5, 1.5));
  const world::MeshIndex index = MakeIndex(room);
  LidarConfig config;
  config.min_range_m = 2.0;
  const Lidar lidar(config);
  Rng rng(1, "test/lidar");
  std::vector<Eigen::Vector3f> points;
  const Transform T_W_S = BodyPose(Vector3(0.2, 0.1, 0.0), 0.3) * lidar.T_B_S();
  lidar.Capture(index, T_W_S, rng, points);
  const ScanCheck check = CheckScanAgainstBox(lidar, room, T_W_S, points);
  EXPECT_GT(check.returns, 100);
  EXPECT_GT(check.misses, 100);
  for (const auto& p : points) EXPECT_GE(p.norm(), 2.0f - 1e-4f);
}

TEST(LidarTest, RangeNoiseStatistics) {
  const Eigen::AlignedBox3d room(Vector3(-3.0, -2.0, -1.0), Vector3(7.0, 6.0, 3.0));
  const world::MeshIndex index = MakeIndex(room);
  LidarConfig config;
  config.range_noise_sigma_m = 0.05;
  const Lidar lidar(config);
  const Transform T_W_S = BodyPose(Vector3(1.3, 0.7, 0.4), 0.6) * lidar.T_B_S();
  Rng rng(5, "test/lidar");
  std::vector<Eigen::Vector3f> points;
  double sum = 0.0;
  double sum2 = 0.0;
  int n = 0;
  for (int scan = 0; scan < 5; ++scan) {
    lidar.Capture(index, T_W_S, rng, points);
    ASSERT_EQ(points.size(), lidar.rays());  // every wall is well inside the range
    for (size_t i = 0; i < points.size(); ++i) {
      const Vector3 d_S = lidar.directions_S()[i].cast<double>().normalized();
      // Along the beam: the noise does not bend the ray.
      EXPECT_GT(points[i].cast<double>().normalized().dot(d_S), 1.0 - 1e-7);
      const double t = test::RayBoxDistance(room, T_W_S.translation(), T_W_S.linear() * d_S);
      const double e = points[i].cast<double>().norm() - t;
      sum += e;
      sum2 += e * e;
      ++n;
    }
  }
  const double mean = sum / n;
  const double std = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.002);
  EXPECT_NEAR(std, 0.05, 0.0025);

  // Same seed, same noise; noise off: exact and no draws.
  Rng a(9, "test/lidar");
  Rng b(9, "test/lidar");
  std::vector<Eigen::Vector3f> pa;
  std::vector<Eigen::Vector3f> pb;
  lidar.Capture(index, T_W_S, a, pa);
  lidar.Capture(index, T_W_S, b, pb);
  EXPECT_EQ(pa, pb);
  const Lidar exact(LidarConfig{});
  Rng c(9, "test/lidar");
  exact.Capture(index, T_W_S, c, pa);
  EXPECT_EQ(c.NextU64(), Rng(9, "test/lidar").NextU64());
  CheckScanAgainstBox(exact, room, T_W_S, pa);
}

TEST(LidarTest, ConfigValidation) {
  EXPECT_TRUE(ValidateConfig(LidarConfig{}).ok());
  LidarConfig bad;
  bad.num_beams = 0;
  bad.points_per_revolution = -1;
  bad.rate_hz = 0.0;
  bad.max_range_m = -1.0;
  bad.min_range_m = -0.5;
  bad.mount_pitch_down_deg = 120.0;
  bad.mount_translation_m = {1.0};
  bad.range_noise_sigma_m = -0.1;
  bad.vertical_fov_deg = 200.0;
  const ConfigErrors errors = ValidateConfig(bad, "lidar");
  EXPECT_EQ(errors.errors().size(), 9u) << errors.ToString();
  EXPECT_NE(errors.ToString().find("lidar.mount_translation_m: list of 1: must have 3"),
            std::string::npos)
      << errors.ToString();
  LidarConfig inverted;
  inverted.min_range_m = 11.0;
  EXPECT_NE(ValidateConfig(inverted).ToString().find("min_range_m: 11: must be >= 0 and < max"),
            std::string::npos);
}

}  // namespace
}  // namespace glocal::sensing
