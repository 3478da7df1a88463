#include <algorithm>
#include <string>
#include <utility>

#include "glocal/world/generators.h"
#include "internal.h"

namespace glocal::world {

void RoomConfig::Validate(ConfigErrors& e) const {
  e.Check(size_x_m > 0.0, "size_x_m", size_x_m, "must be > 0");
  e.Check(size_y_m > 0.0, "size_y_m", size_y_m, "must be > 0");
  e.Check(height_m > 0.0, "height_m", height_m, "must be > 0");
  e.Check(pillar_size_m >= 0.0, "pillar_size_m", pillar_size_m, "must be >= 0");
  // The pillar sits in the +x half of the room with space on every side.
  const double limit = std::min(0.5 * size_x_m, size_y_m);
  e.Check(pillar_size_m < limit, "pillar_size_m", pillar_size_m,
          "must be < min(size_x_m / 2, size_y_m) = " + ConfigErrors::Describe(limit) +
              " to leave room around it");
}

// Solves gap_left = gap_right / 2 with gap_left = x_c - p/2 (start to pillar) and
// gap_right = sx/2 - x_c - p/2 (pillar to wall): the route runs at x = 0 and mid-gap on the
// right, so both sides keep the same clearance.
double RoomPillarCentreX(const RoomConfig& config) {
  return (config.size_x_m + config.pillar_size_m) / 6.0;
}

Result<World> GenerateRoom(const RoomConfig& config) {
  if (Status s = internal::ValidateForGenerator(config, "room"); !s) return Error{s.reason()};
  const double hx = 0.5 * config.size_x_m;
  const double hy = 0.5 * config.size_y_m;
  const double hz = 0.5 * config.height_m;
  const double p = config.pillar_size_m;

  const double xc = RoomPillarCentreX(config);
  World world;
  if (p > 0.0) {
    world.mesh =
        ExtrudedPlanMesh({-hx, xc - 0.5 * p, xc + 0.5 * p, hx}, {-hy, -0.5 * p, 0.5 * p, hy},
                         {0, 0, 0, 0, 1, 0, 0, 0, 0}, -hz, hz);
  } else {
    world.mesh = ExtrudedPlanMesh({-hx, hx}, {-hy, hy}, {0}, -hz, hz);
  }
  world.bounds = Eigen::AlignedBox3d(Vector3(-hx, -hy, -hz), Vector3(hx, hy, hz));
  world.start = Pose4Dof(Vector3::Zero(), 0.0);
  const double xr = 0.5 * (xc + 0.5 * p + hx);  // mid-gap between pillar and +x wall
  const double yr = 0.5 * (0.5 * p + hy);       // mid-gap between pillar and the side walls
  world.route = {Vector3(0, 0, 0),    Vector3(0, yr, 0),  Vector3(xr, yr, 0),
                 Vector3(xr, -yr, 0), Vector3(0, -yr, 0), Vector3(0, 0, 0)};
  world.description = "room " + internal::Num(config.size_x_m) + "x" +
                      internal::Num(config.size_y_m) + "x" + internal::Num(config.height_m) +
                      " m, " +
                      (p > 0.0 ? "pillar " + internal::Num(p) + " m at x " + internal::Num(xc)
                               : std::string("no pillar"));
  return internal::CheckRoute(std::move(world), "room",
                              "make the room larger or the pillar smaller");
}

}  // namespace glocal::world
