// GCC 12 reports a false -Warray-bounds inside Eigen's SSE loads when inlining Eigen::umeyama,
// which PCL's ICP base instantiates here. Diagnostic pragmas go by source location, so Eigen is
// included first, inside the suppressed region; everything after it keeps the warning.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Warray-bounds"
#include <Eigen/Core>
#include <Eigen/Geometry>
#pragma GCC diagnostic pop

#include "glocal/submaps/loop_closure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <Eigen/Cholesky>

#include "glocal/voxel/queries.h"

namespace glocal::submaps {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// PCL 1.13 keeps the iteration count protected; the convergence test needs it.
class Gicp : public pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> {
 public:
  int32_t iterations() const { return nr_iterations_; }
};

std::string Num(double value, int digits = 3) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*g", digits, value);
  return buffer;
}

std::string Seconds(SimTime t) { return Num(t.seconds(), 10) + " s"; }

bool Finite(const Pose4Dof& pose) {
  return pose.position().allFinite() && std::isfinite(pose.yaw());
}

// The submap whose scans span `stamp` and whose middle scan is nearest to it.
const ProcessedSubmap* SubmapAt(SimTime stamp, const std::map<uint32_t, ProcessedSubmap>& submaps) {
  const ProcessedSubmap* best = nullptr;
  int64_t best_gap = std::numeric_limits<int64_t>::max();
  for (const auto& [id, submap] : submaps) {
    if (!submap.SensorPoseAt(stamp)) continue;
    const int64_t gap = std::abs((submap.middle_stamp() - stamp).nanoseconds());
    if (gap < best_gap) {  // strict: ties keep the lower id
      best = &submap;
      best_gap = gap;
    }
  }
  return best;
}

Cloud::Ptr ToCloud(const std::vector<Eigen::Vector3f>& points) {
  Cloud::Ptr cloud(new Cloud);
  cloud->reserve(points.size());
  for (const Eigen::Vector3f& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return cloud;
}

Cloud::Ptr Downsampled(const Cloud::Ptr& cloud, double leaf_m) {
  if (leaf_m <= 0.0) return cloud;
  Cloud::Ptr out(new Cloud);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  const float leaf = static_cast<float>(leaf_m);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.setInputCloud(cloud);
  grid.filter(*out);
  return out;
}

struct Overlap {
  double fraction = 0.0;  // of the source points within the inlier distance of a's surface
  double rms_m = 0.0;     // of a's TSDF over the source points inside a's observed space
};

// Against a's TSDF rather than its surface points: the distance to a surface sampled every
// voxel would be dominated by the sampling, not by the misalignment.
Overlap MeasureOverlap(const Cloud& source, const Pose4Dof& T_a_b, const ProcessedSubmap& a,
                       double inlier_distance_m) {
  const Transform T = T_a_b.ToTransform();
  size_t inliers = 0;
  size_t observed = 0;
  double sum_squared = 0.0;
  for (const pcl::PointXYZ& p : source) {
    const std::optional<float> d = voxel::TsdfDistanceAt(
        a.submap.tsdf, T * p.getVector3fMap().cast<double>(), voxel::Interpolation::kTrilinear);
    if (!d) continue;
    ++observed;
    sum_squared += *d * *d;
    if (std::abs(*d) <= inlier_distance_m) ++inliers;
  }
  Overlap out;
  if (!source.empty()) out.fraction = static_cast<double>(inliers) / source.size();
  out.rms_m =
      observed > 0 ? std::sqrt(sum_squared / observed) : std::numeric_limits<double>::infinity();
  return out;
}

}  // namespace

void LoopClosureConfig::Validate(ConfigErrors& e) const {
  e.Check(gicp_max_correspondence_distance_m > 0.0, "gicp_max_correspondence_distance_m",
          gicp_max_correspondence_distance_m, "must be > 0");
  e.Check(gicp_max_iterations >= 1, "gicp_max_iterations", gicp_max_iterations, "must be >= 1");
  e.Check(gicp_translation_epsilon_m > 0.0, "gicp_translation_epsilon_m",
          gicp_translation_epsilon_m, "must be > 0");
  e.Check(gicp_rotation_epsilon > 0.0, "gicp_rotation_epsilon", gicp_rotation_epsilon,
          "must be > 0");
  e.Check(gicp_covariance_neighbors >= 3, "gicp_covariance_neighbors", gicp_covariance_neighbors,
          "must be >= 3 (a surface covariance needs 3 points)");
  e.Check(downsample_leaf_size_m >= 0.0, "downsample_leaf_size_m", downsample_leaf_size_m,
          "must be >= 0");
  e.Check(
      min_points > gicp_covariance_neighbors, "min_points", min_points,
      "must be > gicp_covariance_neighbors (" + std::to_string(gicp_covariance_neighbors) + ")");
  e.Check(inlier_distance_m > 0.0, "inlier_distance_m", inlier_distance_m, "must be > 0");
  e.Check(min_overlap_fraction >= 0.0 && min_overlap_fraction <= 1.0, "min_overlap_fraction",
          min_overlap_fraction, "must be in [0, 1]");
  e.Check(max_rms_m > 0.0, "max_rms_m", max_rms_m, "must be > 0");
  e.Check(max_correction_m > 0.0, "max_correction_m", max_correction_m, "must be > 0");
  e.Check(max_correction_yaw_deg > 0.0 && max_correction_yaw_deg <= 180.0, "max_correction_yaw_deg",
          max_correction_yaw_deg, "must be in (0, 180]");
  e.Check(max_tilt_deg > 0.0 && max_tilt_deg <= 180.0, "max_tilt_deg", max_tilt_deg,
          "must be in (0, 180]");
  e.Check(gate_min_m > 0.0, "gate_min_m", gate_min_m, "must be > 0");
  e.Check(gate_fraction >= 0.0, "gate_fraction", gate_fraction, "must be >= 0");
  e.Check(gate_min_yaw_deg > 0.0 && gate_min_yaw_deg <= 180.0, "gate_min_yaw_deg", gate_min_yaw_deg,
          "must be in (0, 180]");
  e.Check(gate_yaw_deg_per_m >= 0.0, "gate_yaw_deg_per_m", gate_yaw_deg_per_m, "must be >= 0");
}

PoseDiscrepancy Discrepancy(const Pose4Dof& a, const Pose4Dof& b) {
  return {.position_m = (a.position() - b.position()).norm(),
          .yaw_rad = std::abs(WrapAngle(a.yaw() - b.yaw()))};
}

Result<RelativePoseEdge> MapToSubmaps(SimTime stamp_a, SimTime stamp_b, const Pose4Dof& T_Ba_Bb,
                                      const Eigen::Matrix4d& information, const Transform& T_B_S,
                                      const std::map<uint32_t, ProcessedSubmap>& submaps) {
  if (!Finite(T_Ba_Bb)) return Error{"loop closure: the relative body pose is not finite"};
  if (!T_B_S.matrix().allFinite()) {
    return Error{"loop closure: the lidar mount T_B_S is not finite"};
  }
  const double orthonormality =
      (T_B_S.linear() * T_B_S.linear().transpose() - Eigen::Matrix3d::Identity()).norm();
  if (orthonormality > 1e-6 || T_B_S.linear().determinant() < 0.0) {
    return Error{"loop closure: the lidar mount T_B_S is not a rigid transform (|R R^T - I| = " +
                 Num(orthonormality) + ")"};
  }
  if (!information.allFinite()) return Error{"loop closure: the information matrix is not finite"};
  const double asymmetry = (information - information.transpose()).norm();
  if (asymmetry > 1e-9 * std::max(1.0, information.norm())) {
    return Error{"loop closure: the information matrix is not symmetric (|I - I^T| = " +
                 Num(asymmetry) + ")"};
  }
  if (information.llt().info() != Eigen::Success) {
    return Error{"loop closure: the information matrix is not positive definite"};
  }

  const ProcessedSubmap* a = SubmapAt(stamp_a, submaps);
  const ProcessedSubmap* b = SubmapAt(stamp_b, submaps);
  for (const auto& [name, stamp, submap] :
       {std::tuple{"stamp_a", stamp_a, a}, std::tuple{"stamp_b", stamp_b, b}}) {
    if (submap != nullptr) continue;
    std::string span = "there are no submaps";
    if (!submaps.empty()) {
      span = "the submaps span " + Seconds(submaps.begin()->second.submap.start) + " to " +
             Seconds(submaps.rbegin()->second.submap.end);
    }
    return Error{std::string("loop closure: ") + name + " " + Seconds(stamp) +
                 " lies in no submap's scans (" + span + ")"};
  }
  if (a == b) {
    return Error{"loop closure: both stamps (" + Seconds(stamp_a) + ", " + Seconds(stamp_b) +
                 ") fall in submap " + std::to_string(a->id())};
  }

  const Transform T_S_B = T_B_S.inverse();
  const Transform T_O_Ba = *a->SensorPoseAt(stamp_a) * T_S_B;
  const Transform T_O_Bb = *b->SensorPoseAt(stamp_b) * T_S_B;
  const Transform T_Ma_Mb = a->submap.T_O_M.ToTransform().inverse() * T_O_Ba *
                            T_Ba_Bb.ToTransform() * T_O_Bb.inverse() *
                            b->submap.T_O_M.ToTransform();
  return RelativePoseEdge{.id_a = a->id(),
                          .id_b = b->id(),
                          .T_a_b = Pose4Dof::FromTransform(T_Ma_Mb),
                          .information = information};
}

Result<RefinedClosure> RefineWithGicp(const ProcessedSubmap& a, const ProcessedSubmap& b,
                                      const Pose4Dof& T_a_b_initial,
                                      const LoopClosureConfig& config) {
  const ConfigErrors errors = ValidateConfig(config, "loop_closure");
  if (!errors.ok()) Die("invalid LoopClosureConfig:\n" + errors.ToString());
  const std::string pair =
      "loop closure " + std::to_string(a.id()) + " -> " + std::to_string(b.id());
  if (!Finite(T_a_b_initial)) return Error{pair + ": the initial guess is not finite"};

  const Cloud::Ptr target = Downsampled(ToCloud(a.surface_M), config.downsample_leaf_size_m);
  const Cloud::Ptr source = Downsampled(ToCloud(b.surface_M), config.downsample_leaf_size_m);
  for (const auto& [name, cloud] : {std::pair{"a", target}, std::pair{"b", source}}) {
    if (cloud->size() < static_cast<size_t>(config.min_points)) {
      return Error{pair + ": submap " + name + " has " + std::to_string(cloud->size()) +
                   " surface points after downsampling, fewer than min_points " +
                   std::to_string(config.min_points)};
    }
  }

  RefinedClosure out;
  out.T_a_b_initial = T_a_b_initial;
  out.source_points = source->size();
  out.target_points = target->size();
  out.initial_overlap_fraction =
      MeasureOverlap(*source, T_a_b_initial, a, config.inlier_distance_m).fraction;

  Gicp gicp;
  gicp.setInputSource(source);
  gicp.setInputTarget(target);
  gicp.setMaxCorrespondenceDistance(config.gicp_max_correspondence_distance_m);
  gicp.setMaximumIterations(config.gicp_max_iterations);
  gicp.setTransformationEpsilon(config.gicp_translation_epsilon_m);
  gicp.setRotationEpsilon(config.gicp_rotation_epsilon);
  gicp.setCorrespondenceRandomness(config.gicp_covariance_neighbors);
  Cloud aligned;
  gicp.align(aligned, T_a_b_initial.ToTransform().matrix().cast<float>());
  out.iterations = gicp.iterations();
  // PCL also reports convergence when it runs out of iterations; that is not convergence.
  out.converged = gicp.hasConverged() && out.iterations < config.gicp_max_iterations;

  const Transform T_a_b_full(gicp.getFinalTransformation().cast<double>());
  if (!T_a_b_full.matrix().allFinite()) {
    return Error{pair + " rejected: GICP returned a non-finite transform (" +
                 std::to_string(out.iterations) + " iterations)"};
  }
  const double up = std::clamp((T_a_b_full.linear() * Vector3::UnitZ()).z(), -1.0, 1.0);
  out.tilt_deg = std::acos(up) * kRadToDeg;
  out.T_a_b = Pose4Dof::FromTransform(T_a_b_full);
  out.correction = Discrepancy(out.T_a_b, T_a_b_initial);
  // Verified as it will enter the graph: 4-DoF.
  const Overlap overlap = MeasureOverlap(*source, out.T_a_b, a, config.inlier_distance_m);
  out.overlap_fraction = overlap.fraction;
  out.rms_m = overlap.rms_m;

  std::vector<std::string> failed;
  if (!out.converged) {
    failed.push_back("GICP did not converge (" + std::to_string(out.iterations) + " of at most " +
                     std::to_string(config.gicp_max_iterations) + " iterations)");
  }
  if (out.tilt_deg > config.max_tilt_deg) {
    failed.push_back("tilt " + Num(out.tilt_deg) + " deg > max_tilt_deg " +
                     Num(config.max_tilt_deg));
  }
  if (out.correction.position_m > config.max_correction_m) {
    failed.push_back("correction " + Num(out.correction.position_m) + " m > max_correction_m " +
                     Num(config.max_correction_m));
  }
  if (out.correction.yaw_rad * kRadToDeg > config.max_correction_yaw_deg) {
    failed.push_back("yaw correction " + Num(out.correction.yaw_rad * kRadToDeg) +
                     " deg > max_correction_yaw_deg " + Num(config.max_correction_yaw_deg));
  }
  if (out.overlap_fraction < config.min_overlap_fraction) {
    failed.push_back("overlap " + Num(out.overlap_fraction) + " < min_overlap_fraction " +
                     Num(config.min_overlap_fraction) +
                     " (initial guess: " + Num(out.initial_overlap_fraction) + ")");
  }
  if (!(out.rms_m <= config.max_rms_m)) {
    failed.push_back("rms " + Num(out.rms_m) + " m > max_rms_m " + Num(config.max_rms_m));
  }
  if (!failed.empty()) {
    std::string reason = pair + " rejected:";
    for (size_t i = 0; i < failed.size(); ++i) reason += (i == 0 ? " " : "; ") + failed[i];
    return Error{reason};
  }
  return out;
}

Status CheckConsistency(const RelativePoseEdge& refined, const Pose4Dof& T_I_Ma_estimate,
                        const Pose4Dof& T_I_Mb_estimate, double path_length_m,
                        const LoopClosureConfig& config) {
  const ConfigErrors errors = ValidateConfig(config, "loop_closure");
  if (!errors.ok()) Die("invalid LoopClosureConfig:\n" + errors.ToString());
  const std::string pair =
      "loop closure " + std::to_string(refined.id_a) + " -> " + std::to_string(refined.id_b);
  if (!std::isfinite(path_length_m) || path_length_m < 0.0) {
    return Error{pair + ": path length " + Num(path_length_m) + " m is not a finite length >= 0"};
  }
  if (!Finite(refined.T_a_b) || !Finite(T_I_Ma_estimate) || !Finite(T_I_Mb_estimate)) {
    return Error{pair + ": the closure or an estimate is not finite"};
  }
  const PoseDiscrepancy d = Discrepancy(refined.T_a_b, T_I_Ma_estimate.Inverse() * T_I_Mb_estimate);
  const double bound_m = std::max(config.gate_min_m, config.gate_fraction * path_length_m);
  const double bound_yaw_deg =
      std::max(config.gate_min_yaw_deg, config.gate_yaw_deg_per_m * path_length_m);
  std::string failed;
  if (d.position_m > bound_m) {
    failed += " position " + Num(d.position_m) + " m > gate " + Num(bound_m) + " m";
  }
  if (d.yaw_rad * kRadToDeg > bound_yaw_deg) {
    failed += std::string(failed.empty() ? "" : ";") + " yaw " + Num(d.yaw_rad * kRadToDeg) +
              " deg > gate " + Num(bound_yaw_deg) + " deg";
  }
  if (!failed.empty()) {
    return Error{pair + " disagrees with the estimate after " + Num(path_length_m) +
                 " m of path:" + failed};
  }
  return Status::Ok();
}

}  // namespace glocal::submaps
