#include "test_support.h"

#include <cmath>
#include <map>

#include "../sliding_window/test_support.h"
#include "glocal/common/random.h"
#include "glocal/sliding_window/sliding_window.h"

namespace glocal::submaps::test {

const std::vector<ProcessedSubmap>& MazeSubmaps(double duration_s) {
  static std::map<double, std::vector<ProcessedSubmap>> cache;
  auto it = cache.find(duration_s);
  if (it != cache.end()) return it->second;
  sliding_window::SlidingWindow window(sliding_window::test::WindowConfig("time"));
  std::vector<ProcessedSubmap> out;
  const SubmapProcessingConfig config;
  sliding_window::test::FlyMazeRoute(duration_s, [&](const sensing::ScanSample& scan) {
    EXPECT_TRUE(window.AddScan(scan.stamp, scan.T_O_S, scan.points_S).ok());
    if (std::optional<voxel::Submap> cut = window.CutSubmapIfDue(scan.stamp)) {
      out.push_back(ProcessSubmap(std::move(*cut), config));
    }
  });
  return cache.emplace(duration_s, std::move(out)).first->second;
}

std::vector<Pose4Dof> TruePoses(const std::vector<ProcessedSubmap>& submaps) {
  std::vector<Pose4Dof> poses;
  for (const ProcessedSubmap& s : submaps) poses.push_back(s.submap.T_O_M);
  return poses;
}

std::vector<Pose4Dof> DriftedPoses(const std::vector<Pose4Dof>& truth, double sigma_xy_m,
                                   double sigma_z_m, double sigma_yaw_rad, uint64_t seed) {
  Rng rng(seed, "submaps/test/drift");
  std::vector<Pose4Dof> out;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (i == 0) {
      out.push_back(truth[0]);
      continue;
    }
    const Pose4Dof relative = truth[i - 1].Inverse() * truth[i];
    const Pose4Dof error(Vector3(rng.Normal(0.0, sigma_xy_m), rng.Normal(0.0, sigma_xy_m),
                                 rng.Normal(0.0, sigma_z_m)),
                         rng.Normal(0.0, sigma_yaw_rad));
    out.push_back(out.back() * relative * error);
  }
  return out;
}

PoseErrors Compare(const std::vector<Pose4Dof>& estimate, const std::vector<Pose4Dof>& truth) {
  PoseErrors e;
  if (estimate.empty() || estimate.size() != truth.size()) {
    ADD_FAILURE() << estimate.size() << " estimated poses for " << truth.size() << " true ones";
    return e;
  }
  double sum_p = 0.0, sum_y = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const Pose4Dof a = estimate[0].Inverse() * estimate[i];
    const Pose4Dof b = truth[0].Inverse() * truth[i];
    const double dp = (a.position() - b.position()).norm();
    const double dy = WrapAngle(a.yaw() - b.yaw());
    sum_p += dp * dp;
    sum_y += dy * dy;
    e.max_position_m = std::max(e.max_position_m, dp);
  }
  e.rms_position_m = std::sqrt(sum_p / truth.size());
  e.rms_yaw_rad = std::sqrt(sum_y / truth.size());
  return e;
}

}  // namespace glocal::submaps::test
