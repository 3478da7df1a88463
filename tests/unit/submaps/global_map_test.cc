// The global map as one piece: submaps in, loop closures verified and added, poses optimized
// and written back robocentrically, restored after a restart exactly as they were.

#include "glocal/submaps/global_map.h"

#include <gtest/gtest.h>

#include "glocal/sensing/lidar.h"
#include "glocal/submaps/persistence.h"
#include "test_support.h"

namespace glocal::submaps {
namespace {

// The maze submaps with drift-like errors on their odometry poses: each submap's frame and its
// scan poses move together (the window is locally consistent; only its placement drifts).
std::vector<voxel::Submap> Drifted(const std::vector<ProcessedSubmap>& maze, uint64_t seed) {
  const std::vector<Pose4Dof> truth = test::TruePoses(maze);
  const std::vector<Pose4Dof> drifted = test::DriftedPoses(truth, 0.05, 0.02, 0.01, seed);
  std::vector<voxel::Submap> out;
  for (size_t i = 0; i < maze.size(); ++i) {
    voxel::Submap s = maze[i].submap;
    const Transform correction = drifted[i].ToTransform() * truth[i].ToTransform().inverse();
    s.T_O_M = drifted[i];
    for (Transform& T : s.T_O_S) T = correction * T;
    out.push_back(std::move(s));
  }
  return out;
}

// A place-recognition closure between the scans at two stamps, from the truth (the drift-free
// flight's sensor poses), body frame.
LoopClosureInput TrueClosure(const std::vector<ProcessedSubmap>& maze, size_t a, size_t b) {
  const Transform T_B_S = sensing::Lidar(sensing::LidarConfig{}).T_B_S();
  const voxel::Submap& sa = maze[a].submap;
  const voxel::Submap& sb = maze[b].submap;
  const size_t ka = sa.T_O_S.size() / 2, kb = sb.T_O_S.size() / 2;
  const Transform T_W_Ba = sa.T_O_S[ka] * T_B_S.inverse();
  const Transform T_W_Bb = sb.T_O_S[kb] * T_B_S.inverse();
  LoopClosureInput c;
  c.stamp_a = sa.scan_stamps[ka];
  c.stamp_b = sb.scan_stamps[kb];
  c.T_Ba_Bb = Pose4Dof::FromTransform(T_W_Ba.inverse() * T_W_Bb);
  c.information = Eigen::Vector4d(100, 100, 200, 200).asDiagonal();
  c.T_B_S = T_B_S;
  c.received = sb.end;
  return c;
}

std::vector<Pose4Dof> Poses(const GlobalMap& map) {
  std::vector<Pose4Dof> out;
  for (const auto& [id, p] : map.poses()) out.push_back(p);
  return out;
}

TEST(GlobalMap, NewestSubmapKeepsItsOdometryPoseAndVersionsIncrease) {
  const auto& maze = test::MazeSubmaps();
  GlobalMap map(GlobalMapConfig{});
  uint64_t version = map.pose_version();
  for (voxel::Submap& s : Drifted(maze, 3)) {
    const Pose4Dof odometry = s.T_O_M;
    ASSERT_TRUE(map.AddSubmap(std::move(s)).ok());
    EXPECT_GT(map.pose_version(), version);
    version = map.pose_version();
    map.Optimize();
    EXPECT_TRUE(map.poses().rbegin()->second.IsApprox(odometry, 0.0));
  }
  EXPECT_EQ(map.poses().size(), maze.size());
  EXPECT_EQ(map.spatial_index().num_submaps(), maze.size());
  EXPECT_GT(map.pose_graph().num_registration_pairs(), maze.size() - 1);
}

TEST(GlobalMap, OptimizedPosesAreCloserToTheTruthThanOdometry) {
  const auto& maze = test::MazeSubmaps();
  const std::vector<Pose4Dof> truth = test::TruePoses(maze);
  GlobalMap map(GlobalMapConfig{});
  std::vector<Pose4Dof> odometry;
  for (voxel::Submap& s : Drifted(maze, 5)) {
    odometry.push_back(s.T_O_M);
    ASSERT_TRUE(map.AddSubmap(std::move(s)).ok());
    map.Optimize();
  }
  const test::PoseErrors before = test::Compare(odometry, truth);
  const test::PoseErrors after = test::Compare(Poses(map), truth);
  std::cout << "rms position error: odometry " << before.rms_position_m << " m, optimized "
            << after.rms_position_m << " m\n";
  EXPECT_LT(after.rms_position_m, before.rms_position_m);
}

TEST(GlobalMap, AClosureWaitsForItsSubmapThenIsVerifiedAndAccepted) {
  const auto& maze = test::MazeSubmaps();
  std::vector<voxel::Submap> drifted = Drifted(maze, 7);
  const size_t n = drifted.size();
  GlobalMap map(GlobalMapConfig{});
  for (size_t i = 0; i + 1 < n; ++i) ASSERT_TRUE(map.AddSubmap(std::move(drifted[i])).ok());
  // Between the last two submaps: the last one has not arrived yet.
  LoopClosureInput closure = TrueClosure(maze, n - 2, n - 1);
  EXPECT_FALSE(map.AddLoopClosure(closure).has_value());
  EXPECT_EQ(map.waiting_closures(), 1u);
  ASSERT_TRUE(map.AddSubmap(std::move(drifted[n - 1])).ok());
  std::vector<LoopClosureReport> decided = map.TakeDecidedClosures(maze.back().submap.end);
  ASSERT_EQ(decided.size(), 1u);
  EXPECT_TRUE(decided[0].accepted()) << decided[0].error;
  EXPECT_EQ(map.pose_graph().num_loop_closures(), 1u);
  EXPECT_EQ(map.stats().loop_closures_accepted, 1u);
}

TEST(GlobalMap, AGrosslyWrongClosureIsRejected) {
  const auto& maze = test::MazeSubmaps();
  GlobalMap map(GlobalMapConfig{});
  for (voxel::Submap& s : Drifted(maze, 9)) ASSERT_TRUE(map.AddSubmap(std::move(s)).ok());
  map.Optimize();
  const std::vector<Pose4Dof> before = Poses(map);
  LoopClosureInput closure = TrueClosure(maze, 1, maze.size() - 1);
  closure.T_Ba_Bb = closure.T_Ba_Bb * Pose4Dof(Vector3(4.0, -3.0, 0.0), 0.6);
  std::optional<LoopClosureReport> r = map.AddLoopClosure(closure);
  ASSERT_TRUE(r.has_value());
  EXPECT_FALSE(r->accepted());
  std::cout << "rejected: " << r->error << "\n";
  EXPECT_EQ(map.pose_graph().num_loop_closures(), 0u);
  map.Optimize();
  const test::PoseErrors change = test::Compare(Poses(map), before);
  EXPECT_LT(change.max_position_m, 0.05);
}

TEST(GlobalMap, AClosureNoSubmapEverCoversExpires) {
  const auto& maze = test::MazeSubmaps();
  GlobalMap map(GlobalMapConfig{});
  ASSERT_TRUE(map.AddSubmap(voxel::Submap(maze[0].submap)).ok());
  LoopClosureInput closure = TrueClosure(maze, 0, 5);
  EXPECT_FALSE(map.AddLoopClosure(closure).has_value());
  EXPECT_TRUE(map.TakeDecidedClosures(closure.received + SimTime::FromSeconds(1)).empty());
  std::vector<LoopClosureReport> decided =
      map.TakeDecidedClosures(closure.received + SimTime::FromSeconds(31));
  ASSERT_EQ(decided.size(), 1u);
  EXPECT_FALSE(decided[0].accepted());
  EXPECT_EQ(map.stats().loop_closures_expired, 1u);
}

TEST(GlobalMap, RestoredMapContinuesExactlyAsTheOriginal) {
  const auto& maze = test::MazeSubmaps();
  std::vector<voxel::Submap> drifted = Drifted(maze, 11);
  const size_t n = drifted.size();
  GlobalMap original(GlobalMapConfig{});
  std::vector<voxel::Submap> persisted;
  for (size_t i = 0; i + 2 < n; ++i) {
    persisted.push_back(drifted[i]);
    ASSERT_TRUE(original.AddSubmap(voxel::Submap(drifted[i])).ok());
    original.Optimize();
  }
  std::optional<LoopClosureReport> r = original.AddLoopClosure(TrueClosure(maze, 3, 5));
  ASSERT_TRUE(r.has_value() && r->accepted()) << (r ? r->error : "waiting");
  original.Optimize();
  const PoseGraphState state = original.State();
  // One more submap arrives and is persisted, then the process stops before the pose graph is
  // written again: the restart finds the submap and does what the original did with it.
  persisted.push_back(drifted[n - 2]);
  ASSERT_TRUE(original.AddSubmap(voxel::Submap(drifted[n - 2])).ok());
  original.Optimize();

  Result<std::unique_ptr<GlobalMap>> restored =
      GlobalMap::Restore(GlobalMapConfig{}, persisted, state);
  ASSERT_TRUE(restored.ok()) << restored.reason();
  GlobalMap& copy = **restored;
  // The submap newer than the persisted graph is back, waiting for the solve it was in.
  ASSERT_TRUE(copy.needs_optimization());
  copy.Optimize();
  EXPECT_EQ(copy.pose_version(), original.pose_version());
  ASSERT_EQ(copy.poses().size(), original.poses().size());
  for (const auto& [id, pose] : original.poses()) {
    EXPECT_TRUE(copy.poses().at(id).IsApprox(pose, 0.0)) << "submap " << id;
  }
  // Both continue with the same input and stay identical.
  ASSERT_TRUE(original.AddSubmap(voxel::Submap(drifted[n - 1])).ok());
  ASSERT_TRUE(copy.AddSubmap(voxel::Submap(drifted[n - 1])).ok());
  const OptimizeResult ro = original.Optimize();
  const OptimizeResult rc = copy.Optimize();
  EXPECT_EQ(ro.edges, rc.edges);
  EXPECT_EQ(ro.pre_optimization.has_value(), rc.pre_optimization.has_value());
  EXPECT_EQ(ro.iterations, rc.iterations);
  EXPECT_EQ(ro.initial_cost, rc.initial_cost);
  for (const auto& [id, pose] : original.poses()) {
    EXPECT_TRUE(copy.poses().at(id).IsApprox(pose, 0.0))
        << "submap " << id << ": " << copy.poses().at(id).position().transpose() << " vs "
        << pose.position().transpose();
  }
}

// A crash between a closure's arrival and the next solve loses nothing: the accepted closure and
// the one waiting for its submap are in the persisted state, and after a round trip through the
// file format the restored map continues exactly as the original.
TEST(GlobalMap, AcceptedAndWaitingClosuresSurviveARestart) {
  const auto& maze = test::MazeSubmaps();
  std::vector<voxel::Submap> drifted = Drifted(maze, 17);
  const size_t n = drifted.size();
  GlobalMap original(GlobalMapConfig{});
  std::vector<voxel::Submap> persisted;
  for (size_t i = 0; i + 1 < n; ++i) {
    persisted.push_back(drifted[i]);
    ASSERT_TRUE(original.AddSubmap(voxel::Submap(drifted[i])).ok());
  }
  original.Optimize();
  std::optional<LoopClosureReport> r = original.AddLoopClosure(TrueClosure(maze, 3, 5));
  ASSERT_TRUE(r.has_value() && r->accepted()) << (r ? r->error : "waiting");
  EXPECT_FALSE(original.AddLoopClosure(TrueClosure(maze, n - 2, n - 1)).has_value());
  const PoseGraphState state = original.State();
  EXPECT_EQ(state.loop_closures.size(), 1u);
  EXPECT_EQ(state.loop_closures_optimized, 0u);
  EXPECT_EQ(state.nodes_optimized, n - 1);
  ASSERT_EQ(state.waiting_closures.size(), 1u);

  Result<std::vector<uint8_t>> bytes = EncodePoseGraph(state);
  ASSERT_TRUE(bytes.ok()) << bytes.reason();
  Result<PoseGraphState> decoded = DecodePoseGraph(*bytes, "memory");
  ASSERT_TRUE(decoded.ok()) << decoded.reason();
  Result<std::unique_ptr<GlobalMap>> restored =
      GlobalMap::Restore(GlobalMapConfig{}, persisted, *decoded);
  ASSERT_TRUE(restored.ok()) << restored.reason();
  GlobalMap& copy = **restored;
  EXPECT_TRUE(copy.needs_optimization());
  EXPECT_EQ(copy.pose_graph().num_loop_closures(), 1u);
  EXPECT_EQ(copy.waiting_closures(), 1u);

  // The waiting closure's submap arrives in both.
  ASSERT_TRUE(original.AddSubmap(voxel::Submap(drifted[n - 1])).ok());
  ASSERT_TRUE(copy.AddSubmap(voxel::Submap(drifted[n - 1])).ok());
  const std::vector<LoopClosureReport> a = original.TakeDecidedClosures(maze.back().submap.end);
  const std::vector<LoopClosureReport> b = copy.TakeDecidedClosures(maze.back().submap.end);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_TRUE(a[0].accepted()) << a[0].error;
  EXPECT_EQ(a[0].accepted(), b[0].accepted());
  EXPECT_EQ(copy.pose_graph().num_loop_closures(), 2u);
  const OptimizeResult ro = original.Optimize();
  const OptimizeResult rc = copy.Optimize();
  EXPECT_EQ(ro.pre_optimization.has_value(), rc.pre_optimization.has_value());
  EXPECT_EQ(ro.final_cost, rc.final_cost);
  EXPECT_EQ(copy.pose_version(), original.pose_version());
  for (const auto& [id, pose] : original.poses()) {
    EXPECT_TRUE(copy.poses().at(id).IsApprox(pose, 0.0)) << "submap " << id;
  }
}

// A solve in the background while submaps keep arriving gives exactly what stopping intake for
// the solve would: the submaps added meanwhile are chained on the solved estimates.
TEST(GlobalMap, SubmapsAddedDuringABackgroundSolveEqualAddingThemAfterIt) {
  const auto& maze = test::MazeSubmaps();
  const std::vector<voxel::Submap> drifted = Drifted(maze, 13);
  const size_t n = drifted.size();
  ASSERT_GE(n, 6u);
  GlobalMap background(GlobalMapConfig{});
  GlobalMap blocking(GlobalMapConfig{});
  for (size_t i = 0; i + 3 < n; ++i) {
    ASSERT_TRUE(background.AddSubmap(voxel::Submap(drifted[i])).ok());
    ASSERT_TRUE(blocking.AddSubmap(voxel::Submap(drifted[i])).ok());
  }
  EXPECT_TRUE(background.needs_optimization());
  background.StartOptimization();
  EXPECT_TRUE(background.solving());
  EXPECT_FALSE(background.needs_optimization());
  const OptimizeResult expected = blocking.Optimize();
  for (size_t i = n - 3; i < n; ++i) {
    ASSERT_TRUE(background.AddSubmap(voxel::Submap(drifted[i])).ok());
    ASSERT_TRUE(blocking.AddSubmap(voxel::Submap(drifted[i])).ok());
  }
  EXPECT_TRUE(background.needs_optimization());
  const OptimizeResult result = background.FinishOptimization();
  EXPECT_FALSE(background.solving());
  EXPECT_EQ(result.edges, expected.edges);
  EXPECT_EQ(result.final_cost, expected.final_cost);
  EXPECT_EQ(background.pose_version(), blocking.pose_version());
  ASSERT_EQ(background.poses().size(), n);
  for (const auto& [id, pose] : blocking.poses()) {
    EXPECT_TRUE(background.poses().at(id).IsApprox(pose, 0.0)) << "submap " << id;
  }
  // What is persisted is the graph with the three newer submaps chained on the solve's estimates
  // and marked as not optimized yet; a restore continues exactly like the original.
  EXPECT_EQ(background.State().nodes.size(), n);
  EXPECT_EQ(background.State().nodes_optimized, n - 3);
  std::vector<voxel::Submap> persisted(drifted.begin(), drifted.end());
  Result<std::unique_ptr<GlobalMap>> restored =
      GlobalMap::Restore(GlobalMapConfig{}, persisted, background.State());
  ASSERT_TRUE(restored.ok()) << restored.reason();
  EXPECT_TRUE((*restored)->needs_optimization());
  EXPECT_EQ((*restored)->pose_version(), background.pose_version());
  for (const auto& [id, pose] : background.poses()) {
    EXPECT_TRUE((*restored)->poses().at(id).IsApprox(pose, 0.0)) << "submap " << id;
  }
  background.Optimize();
  (*restored)->Optimize();
  for (const auto& [id, pose] : background.poses()) {
    EXPECT_TRUE((*restored)->poses().at(id).IsApprox(pose, 0.0)) << "submap " << id;
  }
}

}  // namespace
}  // namespace glocal::submaps
