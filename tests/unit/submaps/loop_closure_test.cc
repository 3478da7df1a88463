// Loop closures: mapping place-recognition closures to submaps, GICP refinement and its
// acceptance tests, the consistency gate. The maze flight is drift-free, so the submaps'
// odometry poses are the truth.

#include "glocal/submaps/loop_closure.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>
#include <utility>
#include <vector>

#include "glocal/common/random.h"
#include "glocal/sensing/lidar.h"
#include "glocal/voxel/queries.h"
#include "test_support.h"

namespace glocal::submaps {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const Eigen::Matrix4d kInformation = Eigen::Vector4d(100.0, 100.0, 200.0, 200.0).asDiagonal();

const std::map<uint32_t, ProcessedSubmap>& SubmapsById() {
  static const std::map<uint32_t, ProcessedSubmap> by_id = [] {
    std::map<uint32_t, ProcessedSubmap> out;
    for (const ProcessedSubmap& s : test::MazeSubmaps()) out.emplace(s.id(), s);
    return out;
  }();
  return by_id;
}

const ProcessedSubmap& Submap(uint32_t id) { return SubmapsById().at(id); }

// The lidar mount of the default sensing config, as the caller passes it.
Transform MountT_B_S() { return sensing::Lidar(sensing::LidarConfig{}).T_B_S(); }

Pose4Dof TrueRelative(uint32_t a, uint32_t b) {
  return Submap(a).submap.T_O_M.Inverse() * Submap(b).submap.T_O_M;
}

// The fraction of b's isosurface points that lie on a's isosurface (within 0.2 m by a's TSDF)
// when b is placed at its true pose: how much of the same surface the two submaps hold.
double TrueOverlap(uint32_t a, uint32_t b) {
  const Transform T_a_b = TrueRelative(a, b).ToTransform();
  size_t on_surface = 0;
  for (const Eigen::Vector3f& p_b : Submap(b).surface_M) {
    const std::optional<float> d = voxel::TsdfDistanceAt(
        Submap(a).submap.tsdf, T_a_b * p_b.cast<double>(), voxel::Interpolation::kTrilinear);
    if (d && std::abs(*d) <= 0.2f) ++on_surface;
  }
  return static_cast<double>(on_surface) / Submap(b).surface_M.size();
}

// The true body pose at `stamp` (the flight is drift-free: odometry is the truth).
Pose4Dof BodyPoseAt(SimTime stamp) {
  for (const auto& [id, s] : SubmapsById()) {
    if (std::optional<Transform> T_O_S = s.SensorPoseAt(stamp)) {
      return Pose4Dof::FromTransform(*T_O_S * MountT_B_S().inverse());
    }
  }
  ADD_FAILURE() << "no submap covers " << stamp.ToString();
  return Pose4Dof();
}

// Place-recognition noise (the sensing defaults: 0.15 m in x and y, 0.05 m in z, 0.05 rad).
Pose4Dof Noisy(const Pose4Dof& truth, Rng& rng) {
  const Pose4Dof noise(Vector3(rng.Normal(0.0, 0.15), rng.Normal(0.0, 0.15), rng.Normal(0.0, 0.05)),
                       rng.Normal(0.0, 0.05));
  return truth * noise;
}

// Path length between the middle scans of two submaps, along the recorded scan positions.
double PathLength(uint32_t a, uint32_t b) {
  const SimTime from = std::min(Submap(a).middle_stamp(), Submap(b).middle_stamp());
  const SimTime to = std::max(Submap(a).middle_stamp(), Submap(b).middle_stamp());
  std::map<SimTime, Vector3> positions;
  for (const auto& [id, s] : SubmapsById()) {
    for (size_t k = 0; k < s.submap.scan_stamps.size(); ++k) {
      const SimTime t = s.submap.scan_stamps[k];
      if (t >= from && t <= to) positions.emplace(t, s.submap.T_O_S[k].translation());
    }
  }
  double length = 0.0;
  for (auto it = positions.begin(); it != positions.end() && std::next(it) != positions.end();
       ++it) {
    length += (std::next(it)->second - it->second).norm();
  }
  return length;
}

TEST(LoopClosureConfig, DefaultsAreValidAndBadValuesAreNamed) {
  EXPECT_TRUE(ValidateConfig(LoopClosureConfig{}).ok());
  LoopClosureConfig bad;
  bad.gicp_max_correspondence_distance_m = 0.0;
  bad.min_overlap_fraction = 1.5;
  bad.min_points = 10;  // not above the 20 covariance neighbours
  bad.gate_fraction = -0.1;
  const ConfigErrors errors = ValidateConfig(bad, "loop_closure");
  ASSERT_EQ(errors.errors().size(), 4u) << errors.ToString();
  const std::string text = errors.ToString();
  EXPECT_NE(text.find("loop_closure.gicp_max_correspondence_distance_m: 0: must be > 0"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("loop_closure.min_overlap_fraction: 1.5"), std::string::npos) << text;
  EXPECT_NE(text.find("loop_closure.min_points: 10"), std::string::npos) << text;
  EXPECT_NE(text.find("loop_closure.gate_fraction: -0.1"), std::string::npos) << text;
}

TEST(LoopClosureMapToSubmaps, TrueBodyPoseGivesTrueSubmapPose) {
  ASSERT_GE(SubmapsById().size(), 10u);
  const Transform T_B_S = MountT_B_S();
  int turning_pairs = 0;
  for (const auto& [a, b] :
       std::vector<std::pair<uint32_t, uint32_t>>{{0, 3}, {1, 5}, {2, 9}, {7, 4}, {8, 0}, {3, 4}}) {
    // A middle scan is nearest to its own submap's middle; half a scan period later too.
    const SimTime stamp_a = Submap(a).middle_stamp();
    const SimTime stamp_b = Submap(b).middle_stamp() + SimTime::FromSeconds(0.05);
    const Pose4Dof T_Ba_Bb = BodyPoseAt(stamp_a).Inverse() * BodyPoseAt(stamp_b);
    const Result<RelativePoseEdge> edge =
        MapToSubmaps(stamp_a, stamp_b, T_Ba_Bb, kInformation, T_B_S, SubmapsById());
    ASSERT_TRUE(edge.ok()) << edge.reason();
    EXPECT_EQ(edge->id_a, a);
    EXPECT_EQ(edge->id_b, b);
    EXPECT_TRUE(edge->T_a_b.IsApprox(TrueRelative(a, b), 1e-9))
        << a << " -> " << b << ": " << edge->T_a_b.position().transpose() << " yaw "
        << edge->T_a_b.yaw() << " vs " << TrueRelative(a, b).position().transpose() << " yaw "
        << TrueRelative(a, b).yaw();
    EXPECT_EQ(edge->information, kInformation);
    // The mount matters: taken as identity, the pitched sensor frame would be projected to 4-DoF.
    if (std::abs(WrapAngle(T_Ba_Bb.yaw())) > 0.3) {
      const Result<RelativePoseEdge> unmounted = MapToSubmaps(
          stamp_a, stamp_b, T_Ba_Bb, kInformation, Transform::Identity(), SubmapsById());
      ASSERT_TRUE(unmounted.ok()) << unmounted.reason();
      EXPECT_GT(Discrepancy(unmounted->T_a_b, TrueRelative(a, b)).position_m, 0.05);
      ++turning_pairs;
    }
  }
  EXPECT_GE(turning_pairs, 2);
}

TEST(LoopClosureMapToSubmaps, PicksTheSubmapWithTheNearestMiddle) {
  const Transform T_B_S = MountT_B_S();
  const uint32_t i = 4;
  const SimTime middle = Submap(i).middle_stamp();
  const SimTime next_middle = Submap(i + 1).middle_stamp();
  // Two stamps both submaps i and i+1 hold, one nearer each middle.
  const int64_t gap_ns = (next_middle - middle).nanoseconds();
  const SimTime near_i = middle + SimTime::FromNanoseconds(gap_ns / 3);
  const SimTime near_next = middle + SimTime::FromNanoseconds(2 * gap_ns / 3);
  for (const SimTime t : {near_i, near_next}) {
    ASSERT_TRUE(Submap(i).SensorPoseAt(t).has_value()) << t.ToString();
    ASSERT_TRUE(Submap(i + 1).SensorPoseAt(t).has_value()) << t.ToString();
  }
  const SimTime far = Submap(0).middle_stamp();
  for (const auto& [stamp, expected] : {std::pair{near_i, i}, std::pair{near_next, i + 1}}) {
    const Pose4Dof T_Ba_Bb = BodyPoseAt(far).Inverse() * BodyPoseAt(stamp);
    const Result<RelativePoseEdge> edge =
        MapToSubmaps(far, stamp, T_Ba_Bb, kInformation, T_B_S, SubmapsById());
    ASSERT_TRUE(edge.ok()) << edge.reason();
    EXPECT_EQ(edge->id_a, 0u);
    EXPECT_EQ(edge->id_b, expected) << stamp.ToString();
    EXPECT_TRUE(edge->T_a_b.IsApprox(TrueRelative(0, expected), 1e-9));
  }
}

TEST(LoopClosureMapToSubmaps, RejectsWithReasons) {
  const Transform T_B_S = MountT_B_S();
  const auto& submaps = SubmapsById();
  const SimTime t0 = Submap(0).middle_stamp();
  const SimTime t5 = Submap(5).middle_stamp();
  const Pose4Dof T(Vector3(1.0, 2.0, 0.0), 0.3);
  const auto reason = [](const Result<RelativePoseEdge>& r) {
    EXPECT_FALSE(r.ok());
    return r.ok() ? std::string() : r.reason();
  };

  const SimTime after_end = submaps.rbegin()->second.submap.end + SimTime::FromSeconds(1.0);
  std::string why = reason(MapToSubmaps(t0, after_end, T, kInformation, T_B_S, submaps));
  EXPECT_NE(why.find("stamp_b"), std::string::npos) << why;
  EXPECT_NE(why.find("lies in no submap"), std::string::npos) << why;

  why = reason(MapToSubmaps(t0, t5, T, kInformation, T_B_S, {}));
  EXPECT_NE(why.find("there are no submaps"), std::string::npos) << why;

  why = reason(MapToSubmaps(t5, t5 + SimTime::FromSeconds(0.5), T, kInformation, T_B_S, submaps));
  EXPECT_NE(why.find("fall in submap 5"), std::string::npos) << why;

  const double nan = std::numeric_limits<double>::quiet_NaN();
  why = reason(
      MapToSubmaps(t0, t5, Pose4Dof(Vector3(nan, 0.0, 0.0), 0.0), kInformation, T_B_S, submaps));
  EXPECT_NE(why.find("relative body pose is not finite"), std::string::npos) << why;

  Eigen::Matrix4d indefinite = kInformation;
  indefinite(2, 2) = -1.0;
  why = reason(MapToSubmaps(t0, t5, T, indefinite, T_B_S, submaps));
  EXPECT_NE(why.find("not positive definite"), std::string::npos) << why;

  Eigen::Matrix4d asymmetric = kInformation;
  asymmetric(0, 1) = 5.0;
  why = reason(MapToSubmaps(t0, t5, T, asymmetric, T_B_S, submaps));
  EXPECT_NE(why.find("not symmetric"), std::string::npos) << why;

  Eigen::Matrix4d not_finite = kInformation;
  not_finite(3, 3) = nan;
  why = reason(MapToSubmaps(t0, t5, T, not_finite, T_B_S, submaps));
  EXPECT_NE(why.find("information matrix is not finite"), std::string::npos) << why;

  Transform scaled = T_B_S;
  scaled.linear() *= 1.1;
  why = reason(MapToSubmaps(t0, t5, T, kInformation, scaled, submaps));
  EXPECT_NE(why.find("not a rigid transform"), std::string::npos) << why;
}

struct ErrorStats {
  double before_m = 0.0, after_m = 0.0, before_rad = 0.0, after_rad = 0.0;
  double wall_s = 0.0;  // printed, never asserted
  int n = 0;
};

TEST(LoopClosureRefineWithGicp, ReducesPlaceRecognitionNoiseOnOverlappingPairs) {
  const LoopClosureConfig config;
  ErrorStats total;
  for (const auto& [a, b] : std::vector<std::pair<uint32_t, uint32_t>>{
           {0, 1}, {2, 3}, {5, 6}, {8, 9}, {0, 2}, {3, 5}, {6, 8}}) {
    const Pose4Dof truth = TrueRelative(a, b);
    for (const uint64_t seed : {1u, 2u, 3u}) {
      Rng rng(seed * 100 + a * 10 + b, "test/loop_closure/noise");
      const Pose4Dof initial = Noisy(truth, rng);
      const auto start = std::chrono::steady_clock::now();
      const Result<RefinedClosure> refined = RefineWithGicp(Submap(a), Submap(b), initial, config);
      total.wall_s +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      ASSERT_TRUE(refined.ok()) << a << " -> " << b << " seed " << seed << ": " << refined.reason();
      const PoseDiscrepancy before = Discrepancy(initial, truth);
      const PoseDiscrepancy after = Discrepancy(refined->T_a_b, truth);
      std::printf(
          "  %u -> %u seed %lu: error %.3f m %.2f deg -> %.3f m %.2f deg  (overlap %.2f -> %.2f, "
          "rms %.3f m, tilt %.2f deg, %d it, %zu/%zu pts)\n",
          a, b, static_cast<unsigned long>(seed), before.position_m, before.yaw_rad / kDeg,
          after.position_m, after.yaw_rad / kDeg, refined->initial_overlap_fraction,
          refined->overlap_fraction, refined->rms_m, refined->tilt_deg, refined->iterations,
          refined->source_points, refined->target_points);
      EXPECT_TRUE(refined->converged);
      EXPECT_EQ(refined->T_a_b_initial.position(), initial.position());
      total.before_m += before.position_m;
      total.after_m += after.position_m;
      total.before_rad += before.yaw_rad;
      total.after_rad += after.yaw_rad;
      ++total.n;
    }
  }
  std::printf(
      "  mean error: %.3f m %.2f deg before, %.3f m %.2f deg after (%d closures, %.0f ms each)\n",
      total.before_m / total.n, total.before_rad / total.n / kDeg, total.after_m / total.n,
      total.after_rad / total.n / kDeg, total.n, 1e3 * total.wall_s / total.n);
  // Measured: 0.166 m, 2.72 deg -> 0.020 m, 0.22 deg (88 % and 92 % less); asserted: 75 %.
  EXPECT_LT(total.after_m, 0.25 * total.before_m);
  EXPECT_LT(total.after_rad, 0.25 * total.before_rad);
}

TEST(LoopClosureRefineWithGicp, IsDeterministic) {
  const LoopClosureConfig config;
  Rng rng(7, "test/loop_closure/noise");
  const Pose4Dof initial = Noisy(TrueRelative(3, 4), rng);
  const Result<RefinedClosure> first = RefineWithGicp(Submap(3), Submap(4), initial, config);
  const Result<RefinedClosure> second = RefineWithGicp(Submap(3), Submap(4), initial, config);
  ASSERT_TRUE(first.ok()) << first.reason();
  ASSERT_TRUE(second.ok()) << second.reason();
  EXPECT_EQ(first->T_a_b.position(), second->T_a_b.position());
  EXPECT_EQ(first->T_a_b.yaw(), second->T_a_b.yaw());
  EXPECT_EQ(first->iterations, second->iterations);
  EXPECT_EQ(first->rms_m, second->rms_m);
  EXPECT_EQ(first->overlap_fraction, second->overlap_fraction);
}

TEST(LoopClosureRefineWithGicp, RejectsGrosslyWrongGuesses) {
  const LoopClosureConfig config;
  for (const auto& [a, b] : std::vector<std::pair<uint32_t, uint32_t>>{{2, 3}, {5, 7}}) {
    const Pose4Dof truth = TrueRelative(a, b);
    const std::vector<std::pair<const char*, Pose4Dof>> guesses = {
        {"3 m along x", truth * Pose4Dof(Vector3(3.0, 0.0, 0.0), 0.0)},
        {"3 m along y", truth * Pose4Dof(Vector3(0.0, 3.0, 0.0), 0.0)},
        {"30 deg", truth * Pose4Dof(Vector3::Zero(), 30.0 * kDeg)},
        {"-30 deg", truth * Pose4Dof(Vector3::Zero(), -30.0 * kDeg)},
    };
    for (const auto& [name, guess] : guesses) {
      const Result<RefinedClosure> refined = RefineWithGicp(Submap(a), Submap(b), guess, config);
      ASSERT_FALSE(refined.ok()) << a << " -> " << b << " " << name << " accepted: error "
                                 << Discrepancy(refined->T_a_b, truth).position_m << " m";
      std::printf("  %u -> %u %s: %s\n", a, b, name, refined.reason().c_str());
      EXPECT_NE(refined.reason().find("rejected:"), std::string::npos) << refined.reason();
    }
  }
}

TEST(LoopClosureRefineWithGicp, RejectsSubmapsThatDoNotOverlap) {
  // The farthest pair, and pairs in neighbouring corridors (close, but walls in between).
  for (const auto& [a, b] : std::vector<std::pair<uint32_t, uint32_t>>{{3, 9}, {1, 7}, {0, 8}}) {
    ASSERT_LT(TrueOverlap(a, b), 0.02) << a << " -> " << b;
    Rng rng(11 + a, "test/loop_closure/noise");
    const Result<RefinedClosure> refined =
        RefineWithGicp(Submap(a), Submap(b), Noisy(TrueRelative(a, b), rng), LoopClosureConfig{});
    ASSERT_FALSE(refined.ok()) << a << " -> " << b << " accepted";
    std::printf("  %u -> %u (%.1f m apart): %s\n", a, b, TrueRelative(a, b).position().norm(),
                refined.reason().c_str());
    EXPECT_NE(refined.reason().find("overlap"), std::string::npos) << refined.reason();
  }
}

TEST(LoopClosureRefineWithGicp, RejectsTooFewPoints) {
  ProcessedSubmap sparse = Submap(3);
  sparse.surface_M.resize(50);
  sparse.surface_normals_M.resize(50);
  const Result<RefinedClosure> refined =
      RefineWithGicp(Submap(2), sparse, TrueRelative(2, 3), LoopClosureConfig{});
  ASSERT_FALSE(refined.ok());
  EXPECT_NE(refined.reason().find("submap b has"), std::string::npos) << refined.reason();
  EXPECT_NE(refined.reason().find("fewer than min_points 200"), std::string::npos)
      << refined.reason();
}

TEST(LoopClosureCheckConsistency, AcceptsConsistentAndRejectsOutliers) {
  const LoopClosureConfig config;
  const uint32_t a = 3, b = 5;
  const double path_m = PathLength(a, b);
  ASSERT_GT(path_m, 10.0);
  // Moderate drift between the submaps' estimates, as the graph would hold them.
  const std::vector<Pose4Dof> estimate =
      test::DriftedPoses(test::TruePoses(test::MazeSubmaps()), 0.03, 0.01, 0.003, 5);
  Rng rng(3, "test/loop_closure/noise");
  const Result<RefinedClosure> refined =
      RefineWithGicp(Submap(a), Submap(b), Noisy(TrueRelative(a, b), rng), config);
  ASSERT_TRUE(refined.ok()) << refined.reason();
  RelativePoseEdge edge{.id_a = a, .id_b = b, .T_a_b = refined->T_a_b, .information = kInformation};
  const Status consistent = CheckConsistency(edge, estimate[a], estimate[b], path_m, config);
  EXPECT_TRUE(consistent.ok()) << consistent.reason();

  RelativePoseEdge outlier = edge;
  outlier.T_a_b = edge.T_a_b * Pose4Dof(Vector3(5.0, 0.0, 0.0), 0.0);
  Status status = CheckConsistency(outlier, estimate[a], estimate[b], path_m, config);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.reason().find("loop closure 3 -> 5 disagrees"), std::string::npos)
      << status.reason();
  EXPECT_NE(status.reason().find("position 5"), std::string::npos) << status.reason();

  RelativePoseEdge turned = edge;
  turned.T_a_b = edge.T_a_b * Pose4Dof(Vector3::Zero(), 20.0 * kDeg);
  status = CheckConsistency(turned, estimate[a], estimate[b], path_m, config);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.reason().find("deg > gate 5 deg"), std::string::npos) << status.reason();
  EXPECT_EQ(status.reason().find("position"), std::string::npos) << status.reason();

  // The bound grows with the path: 3 m is an outlier after 20 m, plausible drift after 100 m.
  RelativePoseEdge shifted = edge;
  shifted.T_a_b =
      Pose4Dof(TrueRelative(a, b).position() + Vector3(0.0, 3.0, 0.0), TrueRelative(a, b).yaw());
  const Pose4Dof& Ta = test::TruePoses(test::MazeSubmaps())[a];
  const Pose4Dof& Tb = test::TruePoses(test::MazeSubmaps())[b];
  EXPECT_FALSE(CheckConsistency(shifted, Ta, Tb, 20.0, config).ok());
  EXPECT_TRUE(CheckConsistency(shifted, Ta, Tb, 100.0, config).ok());

  status = CheckConsistency(edge, Ta, Tb, -1.0, config);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.reason().find("path length -1"), std::string::npos) << status.reason();
}

}  // namespace
}  // namespace glocal::submaps
