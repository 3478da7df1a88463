#pragma once

// The cost functions of the 4-DoF pose graph (reference §3.2), with analytic Jacobians.
//
// A node's parameter block is [x, y, z, yaw] of T_I_M: the pose is R_z(yaw) with translation
// (x, y, z). Yaw lives on YawWrapManifold, so Ceres' steps keep it in [-pi, pi).
//
// This header includes Ceres: only the pose graph's sources and its tests use it; pose_graph.h
// does not, so consumers of the graph never see Ceres.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/sized_cost_function.h>
#include <Eigen/Core>

#include "glocal/common/transform.h"
#include "glocal/voxel/voxels.h"

namespace glocal::submaps {

inline constexpr int kPoseParameters = 4;  // x, y, z, yaw

// R^3 x S^1: Euclidean in x, y, z; the yaw is wrapped to [-pi, pi) after every step, and
// Minus takes the shortest angle, so Ceres never sees a yaw jump of 2 pi.
class YawWrapManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return kPoseParameters; }
  int TangentSize() const override { return kPoseParameters; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// Relative-pose edge (odometry and loop closures): with e = [R_z(yaw_a)^T (t_b - t_a) - t_meas;
// wrap(yaw_b - yaw_a - yaw_meas)], the residual is L^T e for information = L L^T, so that
// |residual|^2 = e^T information e. Roll and pitch of a measurement do not exist in 4-DoF.
class RelativePoseCost final
    : public ceres::SizedCostFunction<4, kPoseParameters, kPoseParameters> {
 public:
  // The information must be symmetric positive definite (the caller checks; aborts otherwise).
  RelativePoseCost(const Pose4Dof& T_a_b, const Eigen::Matrix4d& information);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  const Eigen::Matrix4d& sqrt_information() const { return sqrt_information_; }

 private:
  Eigen::Vector3d t_meas_;
  double yaw_meas_;
  Eigen::Matrix4d sqrt_information_;  // L^T
};

// The reading submap's TSDF at p (in its frame M), trilinear over the 8 voxel centres around p,
// with its gradient; nullopt unless all 8 voxels are observed. The same from the TSDF's compact
// distances (voxel::DistancesOf), bit for bit.
struct TsdfSample {
  double distance_m = 0.0;
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();  // d distance / d p
};
std::optional<TsdfSample> InterpolateTsdf(const voxel::TsdfLayer& layer, const Eigen::Vector3d& p);
std::optional<TsdfSample> InterpolateTsdf(const voxel::DistanceLayer& layer,
                                          const Eigen::Vector3d& p);

// The outward normal of a submap's surface at p: the normalized TSDF gradient; nullopt where
// the TSDF is not interpolable or flat (the truncated free space).
std::optional<Eigen::Vector3d> SurfaceNormal(const voxel::TsdfLayer& layer,
                                             const Eigen::Vector3d& p);

// One registration point: an isosurface point of the reference submap and its normal (both in
// the reference's frame).
struct RegistrationPoint {
  Eigen::Vector3d p_ref;
  Eigen::Vector3d normal_ref;
};

// Surface registration of a reference submap against a reading submap (explicit-to-implicit,
// reference §3.2.3): each isosurface point p of the reference, mapped into the reading submap,
// q = T_I_read^-1 T_I_ref p, has residual TSDF_read(q) (the reference's surface is its zero
// level set, so a perfectly aligned pair has zero residual).
//
// The reading submap's TSDF, not its ESDF: the ESDF is unsigned and 0 everywhere inside
// obstacles, so it has no gradient that pulls a point back from the wrong side of a surface; the
// TSDF is signed within its truncation band (0.6 m), which is where registration operates.
//
// A point has a correspondence only if the 8 voxels around q are all observed and the reading's
// TSDF gradient there agrees with the point's rotated normal (cosine >= min_normal_cos). The
// normal test matters: a maze wall is thinner than the truncation band, so the surface seen
// from one corridor lies inside the negative band behind the other corridor's surface. Without
// the test those points pull every pair that sees the two sides of a wall by a wall's
// thickness (measured on the maze flight: a 0.25 m rms bias of all poses).
//
// The correspondences are decided once, at the poses the problem is built at
// (CorrespondingPoints), not at every Evaluate: a point that gained or lost its correspondence
// between two evaluations made the cost jump, and Ceres' trust region then rejected step after
// step at the optimum (measured on the maze bench: 7 of 11 iterations rejected, shrinking the
// radius until the parameter tolerance ended the solve). During a solve a point keeps its
// residual TSDF_read(q) wherever the TSDF is interpolable; elsewhere (it left the observed
// space) its residual is 0 with a zero Jacobian.
//
// Parameter blocks: the reference's pose, then the reading's. Points are fixed at construction,
// so every Evaluate sees the same residual function (the original re-drew them per call).
// A Ceres LossFunction acts on a whole residual block's squared norm, which would let one bad
// point down-weight every point of the pair; the per-point robust loss is therefore applied here:
// residual sign(r) sqrt(rho(r^2)) with Jacobian rho'(r^2) |r| / sqrt(rho(r^2)) dr/dx, whose
// squared norm is exactly the robust cost and whose gradient is exact.
class RegistrationCost final : public ceres::CostFunction {
 public:
  // `reading_tsdf` (the reading submap's TSDF distances, voxel::DistancesOf: a solve's cost is
  // the memory traffic of reading them) must outlive the cost; point_loss may be null (plain
  // least squares). The points are those CorrespondingPoints kept.
  RegistrationCost(std::vector<RegistrationPoint> points, const voxel::DistanceLayer& reading_tsdf,
                   std::unique_ptr<ceres::LossFunction> point_loss);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  size_t num_points() const { return points_.size(); }

 private:
  std::vector<RegistrationPoint> points_;
  const voxel::DistanceLayer& reading_tsdf_;
  std::unique_ptr<ceres::LossFunction> point_loss_;
};

// The points that have a correspondence in the reading's TSDF at these poses ([x, y, z, yaw] of
// the reference, then of the reading), in their order.
std::vector<RegistrationPoint> CorrespondingPoints(std::vector<RegistrationPoint> points,
                                                   const voxel::DistanceLayer& reading_tsdf,
                                                   double min_normal_cos, const double* ref,
                                                   const double* read);

}  // namespace glocal::submaps
