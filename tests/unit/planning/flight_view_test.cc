#include "glocal/planning/flight_view.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "glocal/common/transform.h"

namespace glocal::planning {
namespace {

using Eigen::Vector3d;

Vector3d Direction(double heading_deg, double elevation_deg) {
  const double h = heading_deg * kDegToRad;
  const double e = elevation_deg * kDegToRad;
  return {std::cos(e) * std::cos(h), std::cos(e) * std::sin(h), std::sin(e)};
}

// The paper's lidar: 45 degrees of beams pitched 15 degrees down.
TEST(FlightView, TheMountPitchTiltsTheBand) {
  const FlightView view(sensing::LidarConfig{}, 0.0);
  constexpr double kTol = 1e-9;
  // Ahead the band is [-37.5, 7.5] degrees, behind [-7.5, 37.5], to the side about +-23.3
  // (sin 22.5 / cos 15).
  EXPECT_NEAR(view.SensorElevation(0.0, Direction(0.0, 7.5)), 22.5 * kDegToRad, kTol);
  EXPECT_NEAR(view.SensorElevation(0.0, Direction(0.0, -37.5)), -22.5 * kDegToRad, kTol);
  EXPECT_NEAR(view.SensorElevation(0.0, Direction(180.0, 37.5)), 22.5 * kDegToRad, kTol);
  const double side_deg =
      std::asin(std::sin(22.5 * kDegToRad) / std::cos(15.0 * kDegToRad)) / kDegToRad;
  EXPECT_NEAR(view.SensorElevation(0.0, Direction(90.0, side_deg)), 22.5 * kDegToRad, kTol);
  // The yaw turns the band with the body.
  EXPECT_NEAR(view.SensorElevation(1.0, Direction(1.0 / kDegToRad, 7.5)), 22.5 * kDegToRad, kTol);
  EXPECT_TRUE(view.Sees(0.0, Direction(0.0, 7.0)));
  EXPECT_FALSE(view.Sees(0.0, Direction(0.0, 8.0)));
  EXPECT_TRUE(view.Sees(0.0, Direction(180.0, 37.0)));
}

TEST(FlightView, FacesTheWayWhereItCanAndTurnsAwayFromASteepClimb) {
  const FlightView view(sensing::LidarConfig{}, 5.0);
  // Level or descending flight: the heading itself (ahead the band with the margin is
  // [-32.5, 2.5] degrees).
  EXPECT_NEAR(view.YawFor(Direction(40.0, 0.0), 0.0), 40.0 * kDegToRad, 1e-9);
  EXPECT_NEAR(view.YawFor(Direction(40.0, -25.0), 0.0), 40.0 * kDegToRad, 1e-9);
  // Climbing at 18 degrees (the tunnels' collision): ahead the band ends 10.5 degrees below the
  // line; the chosen yaw sees the line, and it is the nearest such yaw.
  const Vector3d climb = Direction(40.0, 18.0);
  EXPECT_FALSE(view.Sees(40.0 * kDegToRad, climb));
  const double yaw = view.YawFor(climb, 0.0);
  EXPECT_TRUE(view.Sees(yaw, climb));
  const double turn = std::abs(WrapAngle(yaw - 40.0 * kDegToRad));
  EXPECT_GT(turn, 60.0 * kDegToRad);
  EXPECT_FALSE(view.Sees(WrapAngle(40.0 * kDegToRad + turn - 5.0 * kDegToRad), climb));
  EXPECT_FALSE(view.Sees(WrapAngle(40.0 * kDegToRad - turn + 5.0 * kDegToRad), climb));
  // Straight up no yaw sees (the band ends at 37.5 - 5 behind): the closest, facing away.
  const double up = view.YawFor(Direction(40.0, 60.0), 0.0);
  EXPECT_FALSE(view.Sees(up, Direction(40.0, 60.0)));
  EXPECT_NEAR(std::abs(WrapAngle(up - 40.0 * kDegToRad)), std::numbers::pi, 1e-9);
  // A vertical line has no heading: the fallback's band is searched from the fallback.
  EXPECT_NEAR(view.YawFor(Vector3d(0.0, 0.0, -1.0), 0.5), 0.5, 1e-9);
}

}  // namespace
}  // namespace glocal::planning
