#pragma once

// Loop closures from place recognition, made fit for the pose graph: mapped from two body stamps
// to two submaps, refined by aligning the submaps' isosurface clouds with PCL's generalized ICP,
// verified (convergence, overlap, residual, size of the correction, gravity alignment) and
// gated against the current pose-graph estimate. Place recognition is noisy and a single wrong
// closure bends the whole map (glocal_method.md §12), so nothing enters the graph unverified.

#include <cstddef>
#include <cstdint>
#include <map>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/common/time.h"
#include "glocal/common/transform.h"
#include "glocal/submaps/pose_graph_state.h"
#include "glocal/submaps/submap_data.h"

namespace glocal::submaps {

struct LoopClosureConfig {
  // GICP between the two submaps' isosurface points.
  double gicp_max_correspondence_distance_m = 1.0;
  int32_t gicp_max_iterations = 100;
  double gicp_translation_epsilon_m = 1e-4;
  double gicp_rotation_epsilon = 2e-4;
  int32_t gicp_covariance_neighbors = 20;
  double downsample_leaf_size_m = 0.3;
  int32_t min_points = 200;

  // Acceptance of the refined alignment.
  double inlier_distance_m = 0.2;
  double min_overlap_fraction = 0.3;
  double max_rms_m = 0.3;
  double max_correction_m = 1.0;
  double max_correction_yaw_deg = 10.0;
  double max_tilt_deg = 2.0;

  // Consistency with the current estimate: drift is bounded per metre travelled.
  double gate_min_m = 1.0;
  double gate_fraction = 0.05;
  double gate_min_yaw_deg = 5.0;
  double gate_yaw_deg_per_m = 0.2;

  template <class V>
  void VisitFields(V& v) {
    v("gicp_max_correspondence_distance_m", gicp_max_correspondence_distance_m,
      "GICP pairs points closer than this");
    v("gicp_max_iterations", gicp_max_iterations,
      "GICP outer iterations; an alignment that needs them all is rejected as not converged");
    v("gicp_translation_epsilon_m", gicp_translation_epsilon_m,
      "GICP converged when an iteration moves the translation less than this");
    v("gicp_rotation_epsilon", gicp_rotation_epsilon,
      "GICP converged when an iteration changes no rotation-matrix element more than this");
    v("gicp_covariance_neighbors", gicp_covariance_neighbors,
      "nearest neighbours of each point for its GICP surface covariance");
    v("downsample_leaf_size_m", downsample_leaf_size_m,
      "voxel-grid leaf of the clouds GICP aligns (0: no downsampling)");
    v("min_points", min_points, "either cloud needs at least this many points after downsampling");
    v("inlier_distance_m", inlier_distance_m,
      "after alignment, a point of b overlaps a where a's TSDF is observed and |d| <= this");
    v("min_overlap_fraction", min_overlap_fraction,
      "reject unless at least this fraction of b's (downsampled) points overlap a, [0, 1]");
    v("max_rms_m", max_rms_m,
      "reject if the rms of a's TSDF at b's points inside a's observed space is larger");
    v("max_correction_m", max_correction_m,
      "reject a refinement that moves the closure farther than this (GICP jumped corridor)");
    v("max_correction_yaw_deg", max_correction_yaw_deg,
      "reject a refinement that turns the closure more than this");
    v("max_tilt_deg", max_tilt_deg,
      "reject a GICP result tilted (roll/pitch) more than this: both submaps are gravity "
      "aligned");
    v("gate_min_m", gate_min_m, "the estimate may disagree by at least this much in position");
    v("gate_fraction", gate_fraction,
      "... or by this fraction of the path length between the two submaps, whichever is larger");
    v("gate_min_yaw_deg", gate_min_yaw_deg, "the estimate may disagree by at least this in yaw");
    v("gate_yaw_deg_per_m", gate_yaw_deg_per_m,
      "... or by this much yaw per metre of path between the submaps, whichever is larger");
  }
  void Validate(ConfigErrors& e) const;
};

// How far apart two relative poses are: |t_a - t_b| and |wrap(yaw_a - yaw_b)|.
struct PoseDiscrepancy {
  double position_m = 0.0;
  double yaw_rad = 0.0;
};
PoseDiscrepancy Discrepancy(const Pose4Dof& a, const Pose4Dof& b);

// Maps a place-recognition closure, the body's relative pose T_Ba_Bb between stamps a and b, to
// the submaps holding those stamps: T_Ma_Mb = T_O_Ma^-1 * T_O_Ba * T_Ba_Bb * T_O_Bb^-1 * T_O_Mb
// with T_O_B = T_O_S * T_B_S^-1 (sensor pose by zeroth-order hold), projected to 4-DoF. Among
// the submaps whose scans span a stamp, the one whose middle scan is nearest in time wins (ties:
// the lower id). Fails for a stamp no submap covers, both stamps in one submap, non-finite
// input, a non-rigid T_B_S or an information matrix that is not symmetric positive definite.
Result<RelativePoseEdge> MapToSubmaps(SimTime stamp_a, SimTime stamp_b, const Pose4Dof& T_Ba_Bb,
                                      const Eigen::Matrix4d& information, const Transform& T_B_S,
                                      const std::map<uint32_t, ProcessedSubmap>& submaps);

// A loop closure refined by GICP, with what the acceptance tests measured.
struct RefinedClosure {
  Pose4Dof T_a_b;          // refined, 4-DoF
  Pose4Dof T_a_b_initial;  // the guess it started from
  bool converged = false;  // PCL converged before gicp_max_iterations
  int32_t iterations = 0;
  double tilt_deg = 0.0;       // roll/pitch of the full GICP result, dropped from T_a_b
  PoseDiscrepancy correction;  // T_a_b against T_a_b_initial
  // Of b's downsampled points mapped into a: the fraction where a's TSDF is observed and within
  // inlier_distance_m of zero, at the initial guess and at T_a_b.
  double initial_overlap_fraction = 0.0;
  double overlap_fraction = 0.0;
  // Rms of a's TSDF at b's points (under T_a_b) that fall in a's observed space: b's surface
  // where a saw free space counts against the alignment.
  double rms_m = 0.0;
  size_t source_points = 0;  // b, downsampled
  size_t target_points = 0;  // a, downsampled
};

// Aligns b's surface cloud (source) to a's (target) with pcl::GeneralizedIterativeClosestPoint,
// starting from T_a_b_initial, and accepts the result only if every acceptance test of the
// config passes; otherwise the error lists each failed test with its value and bound.
// Deterministic: single-threaded kd-tree search, no random sampling. The config must be valid
// (ValidateConfig); an invalid one aborts.
Result<RefinedClosure> RefineWithGicp(const ProcessedSubmap& a, const ProcessedSubmap& b,
                                      const Pose4Dof& T_a_b_initial,
                                      const LoopClosureConfig& config);

// Whether a (refined) closure agrees with the current estimates of its submaps' poses, within
// max(gate_min_m, gate_fraction * path_length_m) in position and the analogous yaw bound.
// path_length_m is the distance travelled between the two submaps. The config must be valid.
Status CheckConsistency(const RelativePoseEdge& refined, const Pose4Dof& T_I_Ma_estimate,
                        const Pose4Dof& T_I_Mb_estimate, double path_length_m,
                        const LoopClosureConfig& config);

}  // namespace glocal::submaps
