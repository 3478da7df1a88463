// Monte Carlo of the odometry drift model along a recorded ground-truth trajectory: the
// expected position and yaw error when the travelled distance first reaches 100 m, per drift
// level, over many seeds. This is how the drift levels were calibrated (config/drift/README.md):
// the drift does not change the true path much, so replaying a drift-free route flight with
// the drift process alone reproduces the experiment's numbers (within 1 % for the same seeds)
// at a fraction of its cost, and many more seeds give the expectation.
//
//   build/apps/glocal run config/missions/maze.yaml --drift none --set clock.duration_s=120 --out
//   /tmp/nodrift build/tests/bench/drift_monte_carlo /tmp/nodrift/trajectory.csv [first_seed
//   last_seed]

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "glocal/common/yaml_config.h"
#include "glocal/sensing/drift.h"

namespace {

struct Sample {
  double t_s;
  glocal::Pose4Dof pose;
};

std::vector<Sample> ReadTrajectory(const std::string& file) {
  std::ifstream in(file);
  std::vector<Sample> out;
  std::string line;
  if (!std::getline(in, line)) return out;  // header
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    double v[5];
    char comma;
    for (double& x : v) {
      ss >> x;
      ss >> comma;
    }
    out.push_back({v[0], glocal::Pose4Dof(glocal::Vector3(v[1], v[2], v[3]), v[4])});
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 4) {
    std::fprintf(stderr, "usage: %s TRAJECTORY_CSV [FIRST_SEED LAST_SEED]\n", argv[0]);
    return 2;
  }
  const std::vector<Sample> trajectory = ReadTrajectory(argv[1]);
  if (trajectory.size() < 2) {
    std::fprintf(stderr, "%s: no trajectory samples\n", argv[1]);
    return 1;
  }
  const uint64_t first = argc == 4 ? std::strtoull(argv[2], nullptr, 10) : 1;
  const uint64_t last = argc == 4 ? std::strtoull(argv[3], nullptr, 10) : 1000;
  const char* kLevels[] = {"light", "moderate", "strong", "severe"};
  const double kPaperPosition[] = {0.31, 0.56, 1.14, 2.76};
  const double kPaperYaw[] = {0.95, 2.10, 4.59, 8.85};
  std::printf("seeds %llu..%llu, error when the distance first reaches 100 m\n",
              static_cast<unsigned long long>(first), static_cast<unsigned long long>(last));
  std::printf("| level | position m (paper) | yaw deg (paper) |\n|---|---|---|\n");
  for (int l = 0; l < 4; ++l) {
    const auto file = std::filesystem::path(GLOCAL_SOURCE_DIR) / "config" / "drift" /
                      (std::string(kLevels[l]) + ".yaml");
    auto root = glocal::LoadYamlFile(file);
    if (!root.ok()) {
      std::fprintf(stderr, "%s\n", root.reason().c_str());
      return 1;
    }
    auto config = glocal::ConfigFromYaml<glocal::DriftConfig>((*root)["drift"]);
    if (!config.ok()) {
      std::fprintf(stderr, "%s\n", config.reason().c_str());
      return 1;
    }
    double position = 0.0, yaw = 0.0;
    int n = 0;
    for (uint64_t seed = first; seed <= last; ++seed) {
      glocal::sensing::OdometryDrift drift(*config, seed);
      double distance = 0.0;
      for (size_t i = 1; i < trajectory.size(); ++i) {
        const Sample& a = trajectory[i - 1];
        const Sample& b = trajectory[i];
        drift.Step(a.t_s, b.t_s - a.t_s, a.pose, b.pose);
        distance += (b.pose.position() - a.pose.position()).norm();
        if (distance >= 100.0) {
          position += (drift.Estimate(b.pose).position() - b.pose.position()).norm();
          yaw += std::abs(drift.T_O_W().yaw()) * 180.0 / std::numbers::pi;
          ++n;
          break;
        }
      }
    }
    if (n == 0) {
      std::fprintf(stderr, "the trajectory is shorter than 100 m\n");
      return 1;
    }
    std::printf("| %s | %.3f (%.2f, %+.0f %%) | %.2f (%.2f, %+.0f %%) |\n", kLevels[l],
                position / n, kPaperPosition[l], 100.0 * (position / n / kPaperPosition[l] - 1.0),
                yaw / n, kPaperYaw[l], 100.0 * (yaw / n / kPaperYaw[l] - 1.0));
  }
  return 0;
}
