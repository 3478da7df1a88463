// The pose graph's cost functions: analytic Jacobians against Ceres autodiff (relative pose) and
// central differences (TSDF registration), the TSDF interpolation against voxel/queries.h, and
// the yaw manifold.

#include "glocal/submaps/registration_cost.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>

#include <ceres/autodiff_cost_function.h>
#include <ceres/jet.h>

#include "glocal/common/random.h"
#include "glocal/voxel/queries.h"
#include "test_support.h"

namespace glocal::submaps {
namespace {

using Parameters = std::array<double, 4>;
using JacobianRows = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;

Parameters ToParameters(const Pose4Dof& pose) {
  return {pose.position().x(), pose.position().y(), pose.position().z(), pose.yaw()};
}

Parameters RandomPose(Rng& rng) {
  return {rng.Uniform(-10.0, 10.0), rng.Uniform(-10.0, 10.0), rng.Uniform(-2.0, 2.0),
          rng.Uniform(-std::numbers::pi, std::numbers::pi)};
}

double Value(double x) { return x; }
template <class T, int N>
double Value(const ceres::Jet<T, N>& x) {
  return x.a;
}

// The relative-pose residual written independently, for autodiff. The wrap subtracts a
// locally constant multiple of 2 pi, so its derivative is 1 as in the analytic cost.
struct RelativePoseResidual {
  Eigen::Vector3d t_meas;
  double yaw_meas;
  Eigen::Matrix4d sqrt_information;

  template <class T>
  bool operator()(const T* a, const T* b, T* residual) const {
    using std::cos;
    using std::sin;
    const T c = cos(a[3]);
    const T s = sin(a[3]);
    const T dx = b[0] - a[0];
    const T dy = b[1] - a[1];
    const T dz = b[2] - a[2];
    T e[4];
    e[0] = c * dx + s * dy - T(t_meas.x());
    e[1] = -s * dx + c * dy - T(t_meas.y());
    e[2] = dz - T(t_meas.z());
    const T dyaw = b[3] - a[3] - T(yaw_meas);
    const double turns = std::floor((Value(dyaw) + std::numbers::pi) / (2.0 * std::numbers::pi));
    e[3] = dyaw - T(2.0 * std::numbers::pi * turns);
    for (int i = 0; i < 4; ++i) {
      residual[i] = T(0.0);
      for (int j = 0; j < 4; ++j) residual[i] += T(sqrt_information(i, j)) * e[j];
    }
    return true;
  }
};

TEST(RelativePoseCost, AnalyticJacobiansMatchAutodiff) {
  Rng rng(7, "test/relative_pose_cost");
  for (int trial = 0; trial < 50; ++trial) {
    const Parameters a = RandomPose(rng);
    const Parameters b = RandomPose(rng);
    const Pose4Dof measurement(
        Eigen::Vector3d(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-1, 1)),
        rng.Uniform(-3.0, 3.0));
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) m.data()[i] = rng.Uniform(-1.0, 1.0);
    const Eigen::Matrix4d information = m * m.transpose() + 0.5 * Eigen::Matrix4d::Identity();

    const RelativePoseCost analytic(measurement, information);
    // U = L^T with information = L L^T: |U e|^2 = e^T information e.
    const Eigen::Matrix4d U = analytic.sqrt_information();
    EXPECT_TRUE((U.transpose() * U).isApprox(information, 1e-12));
    ceres::AutoDiffCostFunction<RelativePoseResidual, 4, 4, 4> autodiff(
        new RelativePoseResidual{measurement.position(), measurement.yaw(), U});

    const double* parameters[2] = {a.data(), b.data()};
    Eigen::Vector4d r_analytic, r_autodiff;
    Eigen::Matrix<double, 4, 4, Eigen::RowMajor> ja_analytic, jb_analytic, ja_auto, jb_auto;
    double* j_analytic[2] = {ja_analytic.data(), jb_analytic.data()};
    double* j_auto[2] = {ja_auto.data(), jb_auto.data()};
    ASSERT_TRUE(analytic.Evaluate(parameters, r_analytic.data(), j_analytic));
    ASSERT_TRUE(autodiff.Evaluate(parameters, r_autodiff.data(), j_auto));
    // Both are the same floating-point formulas up to evaluation order: 1e-9 absolute.
    EXPECT_LT((r_analytic - r_autodiff).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
    EXPECT_LT((ja_analytic - ja_auto).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
    EXPECT_LT((jb_analytic - jb_auto).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
  }
}

TEST(RelativePoseCost, ZeroForTheMeasuredPoseAndWrapsYaw) {
  const Pose4Dof T_I_a(Eigen::Vector3d(1.0, -2.0, 0.5), 3.0);
  const Pose4Dof T_a_b(Eigen::Vector3d(0.3, 0.4, -0.1), 0.5);  // yaw of b wraps past pi
  const Pose4Dof T_I_b = T_I_a * T_a_b;
  const Parameters a = ToParameters(T_I_a);
  const Parameters b = ToParameters(T_I_b);
  ASSERT_LT(b[3], 0.0);
  const RelativePoseCost cost(T_a_b, Eigen::Vector4d(50, 50, 100, 100).asDiagonal());
  const double* parameters[2] = {a.data(), b.data()};
  Eigen::Vector4d r;
  ASSERT_TRUE(cost.Evaluate(parameters, r.data(), nullptr));
  EXPECT_LT(r.cwiseAbs().maxCoeff(), 1e-12);
}

TEST(YawWrapManifold, PlusWrapsAndMinusTakesTheShortWay) {
  const YawWrapManifold manifold;
  const double x[4] = {1.0, 2.0, 3.0, 3.0};
  const double delta[4] = {0.5, -0.5, 0.25, 0.5};
  double y[4];
  ASSERT_TRUE(manifold.Plus(x, delta, y));
  EXPECT_DOUBLE_EQ(y[0], 1.5);
  EXPECT_DOUBLE_EQ(y[1], 1.5);
  EXPECT_DOUBLE_EQ(y[2], 3.25);
  EXPECT_NEAR(y[3], 3.5 - 2.0 * std::numbers::pi, 1e-12);
  double back[4];
  ASSERT_TRUE(manifold.Minus(y, x, back));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(back[i], delta[i], 1e-12) << i;
}

// Two overlapping maze submaps, the reference (1) and the reading (0), at their true poses.
struct Pair {
  const ProcessedSubmap& reference = test::MazeSubmaps()[1];
  const ProcessedSubmap& reading = test::MazeSubmaps()[0];
  Parameters ref = ToParameters(reference.submap.T_O_M);
  Parameters read = ToParameters(reading.submap.T_O_M);

  // Every 10th isosurface point of the reference (with its normal) that lands in the reading's
  // observed TSDF.
  std::vector<RegistrationPoint> Points() const {
    const Pose4Dof T_read_ref = reading.submap.T_O_M.Inverse() * reference.submap.T_O_M;
    std::vector<RegistrationPoint> points;
    for (size_t i = 0; i < reference.surface_M.size(); i += 10) {
      const Eigen::Vector3d p = reference.surface_M[i].cast<double>();
      const std::optional<Eigen::Vector3d> normal = SurfaceNormal(reference.submap.tsdf, p);
      if (normal && InterpolateTsdf(reading.submap.tsdf, T_read_ref * p)) {
        points.push_back({.p_ref = p, .normal_ref = *normal});
      }
    }
    return points;
  }
};

TEST(InterpolateTsdf, MatchesTheMapQueryAndItsGradientTheDifferences) {
  const Pair pair;
  const voxel::TsdfLayer& tsdf = pair.reading.submap.tsdf;
  Rng rng(3, "test/interpolate_tsdf");
  int checked = 0;
  const double h = 1e-6;
  for (const Eigen::Vector3f& s : pair.reading.surface_M) {
    if (checked >= 300) break;
    const Eigen::Vector3d p =
        s.cast<double>() +
        Eigen::Vector3d(rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3));
    const std::optional<TsdfSample> sample = InterpolateTsdf(tsdf, p);
    const std::optional<float> query =
        voxel::TsdfDistanceAt(tsdf, p, voxel::Interpolation::kTrilinear);
    ASSERT_EQ(sample.has_value(), query.has_value());
    // The compact distances registration reads give the same sample, bit for bit.
    const std::optional<TsdfSample> compact = InterpolateTsdf(pair.reading.distances, p);
    ASSERT_EQ(compact.has_value(), sample.has_value());
    if (!sample) continue;
    EXPECT_EQ(compact->distance_m, sample->distance_m);
    EXPECT_EQ(compact->gradient, sample->gradient);
    // The query rounds to float.
    EXPECT_NEAR(sample->distance_m, *query, 1e-6);
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d step = Eigen::Vector3d::Unit(i) * h;
      const std::optional<TsdfSample> plus = InterpolateTsdf(tsdf, p + step);
      const std::optional<TsdfSample> minus = InterpolateTsdf(tsdf, p - step);
      ASSERT_TRUE(plus && minus);
      // Trilinear interpolation is linear along each axis inside a cell: differences are exact
      // up to rounding (1e-6 of a distance derivative of order 1).
      EXPECT_NEAR(sample->gradient[i], (plus->distance_m - minus->distance_m) / (2 * h), 1e-6);
    }
    ++checked;
  }
  EXPECT_EQ(checked, 300);
}

// Central differences of the cost's own residuals, compared only for points whose trilinear
// cell does not change within +-h (the interpolation has kinks at cell faces).
void ExpectJacobiansMatchDifferences(const RegistrationCost& cost, const Parameters& ref,
                                     const Parameters& read,
                                     const std::vector<RegistrationPoint>& points,
                                     const voxel::Grid& grid) {
  const int n = static_cast<int>(points.size());
  Eigen::VectorXd r(n);
  JacobianRows j_ref(n, 4), j_read(n, 4);
  const double* parameters[2] = {ref.data(), read.data()};
  double* jacobians[2] = {j_ref.data(), j_read.data()};
  ASSERT_TRUE(cost.Evaluate(parameters, r.data(), jacobians));

  const double h = 1e-6;
  auto cell = [&](const Parameters& a, const Parameters& b, int k) {
    const Pose4Dof T_I_a(Eigen::Vector3d(a[0], a[1], a[2]), a[3]);
    const Pose4Dof T_I_b(Eigen::Vector3d(b[0], b[1], b[2]), b[3]);
    const Eigen::Vector3d q = (T_I_b.Inverse() * T_I_a) * points[k].p_ref;
    return Eigen::Vector3i(
        (q * grid.inv_voxel_size() - Eigen::Vector3d::Constant(0.5)).array().floor().cast<int>());
  };
  int compared = 0, with_correspondence = 0;
  std::vector<bool> smooth(n, true);
  std::array<JacobianRows, 2> numeric = {JacobianRows(n, 4), JacobianRows(n, 4)};
  for (int block = 0; block < 2; ++block) {
    for (int i = 0; i < 4; ++i) {
      Parameters ref_plus = ref, ref_minus = ref, read_plus = read, read_minus = read;
      (block == 0 ? ref_plus : read_plus)[i] += h;
      (block == 0 ? ref_minus : read_minus)[i] -= h;
      Eigen::VectorXd r_plus(n), r_minus(n);
      const double* p_plus[2] = {ref_plus.data(), read_plus.data()};
      const double* p_minus[2] = {ref_minus.data(), read_minus.data()};
      ASSERT_TRUE(cost.Evaluate(p_plus, r_plus.data(), nullptr));
      ASSERT_TRUE(cost.Evaluate(p_minus, r_minus.data(), nullptr));
      numeric[block].col(i) = (r_plus - r_minus) / (2 * h);
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3i c = cell(ref, read, k);
        smooth[k] =
            smooth[k] && cell(ref_plus, read_plus, k) == c && cell(ref_minus, read_minus, k) == c;
      }
    }
  }
  for (int k = 0; k < n; ++k) {
    if (j_ref.row(k).isZero(0.0) && j_read.row(k).isZero(0.0) && r[k] == 0.0) continue;
    ++with_correspondence;
    if (!smooth[k]) continue;
    ++compared;
    // Rounding of differences at h = 1e-6 on derivatives of order 1-10: 1e-5 absolute.
    EXPECT_LT((j_ref.row(k) - numeric[0].row(k)).cwiseAbs().maxCoeff(), 1e-5) << "point " << k;
    EXPECT_LT((j_read.row(k) - numeric[1].row(k)).cwiseAbs().maxCoeff(), 1e-5) << "point " << k;
  }
  EXPECT_GT(with_correspondence, n / 2);
  EXPECT_GT(compared, with_correspondence * 9 / 10);
}

TEST(RegistrationCost, AnalyticJacobiansMatchCentralDifferences) {
  const Pair pair;
  const std::vector<RegistrationPoint> points = pair.Points();
  ASSERT_GT(points.size(), 200u);
  Rng rng(11, "test/registration_cost");
  for (const char* loss : {"none", "huber"}) {
    std::unique_ptr<ceres::LossFunction> point_loss;
    if (std::string(loss) == "huber") point_loss = std::make_unique<ceres::HuberLoss>(0.05);
    const RegistrationCost cost(points, pair.reading.distances, std::move(point_loss));
    for (int trial = 0; trial < 5; ++trial) {
      // Random poses near the truth: the points stay in the reading's truncation band.
      Parameters ref = pair.ref, read = pair.read;
      for (int i = 0; i < 3; ++i) {
        ref[i] += rng.Uniform(-0.1, 0.1);
        read[i] += rng.Uniform(-0.1, 0.1);
      }
      ref[3] += rng.Uniform(-0.03, 0.03);
      read[3] += rng.Uniform(-0.03, 0.03);
      SCOPED_TRACE(std::string("loss ") + loss + ", trial " + std::to_string(trial));
      ExpectJacobiansMatchDifferences(cost, ref, read, points, pair.reading.grid());
    }
  }
}

TEST(RegistrationCost, ResidualIsTheReadingTsdfAtTheMappedPoint) {
  const Pair pair;
  std::vector<RegistrationPoint> points = pair.Points();
  // Far outside the reading submap.
  points.push_back(
      {.p_ref = Eigen::Vector3d(500.0, 500.0, 500.0), .normal_ref = Eigen::Vector3d::UnitX()});
  const RegistrationCost cost(points, pair.reading.distances, nullptr);
  const int n = static_cast<int>(points.size());
  const Parameters ref = {pair.ref[0] + 0.05, pair.ref[1] - 0.04, pair.ref[2], pair.ref[3] + 0.01};
  const Parameters& read = pair.read;
  Eigen::VectorXd r(n);
  JacobianRows j_ref(n, 4), j_read(n, 4);
  const double* parameters[2] = {ref.data(), read.data()};
  double* jacobians[2] = {j_ref.data(), j_read.data()};
  ASSERT_TRUE(cost.Evaluate(parameters, r.data(), jacobians));
  const Pose4Dof T_read_ref = pair.reading.submap.T_O_M.Inverse() *
                              Pose4Dof(Eigen::Vector3d(ref[0], ref[1], ref[2]), ref[3]);
  int with_correspondence = 0;
  for (int k = 0; k + 1 < n; ++k) {
    const std::optional<float> d = voxel::TsdfDistanceAt(
        pair.reading.submap.tsdf, T_read_ref * points[k].p_ref, voxel::Interpolation::kTrilinear);
    if (!d) {
      EXPECT_EQ(r[k], 0.0);
      continue;
    }
    ++with_correspondence;
    EXPECT_NEAR(r[k], *d, 1e-6) << "point " << k;
  }
  EXPECT_GT(with_correspondence, n / 2);
  // Normal test off (cosine -1): every point in the observed TSDF corresponds.
  EXPECT_EQ(
      CorrespondingPoints(points, pair.reading.distances, -1.0, ref.data(), read.data()).size(),
      static_cast<size_t>(with_correspondence));
  // No correspondence: zero residual, zero Jacobian.
  EXPECT_EQ(r[n - 1], 0.0);
  EXPECT_TRUE(j_ref.row(n - 1).isZero(0.0));
  EXPECT_TRUE(j_read.row(n - 1).isZero(0.0));
  // The points are fixed: evaluating again gives the same residuals bit for bit.
  Eigen::VectorXd again(n);
  ASSERT_TRUE(cost.Evaluate(parameters, again.data(), nullptr));
  EXPECT_EQ(again, r);
}

TEST(RegistrationCost, RobustResidualSquaresToTheLoss) {
  const Pair pair;
  const std::vector<RegistrationPoint> points = pair.Points();
  const int n = static_cast<int>(points.size());
  const double scale = 0.05;
  const RegistrationCost plain(points, pair.reading.distances, nullptr);
  const RegistrationCost robust(points, pair.reading.distances,
                                std::make_unique<ceres::HuberLoss>(scale));
  // Offset the reference so that many points lie beyond the Huber scale.
  const Parameters ref = {pair.ref[0] + 0.2, pair.ref[1], pair.ref[2], pair.ref[3]};
  const double* parameters[2] = {ref.data(), pair.read.data()};
  Eigen::VectorXd r_plain(n), r_robust(n);
  ASSERT_TRUE(plain.Evaluate(parameters, r_plain.data(), nullptr));
  ASSERT_TRUE(robust.Evaluate(parameters, r_robust.data(), nullptr));
  const ceres::HuberLoss huber(scale);
  int beyond = 0;
  for (int k = 0; k < n; ++k) {
    double rho[3];
    huber.Evaluate(r_plain[k] * r_plain[k], rho);
    EXPECT_NEAR(r_robust[k] * r_robust[k], rho[0], 1e-12) << "point " << k;
    EXPECT_GE(r_robust[k] * r_plain[k], 0.0) << "the sign is kept, point " << k;
    beyond += std::abs(r_plain[k]) > scale;
  }
  EXPECT_GT(beyond, n / 10);
}

TEST(RegistrationCost, NormalTestRejectsTheOtherSideOfASurface) {
  const Pair pair;
  std::vector<RegistrationPoint> points = pair.Points();
  std::vector<RegistrationPoint> flipped = points;
  for (RegistrationPoint& p : flipped) p.normal_ref = -p.normal_ref;
  const size_t matched =
      CorrespondingPoints(points, pair.reading.distances, 0.5, pair.ref.data(), pair.read.data())
          .size();
  // At the true poses the surfaces agree, so nearly all points match with their own normals
  // and almost none with reversed ones.
  EXPECT_GT(matched, points.size() * 8 / 10);
  EXPECT_LT(
      CorrespondingPoints(flipped, pair.reading.distances, 0.5, pair.ref.data(), pair.read.data())
          .size(),
      matched / 20);
}

// The correspondences are decided when the cost is built: during a solve a point keeps its
// residual where the normal test would now reject it (a point that toggled made the cost jump).
TEST(RegistrationCost, CorrespondencesAreFixedWhenTheCostIsBuilt) {
  const Pair pair;
  std::vector<RegistrationPoint> flipped = pair.Points();
  for (RegistrationPoint& p : flipped) p.normal_ref = -p.normal_ref;
  const RegistrationCost cost(flipped, pair.reading.distances, nullptr);
  const int n = static_cast<int>(flipped.size());
  Eigen::VectorXd r(n);
  const double* parameters[2] = {pair.ref.data(), pair.read.data()};
  ASSERT_TRUE(cost.Evaluate(parameters, r.data(), nullptr));
  const Pose4Dof T_read_ref =
      pair.reading.submap.T_O_M.Inverse() *
      Pose4Dof(Eigen::Vector3d(pair.ref[0], pair.ref[1], pair.ref[2]), pair.ref[3]);
  int with_distance = 0;
  for (int k = 0; k < n; ++k) {
    const std::optional<float> d = voxel::TsdfDistanceAt(
        pair.reading.submap.tsdf, T_read_ref * flipped[k].p_ref, voxel::Interpolation::kTrilinear);
    if (!d) continue;
    ++with_distance;
    EXPECT_NEAR(r[k], *d, 1e-6) << "point " << k;
  }
  EXPECT_GT(with_distance, n * 8 / 10);
}

TEST(SurfaceNormal, PointsOutOfTheSurface) {
  const ProcessedSubmap& s = test::MazeSubmaps()[0];
  int checked = 0;
  for (size_t i = 0; i < s.surface_M.size() && checked < 200; i += 13) {
    const Eigen::Vector3d p = s.surface_M[i].cast<double>();
    const std::optional<Eigen::Vector3d> n = SurfaceNormal(s.submap.tsdf, p);
    if (!n) continue;
    EXPECT_NEAR(n->norm(), 1.0, 1e-12);
    // Stepping along the normal goes from the surface into free space.
    const std::optional<TsdfSample> out = InterpolateTsdf(s.submap.tsdf, p + 0.1 * *n);
    const std::optional<TsdfSample> in = InterpolateTsdf(s.submap.tsdf, p - 0.1 * *n);
    if (!out || !in) continue;
    EXPECT_GT(out->distance_m, in->distance_m) << "point " << i;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

}  // namespace
}  // namespace glocal::submaps
