#include "glocal/planning/map_query.h"

#include <cmath>

namespace glocal::planning {

bool UnobservedCountsAsFree(Unobserved unobserved, const Eigen::Vector3d& p_O,
                            const std::optional<Eigen::Vector3d>& clearing_centre_O,
                            double clearing_radius_m) {
  switch (unobserved) {
    case Unobserved::kBlocked:
      return false;
    case Unobserved::kClearing:
      return clearing_centre_O && (p_O - *clearing_centre_O).norm() <= clearing_radius_m;
    case Unobserved::kFree:
      return true;
  }
  return false;
}

Eigen::Vector3d SafestNearby(const MapQuery& map, const Eigen::Vector3d& p, double reach_m) {
  Eigen::Vector3d best = p;
  double best_distance = map.WindowDistance(p).value_or(0.0);
  const double step = map.grid().voxel_size();
  const int steps = static_cast<int>(std::floor(reach_m / step + 1e-9));
  for (int dz = -1; dz <= 1; ++dz) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0 && dz == 0) continue;
        const Eigen::Vector3d dir = Eigen::Vector3d(dx, dy, dz).normalized();
        for (int k = 1; k <= steps; ++k) {
          const Eigen::Vector3d q = p + dir * (k * step);
          const std::optional<double> d = map.WindowDistance(q);
          if (!d || !map.SegmentTraversableOptimistic(p, q, 0.0)) break;
          if (*d > best_distance) {
            best_distance = *d;
            best = q;
          }
        }
      }
    }
  }
  return best;
}

}  // namespace glocal::planning
