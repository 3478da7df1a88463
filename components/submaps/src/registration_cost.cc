#include "glocal/submaps/registration_cost.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Cholesky>

#include "glocal/common/result.h"

namespace glocal::submaps {

namespace {

using Matrix4Row = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;

// Points beyond this many voxels from the origin would overflow the int32 voxel indices; such
// points (a wildly wrong intermediate pose) simply have no correspondence.
constexpr double kMaxVoxelCoordinate = static_cast<double>(1 << 30);

// Voxel lookups that remember the last block: the 8 neighbours are mostly in one block.
template <class VoxelT>
class CachedLookup {
 public:
  explicit CachedLookup(const voxel::Layer<VoxelT>& layer) : layer_(layer) {}

  const voxel::Grid& grid() const { return layer_.grid(); }

  const voxel::Block<VoxelT>* FindBlock(const voxel::BlockIndex& b) {
    if (!has_block_ || b != block_index_) {
      block_ = layer_.Find(b);
      block_index_ = b;
      has_block_ = true;
    }
    return block_;
  }
  const VoxelT* Find(const voxel::VoxelIndex& v) {
    const voxel::Grid& grid = layer_.grid();
    const voxel::Block<VoxelT>* block = FindBlock(grid.BlockOf(v));
    return block ? &block->at(grid.Linear(grid.LocalOf(v))) : nullptr;
  }

 private:
  const voxel::Layer<VoxelT>& layer_;
  const voxel::Block<VoxelT>* block_ = nullptr;
  voxel::BlockIndex block_index_ = voxel::BlockIndex::Zero();
  bool has_block_ = false;
};

// InterpolateTsdf through a lookup that may be reused across nearby points, over TSDF voxels or
// their compact distances (the same values, so the same result).
template <class VoxelT>
std::optional<TsdfSample> Interpolate(CachedLookup<VoxelT>& lookup, const Eigen::Vector3d& p) {
  const voxel::Grid& grid = lookup.grid();
  // Voxel centres sit at half-integers in voxel units (the convention of voxel/queries.cc).
  const Eigen::Vector3d q = p * grid.inv_voxel_size() - Eigen::Vector3d::Constant(0.5);
  if (!q.allFinite() || q.cwiseAbs().maxCoeff() >= kMaxVoxelCoordinate) return std::nullopt;
  const Eigen::Vector3d floor = q.array().floor();
  const voxel::VoxelIndex base = floor.cast<int32_t>();
  const Eigen::Vector3d f = q - floor;
  // The 8 voxels lie in one block unless base is on the block's upper face (~18 % of points).
  const int32_t vps = grid.voxels_per_side();
  const Eigen::Vector3i local = grid.LocalOf(base);
  const voxel::Block<VoxelT>* block = nullptr;
  int32_t base_linear = 0;
  if (local.maxCoeff() < vps - 1) {
    block = lookup.FindBlock(grid.BlockOf(base));
    if (block == nullptr) return std::nullopt;
    base_linear = grid.Linear(local);
  }
  TsdfSample out;
  Eigen::Vector3d d_df = Eigen::Vector3d::Zero();
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3i offset(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
    const VoxelT* voxel =
        block != nullptr
            ? &block->at(base_linear + offset.x() + vps * (offset.y() + vps * offset.z()))
            : lookup.Find(base + offset);
    if (voxel == nullptr || !voxel->observed()) return std::nullopt;
    const double d = static_cast<double>(voxel->distance_m());
    Eigen::Vector3d w1d;  // per-axis weights of this corner
    for (int i = 0; i < 3; ++i) w1d[i] = offset[i] ? f[i] : 1.0 - f[i];
    out.distance_m += w1d.prod() * d;
    for (int i = 0; i < 3; ++i) {
      const double sign = offset[i] ? 1.0 : -1.0;
      d_df[i] += sign * w1d[(i + 1) % 3] * w1d[(i + 2) % 3] * d;
    }
  }
  out.gradient = d_df * grid.inv_voxel_size();
  return out;
}

// The reading's TSDF sample at q (point mapped into the reading) if it is a correspondence.
// Consecutive points mostly share a block (the isosurface is stored block by block), so one
// lookup cache serves all points of an evaluation.
std::optional<TsdfSample> Correspondence(const RegistrationPoint& point,
                                         const Eigen::Matrix3d& R_read_ref,
                                         const Eigen::Vector3d& q, double min_normal_cos,
                                         CachedLookup<voxel::DistanceVoxel>& lookup) {
  std::optional<TsdfSample> sample = Interpolate(lookup, q);
  if (!sample) return std::nullopt;
  const double norm = sample->gradient.norm();
  if (!(norm > 0.0) ||
      sample->gradient.dot(R_read_ref * point.normal_ref) < min_normal_cos * norm) {
    return std::nullopt;
  }
  return sample;
}

}  // namespace

bool YawWrapManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  for (int i = 0; i < 3; ++i) x_plus_delta[i] = x[i] + delta[i];
  x_plus_delta[3] = WrapAngle(x[3] + delta[3]);
  return true;
}

bool YawWrapManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Matrix4Row> j(jacobian);
  j.setIdentity();
  return true;
}

bool YawWrapManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  for (int i = 0; i < 3; ++i) y_minus_x[i] = y[i] - x[i];
  y_minus_x[3] = WrapAngle(y[3] - x[3]);
  return true;
}

bool YawWrapManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Matrix4Row> j(jacobian);
  j.setIdentity();
  return true;
}

RelativePoseCost::RelativePoseCost(const Pose4Dof& T_a_b, const Eigen::Matrix4d& information)
    : t_meas_(T_a_b.position()), yaw_meas_(T_a_b.yaw()) {
  const Eigen::LLT<Eigen::Matrix4d> llt(information);
  if (llt.info() != Eigen::Success) Die("RelativePoseCost: information is not positive definite");
  sqrt_information_ = llt.matrixL().transpose();
}

bool RelativePoseCost::Evaluate(double const* const* parameters, double* residuals,
                                double** jacobians) const {
  const double* a = parameters[0];
  const double* b = parameters[1];
  const double c = std::cos(a[3]);
  const double s = std::sin(a[3]);
  const Eigen::Vector3d d(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
  // v = R_z(yaw_a)^T (t_b - t_a)
  const Eigen::Vector3d v(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  Eigen::Vector4d e;
  e.head<3>() = v - t_meas_;
  e[3] = WrapAngle(b[3] - a[3] - yaw_meas_);
  Eigen::Map<Eigen::Vector4d> r(residuals);
  r = sqrt_information_ * e;
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) {
    Matrix4Row de_da = Matrix4Row::Zero();
    de_da.block<3, 3>(0, 0) << -c, -s, 0.0, s, -c, 0.0, 0.0, 0.0, -1.0;
    // d(R_z(yaw)^T d)/d yaw = -e_z x v
    de_da(0, 3) = v.y();
    de_da(1, 3) = -v.x();
    de_da(3, 3) = -1.0;
    Eigen::Map<Matrix4Row> j(jacobians[0]);
    j = sqrt_information_ * de_da;
  }
  if (jacobians[1] != nullptr) {
    Matrix4Row de_db = Matrix4Row::Zero();
    de_db.block<3, 3>(0, 0) << c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0;
    de_db(3, 3) = 1.0;
    Eigen::Map<Matrix4Row> j(jacobians[1]);
    j = sqrt_information_ * de_db;
  }
  return true;
}

std::optional<TsdfSample> InterpolateTsdf(const voxel::TsdfLayer& layer, const Eigen::Vector3d& p) {
  CachedLookup<voxel::TsdfVoxel> lookup(layer);
  return Interpolate(lookup, p);
}

std::optional<TsdfSample> InterpolateTsdf(const voxel::DistanceLayer& layer,
                                          const Eigen::Vector3d& p) {
  CachedLookup<voxel::DistanceVoxel> lookup(layer);
  return Interpolate(lookup, p);
}

std::optional<Eigen::Vector3d> SurfaceNormal(const voxel::TsdfLayer& layer,
                                             const Eigen::Vector3d& p) {
  const std::optional<TsdfSample> sample = InterpolateTsdf(layer, p);
  if (!sample) return std::nullopt;
  const double norm = sample->gradient.norm();
  // A TSDF gradient near a surface has length ~1; this only rejects flat (truncated) space.
  if (!(norm > 1e-3)) return std::nullopt;
  return Eigen::Vector3d(sample->gradient / norm);
}

RegistrationCost::RegistrationCost(std::vector<RegistrationPoint> points,
                                   const voxel::DistanceLayer& reading_tsdf,
                                   std::unique_ptr<ceres::LossFunction> point_loss)
    : points_(std::move(points)), reading_tsdf_(reading_tsdf), point_loss_(std::move(point_loss)) {
  if (points_.empty()) Die("RegistrationCost: needs at least one point");
  set_num_residuals(static_cast<int>(points_.size()));
  mutable_parameter_block_sizes()->push_back(kPoseParameters);
  mutable_parameter_block_sizes()->push_back(kPoseParameters);
}

bool RegistrationCost::Evaluate(double const* const* parameters, double* residuals,
                                double** jacobians) const {
  const double* ref = parameters[0];
  const double* read = parameters[1];
  const Eigen::Matrix3d R_ref = Eigen::AngleAxisd(ref[3], Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Matrix3d R_read = Eigen::AngleAxisd(read[3], Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Vector3d t_ref(ref[0], ref[1], ref[2]);
  const Eigen::Vector3d t_read(read[0], read[1], read[2]);
  const Eigen::Vector3d t_read_ref = R_read.transpose() * (t_ref - t_read);
  const Eigen::Matrix3d R_read_ref = R_read.transpose() * R_ref;
  double* j_ref = jacobians != nullptr ? jacobians[0] : nullptr;
  double* j_read = jacobians != nullptr ? jacobians[1] : nullptr;
  CachedLookup<voxel::DistanceVoxel> lookup(reading_tsdf_);
  for (size_t k = 0; k < points_.size(); ++k) {
    const Eigen::Vector3d& p = points_[k].p_ref;
    const Eigen::Vector3d q = R_read_ref * p + t_read_ref;
    const std::optional<TsdfSample> sample = Interpolate(lookup, q);
    double* row_ref = j_ref != nullptr ? j_ref + kPoseParameters * k : nullptr;
    double* row_read = j_read != nullptr ? j_read + kPoseParameters * k : nullptr;
    if (!sample) {
      residuals[k] = 0.0;
      if (row_ref != nullptr) std::fill(row_ref, row_ref + kPoseParameters, 0.0);
      if (row_read != nullptr) std::fill(row_read, row_read + kPoseParameters, 0.0);
      continue;
    }
    const double r = sample->distance_m;
    double scale = 1.0;  // d robust residual / d r
    residuals[k] = r;
    if (point_loss_) {
      double rho[3];
      point_loss_->Evaluate(r * r, rho);
      if (rho[0] > 0.0) {
        const double root = std::sqrt(rho[0]);
        residuals[k] = std::copysign(root, r);
        scale = rho[1] * std::abs(r) / root;
      } else {
        // r == 0 (or r^2 underflows): the limit of the expression above.
        residuals[k] = 0.0;
        scale = std::sqrt(rho[1]);
      }
    }
    if (row_ref == nullptr && row_read == nullptr) continue;
    // dq/dt_ref = R_read^T, dq/dt_read = -R_read^T, so dr/dt = +-(R_read g)^T.
    const Eigen::Vector3d g_I = R_read * sample->gradient;
    if (row_ref != nullptr) {
      const Eigen::Vector3d p_rot = R_ref * p;  // d(R_ref p)/d yaw_ref = e_z x p_rot
      row_ref[0] = scale * g_I.x();
      row_ref[1] = scale * g_I.y();
      row_ref[2] = scale * g_I.z();
      row_ref[3] = scale * (-g_I.x() * p_rot.y() + g_I.y() * p_rot.x());
    }
    if (row_read != nullptr) {
      // d(R_read^T x)/d yaw_read = -e_z x q
      row_read[0] = -scale * g_I.x();
      row_read[1] = -scale * g_I.y();
      row_read[2] = -scale * g_I.z();
      row_read[3] = scale * (sample->gradient.x() * q.y() - sample->gradient.y() * q.x());
    }
  }
  return true;
}

std::vector<RegistrationPoint> CorrespondingPoints(std::vector<RegistrationPoint> points,
                                                   const voxel::DistanceLayer& reading_tsdf,
                                                   double min_normal_cos, const double* ref,
                                                   const double* read) {
  const Pose4Dof T_I_ref(Eigen::Vector3d(ref[0], ref[1], ref[2]), ref[3]);
  const Pose4Dof T_I_read(Eigen::Vector3d(read[0], read[1], read[2]), read[3]);
  const Pose4Dof T_read_ref = T_I_read.Inverse() * T_I_ref;
  const Eigen::Matrix3d R_read_ref = T_read_ref.ToTransform().linear();
  CachedLookup<voxel::DistanceVoxel> lookup(reading_tsdf);
  const auto lost = [&](const RegistrationPoint& point) {
    return !Correspondence(point, R_read_ref, T_read_ref * point.p_ref, min_normal_cos, lookup);
  };
  points.erase(std::remove_if(points.begin(), points.end(), lost), points.end());
  return points;
}

}  // namespace glocal::submaps
