// The 4-DoF pose graph on the submaps of a maze flight: registration and loop closures undo
// injected drift, a wrong closure is contained by the robust loss, the write-back keeps the
// newest submap at its odometry pose, and results are deterministic and restorable.

#include "glocal/submaps/pose_graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "glocal/common/random.h"
#include "test_support.h"

namespace glocal::submaps {
namespace {

constexpr double kDriftXyM = 0.05;
constexpr double kDriftZM = 0.02;
constexpr double kDriftYawRad = 0.01;

// Maze submaps whose odometry poses drift: copies of the drift-free flight's submaps with
// T_O_M replaced (their TSDFs stay exact in M, which is what drift does to a submap).
struct DriftedFlight {
  std::vector<Pose4Dof> truth;
  std::vector<Pose4Dof> odometry;
  std::map<uint32_t, ProcessedSubmap> submaps;  // stable addresses, as PoseGraph requires
};

const DriftedFlight& Flight() {
  static const DriftedFlight* flight = [] {
    auto* f = new DriftedFlight;
    const std::vector<ProcessedSubmap>& maze = test::MazeSubmaps(60.0);
    f->truth = test::TruePoses(maze);
    f->odometry = test::DriftedPoses(f->truth, kDriftXyM, kDriftZM, kDriftYawRad, 1);
    for (size_t i = 0; i < maze.size(); ++i) {
      ProcessedSubmap copy = maze[i];
      copy.submap.T_O_M = f->odometry[i];
      f->submaps.emplace(copy.id(), std::move(copy));
    }
    return f;
  }();
  return *flight;
}

// Pairs whose observed bounds, placed at the given poses, intersect (what the caller's spatial
// index would report).
std::vector<std::pair<uint32_t, uint32_t>> OverlappingPairs(
    const std::map<uint32_t, ProcessedSubmap>& submaps, const std::map<uint32_t, Pose4Dof>& poses) {
  std::map<uint32_t, Eigen::AlignedBox3d> boxes;
  for (const auto& [id, s] : submaps) {
    if (!poses.contains(id)) continue;
    Eigen::AlignedBox3d box;
    const Eigen::AlignedBox3d local = s.observed_bounds_M.cast<double>();
    for (int c = 0; c < 8; ++c) {
      box.extend(poses.at(id) * local.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
    }
    boxes.emplace(id, box);
  }
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  for (auto a = boxes.begin(); a != boxes.end(); ++a) {
    for (auto b = std::next(a); b != boxes.end(); ++b) {
      if (a->second.intersects(b->second)) pairs.emplace_back(a->first, b->first);
    }
  }
  return pairs;
}

std::vector<Pose4Dof> InIdOrder(const std::map<uint32_t, Pose4Dof>& poses) {
  std::vector<Pose4Dof> out;
  for (const auto& [id, pose] : poses) out.push_back(pose);
  return out;
}

// A graph over the drifted flight (first n submaps), with the overlapping pairs set.
PoseGraph BuildGraph(const PoseGraphConfig& config, size_t n = 1000) {
  PoseGraph graph(config);
  for (const auto& [id, s] : Flight().submaps) {
    if (id >= n) break;
    EXPECT_TRUE(graph.AddSubmap(s).ok());
  }
  EXPECT_TRUE(
      graph.SetRegistrationPairs(OverlappingPairs(Flight().submaps, graph.Estimates())).ok());
  return graph;
}

// Truth relative poses between non-consecutive overlapping submaps at least `gap` ids apart,
// with small noise (a verified closure's error).
std::vector<RelativePoseEdge> TrueLoopClosures(const PoseGraph& graph, uint32_t gap) {
  const std::vector<Pose4Dof>& truth = Flight().truth;
  Rng rng(5, "test/pose_graph/closures");
  std::vector<RelativePoseEdge> out;
  for (const auto& [a, b] : OverlappingPairs(Flight().submaps, graph.Estimates())) {
    if (b - a < gap) continue;
    const Pose4Dof noise(
        Eigen::Vector3d(rng.Normal(0, 0.02), rng.Normal(0, 0.02), rng.Normal(0, 0.01)),
        rng.Normal(0, 0.003));
    out.push_back({.id_a = a,
                   .id_b = b,
                   .T_a_b = truth[a].Inverse() * truth[b] * noise,
                   .information = graph.config().LoopClosureInformation()});
  }
  return out;
}

void ExpectBitIdentical(const std::map<uint32_t, Pose4Dof>& a,
                        const std::map<uint32_t, Pose4Dof>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [id, pose] : a) {
    const Pose4Dof& other = b.at(id);
    EXPECT_EQ(pose.position().x(), other.position().x()) << "submap " << id;
    EXPECT_EQ(pose.position().y(), other.position().y()) << "submap " << id;
    EXPECT_EQ(pose.position().z(), other.position().z()) << "submap " << id;
    EXPECT_EQ(pose.yaw(), other.yaw()) << "submap " << id;
  }
}

void ExpectSameResult(const OptimizeResult& a, const OptimizeResult& b) {
  EXPECT_EQ(a.termination, b.termination);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.initial_cost, b.initial_cost);
  EXPECT_EQ(a.final_cost, b.final_cost);
  EXPECT_EQ(a.edges, b.edges);
  EXPECT_EQ(a.pre_optimization.has_value(), b.pre_optimization.has_value());
  EXPECT_EQ(a.version, b.version);
}

void Print(const char* label, const test::PoseErrors& e) {
  std::cout << "  " << label << ": rms position " << e.rms_position_m << " m, max "
            << e.max_position_m << " m, rms yaw " << e.rms_yaw_rad << " rad\n";
}

TEST(PoseGraph, OdometryOnlyGraphStaysAtOdometry) {
  PoseGraphConfig config;
  config.registration.enabled = false;
  PoseGraph graph = BuildGraph(config);
  ASSERT_EQ(graph.num_nodes(), Flight().submaps.size());
  const OptimizeResult result = graph.Optimize();
  EXPECT_EQ(result.termination, Termination::kConverged) << result.message;
  EXPECT_LT(result.final_cost, 1e-20);
  EXPECT_EQ(result.edges.odometry, static_cast<int32_t>(graph.num_nodes()) - 1);
  EXPECT_EQ(result.edges.registration_blocks, 0);
  const std::vector<Pose4Dof> estimates = InIdOrder(graph.Estimates());
  for (size_t i = 0; i < estimates.size(); ++i) {
    EXPECT_TRUE(estimates[i].IsApprox(Flight().odometry[i], 1e-9)) << "submap " << i;
  }
}

TEST(PoseGraph, NewNodeChainsOnTheCurrentEstimateAndTheFirstStaysFixed) {
  PoseGraphConfig config;
  config.registration.enabled = false;
  PoseGraph graph = BuildGraph(config, 6);
  for (const RelativePoseEdge& edge : TrueLoopClosures(graph, 3)) {
    ASSERT_TRUE(graph.AddLoopClosure(edge).ok());
  }
  ASSERT_GT(graph.num_loop_closures(), 0u);
  const uint64_t version = graph.version();
  const OptimizeResult result = graph.Optimize();
  EXPECT_NE(result.termination, Termination::kFailed);
  EXPECT_EQ(graph.version(), version + 1);
  EXPECT_EQ(result.version, graph.version());
  const std::map<uint32_t, Pose4Dof> before = graph.Estimates();
  // The closures moved the later nodes; the first is the fixed frame.
  EXPECT_FALSE(before.at(5).IsApprox(Flight().odometry[5], 1e-3));
  EXPECT_TRUE(before.at(0).IsApprox(Flight().odometry[0], 0.0));

  ASSERT_TRUE(graph.AddSubmap(Flight().submaps.at(6)).ok());
  EXPECT_EQ(graph.version(), version + 2);
  const Pose4Dof expected = before.at(5) * (Flight().odometry[5].Inverse() * Flight().odometry[6]);
  EXPECT_TRUE(graph.Estimates().at(6).IsApprox(expected, 1e-12));
}

TEST(PoseGraph, RegistrationReducesDrift) {
  PoseGraph graph = BuildGraph(PoseGraphConfig{});
  const test::PoseErrors before = test::Compare(InIdOrder(graph.Estimates()), Flight().truth);
  const OptimizeResult result = graph.Optimize();
  const test::PoseErrors after = test::Compare(InIdOrder(graph.Estimates()), Flight().truth);
  std::cout << "  " << graph.num_registration_pairs() << " pairs, "
            << result.edges.registration_blocks << " registration blocks, "
            << result.edges.registration_points << " points, " << result.iterations
            << " iterations (" << ToString(result.termination) << "), cost " << result.initial_cost
            << " -> " << result.final_cost << "\n";
  Print("odometry", before);
  Print("odometry + registration", after);
  EXPECT_NE(result.termination, Termination::kFailed) << result.message;
  EXPECT_NE(result.termination, Termination::kTimeCap) << result.message;
  EXPECT_FALSE(result.pre_optimization.has_value());
  EXPECT_GE(result.edges.registration_blocks, 2 * static_cast<int32_t>(graph.num_nodes() - 1));
  EXPECT_LT(result.final_cost, result.initial_cost);
  // Measured: 0.66 m -> 0.033 m rms position, 0.055 -> 0.0025 rad rms yaw.
  EXPECT_LT(after.rms_position_m, 0.25 * before.rms_position_m);
  EXPECT_LT(after.rms_yaw_rad, 0.25 * before.rms_yaw_rad);
}

TEST(PoseGraph, TrueLoopClosuresReduceDriftFurther) {
  PoseGraph with_registration = BuildGraph(PoseGraphConfig{});
  ASSERT_NE(with_registration.Optimize().termination, Termination::kFailed);
  const test::PoseErrors registration_only =
      test::Compare(InIdOrder(with_registration.Estimates()), Flight().truth);

  PoseGraph graph = BuildGraph(PoseGraphConfig{});
  const std::vector<RelativePoseEdge> closures = TrueLoopClosures(graph, 3);
  ASSERT_GE(closures.size(), 3u);
  for (const RelativePoseEdge& edge : closures) ASSERT_TRUE(graph.AddLoopClosure(edge).ok());
  const OptimizeResult result = graph.Optimize();
  const test::PoseErrors after = test::Compare(InIdOrder(graph.Estimates()), Flight().truth);
  std::cout << "  " << closures.size() << " loop closures\n";
  Print("odometry + registration", registration_only);
  Print("odometry + registration + loop closures", after);
  EXPECT_NE(result.termination, Termination::kFailed) << result.message;
  ASSERT_TRUE(result.pre_optimization.has_value());
  EXPECT_EQ(result.pre_optimization->edges.registration_blocks, 0);
  EXPECT_EQ(result.pre_optimization->edges.loop_closures, static_cast<int32_t>(closures.size()));
  EXPECT_EQ(result.edges.loop_closures, static_cast<int32_t>(closures.size()));
  // Measured: 0.033 m -> 0.017 m rms position.
  EXPECT_LT(after.rms_position_m, 0.8 * registration_only.rms_position_m);
}

// Wrong closures far beyond the drift: the Cauchy losses (1 sigma in the registration-free
// pre-optimization, 3 sigma with registration) leave the map as it is without them. Measured
// (rms / max position error, clean map 0.033 / 0.078 m): 2->9 3 m 30 deg 0.038 / 0.093 m,
// 1->5 3 m 30 deg 0.036 / 0.087 m, 0->9 2 m -20 deg 0.049 / 0.122 m; with the losses
// effectively off (scales 1e6) the first gives 1.0 / 2.6 m.
TEST(PoseGraph, GrosslyWrongLoopClosureDoesNotCorruptTheMap) {
  PoseGraph reference = BuildGraph(PoseGraphConfig{});
  ASSERT_NE(reference.Optimize().termination, Termination::kFailed);
  const test::PoseErrors clean = test::Compare(InIdOrder(reference.Estimates()), Flight().truth);
  Print("no closure", clean);

  struct Wrong {
    uint32_t a, b;
    double dx_m, dyaw_deg;
  };
  auto optimize_with = [](const Wrong& w, const PoseGraphConfig& config) {
    PoseGraph graph = BuildGraph(config);
    const Pose4Dof wrong =
        Flight().truth[w.a].Inverse() * Flight().truth[w.b] *
        Pose4Dof(Eigen::Vector3d(w.dx_m, 0.0, 0.0), w.dyaw_deg * std::numbers::pi / 180.0);
    EXPECT_TRUE(graph
                    .AddLoopClosure({.id_a = w.a,
                                     .id_b = w.b,
                                     .T_a_b = wrong,
                                     .information = config.LoopClosureInformation()})
                    .ok());
    const OptimizeResult result = graph.Optimize();
    EXPECT_NE(result.termination, Termination::kFailed) << result.message;
    EXPECT_TRUE(result.pre_optimization.has_value());
    return test::Compare(InIdOrder(graph.Estimates()), Flight().truth);
  };
  for (const Wrong& w : {Wrong{2, 9, 3.0, 30.0}, Wrong{1, 5, 3.0, 30.0}, Wrong{0, 9, 2.0, -20.0}}) {
    SCOPED_TRACE("closure " + std::to_string(w.a) + " -> " + std::to_string(w.b));
    const test::PoseErrors e = optimize_with(w, PoseGraphConfig{});
    Print("wrong closure, robust losses", e);
    EXPECT_LT(e.rms_position_m, clean.rms_position_m + 0.05);
    EXPECT_LT(e.max_position_m, clean.max_position_m + 0.1);
    EXPECT_LT(e.rms_yaw_rad, clean.rms_yaw_rad + 0.005);
  }
  // Without robust losses the same closure bends the map (the original's weak point).
  PoseGraphConfig no_loss;
  no_loss.loop_closure_loss_scale_sigmas = 1e6;
  no_loss.pre_optimization_loss_scale_sigmas = 1e6;
  const test::PoseErrors bent = optimize_with(Wrong{2, 9, 3.0, 30.0}, no_loss);
  Print("wrong closure, no robust loss", bent);
  EXPECT_GT(bent.max_position_m, clean.max_position_m + 1.0);
}

TEST(PoseGraph, PosesInOdometryKeepTheNewestSubmapAtItsOdometryPose) {
  PoseGraph graph = BuildGraph(PoseGraphConfig{});
  for (const RelativePoseEdge& edge : TrueLoopClosures(graph, 3)) {
    ASSERT_TRUE(graph.AddLoopClosure(edge).ok());
  }
  ASSERT_NE(graph.Optimize().termination, Termination::kFailed);
  const std::map<uint32_t, Pose4Dof> in_odometry = graph.PosesInOdometry();
  const std::map<uint32_t, Pose4Dof> in_graph = graph.Estimates();
  const uint32_t newest = in_graph.rbegin()->first;
  const Pose4Dof& odometry = Flight().submaps.at(newest).submap.T_O_M;
  EXPECT_EQ(in_odometry.at(newest).position(), odometry.position());
  EXPECT_EQ(in_odometry.at(newest).yaw(), odometry.yaw());
  // The optimization moved the newest node in I, so this is the write-back, not a no-op.
  EXPECT_FALSE(in_graph.at(newest).IsApprox(odometry, 1e-3));
  // Relative poses between submaps are the optimized ones.
  for (const auto& [id, pose] : in_graph) {
    const Pose4Dof relative_graph = in_graph.at(newest).Inverse() * pose;
    const Pose4Dof relative_odometry = in_odometry.at(newest).Inverse() * in_odometry.at(id);
    EXPECT_TRUE(relative_graph.IsApprox(relative_odometry, 1e-9)) << "submap " << id;
  }
}

TEST(PoseGraph, SameInputGivesBitIdenticalPoses) {
  std::map<uint32_t, Pose4Dof> first;
  OptimizeResult first_result;
  for (int run = 0; run < 2; ++run) {
    PoseGraph graph = BuildGraph(PoseGraphConfig{});
    for (const RelativePoseEdge& edge : TrueLoopClosures(graph, 3)) {
      ASSERT_TRUE(graph.AddLoopClosure(edge).ok());
    }
    const OptimizeResult result = graph.Optimize();
    if (run == 0) {
      first = graph.Estimates();
      first_result = result;
    } else {
      ExpectBitIdentical(first, graph.Estimates());
      ExpectSameResult(first_result, result);
    }
  }
}

std::map<uint32_t, const ProcessedSubmap*> SubmapPointers() {
  std::map<uint32_t, const ProcessedSubmap*> out;
  for (const auto& [id, s] : Flight().submaps) out.emplace(id, &s);
  return out;
}

TEST(PoseGraph, RestoreGivesTheSameNextOptimization) {
  // Saved after an optimization without loop closures; with closures not yet optimized; after
  // optimizing them (as the node writes it).
  PoseGraph graph = BuildGraph(PoseGraphConfig{}, 7);
  ASSERT_NE(graph.Optimize().termination, Termination::kFailed);
  for (int round = 0; round < 3; ++round) {
    const char* names[] = {"no closures", "closures pending", "closures optimized"};
    SCOPED_TRACE(names[round]);
    if (round == 1) {
      for (const RelativePoseEdge& edge : TrueLoopClosures(graph, 3)) {
        ASSERT_TRUE(graph.AddLoopClosure(edge).ok());
      }
      ASSERT_GT(graph.num_loop_closures(), 0u);
    }
    const PoseGraphState state = graph.State();
    ASSERT_EQ(state.nodes.size(), graph.num_nodes());
    EXPECT_EQ(state.version, graph.version());
    EXPECT_EQ(state.loop_closures.size(), graph.num_loop_closures());
    Result<PoseGraph> restored = PoseGraph::Restore(graph.config(), state, SubmapPointers());
    ASSERT_TRUE(restored.ok()) << restored.reason();
    EXPECT_EQ(restored->version(), graph.version());
    ExpectBitIdentical(restored->Estimates(), graph.Estimates());
    ExpectBitIdentical(restored->PosesInOdometry(), graph.PosesInOdometry());

    // Both continue the same way: one more submap, the caller's pairs, optimize.
    const ProcessedSubmap& next = Flight().submaps.at(static_cast<uint32_t>(7 + round));
    ASSERT_TRUE(graph.AddSubmap(next).ok());
    ASSERT_TRUE(restored->AddSubmap(next).ok());
    const auto pairs = OverlappingPairs(Flight().submaps, graph.Estimates());
    ASSERT_TRUE(graph.SetRegistrationPairs(pairs).ok());
    ASSERT_TRUE(restored->SetRegistrationPairs(pairs).ok());
    const OptimizeResult original_result = graph.Optimize();
    const OptimizeResult restored_result = restored->Optimize();
    EXPECT_EQ(original_result.pre_optimization.has_value(), round == 1);
    ExpectSameResult(original_result, restored_result);
    ExpectBitIdentical(graph.Estimates(), restored->Estimates());
  }
}

TEST(PoseGraph, RejectsBadInput) {
  PoseGraph graph(PoseGraphConfig{});
  const std::map<uint32_t, ProcessedSubmap>& submaps = Flight().submaps;
  ASSERT_TRUE(graph.AddSubmap(submaps.at(0)).ok());
  ASSERT_TRUE(graph.AddSubmap(submaps.at(2)).ok());
  // Duplicate and non-increasing ids.
  Status status = graph.AddSubmap(submaps.at(2));
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.reason().find("submap 2"), std::string::npos) << status.reason();
  EXPECT_FALSE(graph.AddSubmap(submaps.at(1)).ok());
  ProcessedSubmap broken = submaps.at(3);
  broken.submap.T_O_M = Pose4Dof(Eigen::Vector3d(NAN, 0, 0), 0);
  EXPECT_FALSE(graph.AddSubmap(broken).ok());
  EXPECT_EQ(graph.num_nodes(), 2u);

  const Eigen::Matrix4d info = graph.config().LoopClosureInformation();
  const RelativePoseEdge good{.id_a = 0, .id_b = 2, .T_a_b = Pose4Dof(), .information = info};
  RelativePoseEdge edge = good;
  edge.id_b = 7;
  status = graph.AddLoopClosure(edge);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.reason().find("unknown submap 7"), std::string::npos) << status.reason();
  edge = good;
  edge.id_b = 0;
  EXPECT_FALSE(graph.AddLoopClosure(edge).ok());
  edge = good;
  edge.T_a_b = Pose4Dof(Eigen::Vector3d(0, INFINITY, 0), 0);
  EXPECT_FALSE(graph.AddLoopClosure(edge).ok());
  edge = good;
  edge.information(0, 1) = 5.0;  // not symmetric
  status = graph.AddLoopClosure(edge);
  EXPECT_NE(status.reason().find("not symmetric"), std::string::npos) << status.reason();
  edge = good;
  edge.information(3, 3) = -1.0;  // symmetric, not positive definite
  status = graph.AddLoopClosure(edge);
  EXPECT_NE(status.reason().find("not positive definite"), std::string::npos) << status.reason();
  edge = good;
  edge.information = Eigen::Matrix4d::Zero();
  EXPECT_FALSE(graph.AddLoopClosure(edge).ok());
  EXPECT_EQ(graph.num_loop_closures(), 0u);
  EXPECT_TRUE(graph.AddLoopClosure(good).ok());

  EXPECT_FALSE(graph.SetRegistrationPairs({{0, 1}}).ok());  // 1 is not a node
  EXPECT_FALSE(graph.SetRegistrationPairs({{2, 2}}).ok());
  EXPECT_TRUE(graph.SetRegistrationPairs({{2, 0}, {0, 2}}).ok());
  EXPECT_EQ(graph.num_registration_pairs(), 1u);

  PoseGraph single(PoseGraphConfig{});
  EXPECT_EQ(single.Optimize().termination, Termination::kNothingToOptimize);
}

TEST(PoseGraph, RestoreRejectsInconsistentState) {
  PoseGraph graph = BuildGraph(PoseGraphConfig{}, 4);
  const PoseGraphState good = graph.State();
  std::map<uint32_t, const ProcessedSubmap*> submaps = SubmapPointers();

  PoseGraphState state = good;
  std::swap(state.nodes[1], state.nodes[2]);
  EXPECT_FALSE(PoseGraph::Restore(graph.config(), state, submaps).ok());
  state = good;
  state.nodes[3].T_O_M_odometry = Pose4Dof(Eigen::Vector3d(100, 0, 0), 0);
  const Result<PoseGraph> moved = PoseGraph::Restore(graph.config(), state, submaps);
  EXPECT_NE(moved.reason().find("odometry pose"), std::string::npos) << moved.reason();
  state = good;
  state.loop_closures.push_back(
      {.id_a = 0, .id_b = 9, .T_a_b = Pose4Dof(), .information = Eigen::Matrix4d::Identity()});
  EXPECT_FALSE(PoseGraph::Restore(graph.config(), state, submaps).ok());
  state = good;
  state.loop_closures_optimized = 1;  // of no closures
  const Result<PoseGraph> counted = PoseGraph::Restore(graph.config(), state, submaps);
  EXPECT_NE(counted.reason().find("optimized loop closures"), std::string::npos)
      << counted.reason();
  submaps.erase(2);
  const Result<PoseGraph> missing = PoseGraph::Restore(graph.config(), good, submaps);
  EXPECT_NE(missing.reason().find("submap 2"), std::string::npos) << missing.reason();
}

TEST(PoseGraphConfig, ValidateNamesFieldValueAndBound) {
  EXPECT_TRUE(ValidateConfig(PoseGraphConfig{}).ok());
  PoseGraphConfig config;
  config.odometry_information = {50, 50, 100};
  config.loop_closure_information[3] = -1.0;
  config.loop_closure_loss_scale_sigmas = 0.0;
  config.registration.sampling_ratio = 1.5;
  config.registration.robust_loss = "l1";
  config.registration.min_correspondences = 0;
  config.solver.max_iterations = 0;
  config.solver.max_time_s = -1.0;
  config.solver.num_threads = 0;
  config.solver.linear_solver = "dense_qr";
  const std::string errors = ValidateConfig(config, "pose_graph").ToString();
  for (const char* expected :
       {"pose_graph.odometry_information: list of 3: must have 4 entries",
        "pose_graph.loop_closure_information[3]: -1: must be finite and > 0",
        "pose_graph.loop_closure_loss_scale_sigmas: 0: must be finite and > 0",
        "pose_graph.registration.sampling_ratio: 1.5: must be in (0, 1]",
        "pose_graph.registration.robust_loss: 'l1': must be one of huber, cauchy",
        "pose_graph.registration.min_correspondences: 0: must be >= 1",
        "pose_graph.solver.max_iterations: 0: must be >= 1",
        "pose_graph.solver.max_time_s: -1: must be finite and > 0",
        "pose_graph.solver.num_threads: 0: must be >= 1",
        "pose_graph.solver.linear_solver: 'dense_qr': must be one of"}) {
    EXPECT_NE(errors.find(expected), std::string::npos) << expected << "\nin:\n" << errors;
  }
}

TEST(PoseGraph, ReportsTheIterationLimit) {
  PoseGraphConfig config;
  config.solver.max_iterations = 2;
  PoseGraph graph = BuildGraph(config, 6);
  const std::map<uint32_t, Pose4Dof> before = graph.Estimates();
  const uint64_t version = graph.version();
  const OptimizeResult result = graph.Optimize();
  EXPECT_EQ(result.termination, Termination::kMaxIterations) << result.message;
  EXPECT_EQ(result.iterations, 2);
  EXPECT_LT(result.final_cost, result.initial_cost);
  // The improved estimates are kept and versioned.
  EXPECT_EQ(graph.version(), version + 1);
  EXPECT_FALSE(graph.Estimates().at(5).IsApprox(before.at(5), 1e-6));
}

TEST(PoseGraph, SparseSchurGivesTheSameMap) {
  PoseGraph cholesky = BuildGraph(PoseGraphConfig{}, 6);
  PoseGraphConfig schur_config;
  schur_config.solver.linear_solver = "sparse_schur";
  PoseGraph schur = BuildGraph(schur_config, 6);
  ASSERT_NE(cholesky.Optimize().termination, Termination::kFailed);
  const OptimizeResult result = schur.Optimize();
  ASSERT_NE(result.termination, Termination::kFailed) << result.message;
  // The registration cost is piecewise smooth (correspondences come and go), so the two
  // solvers' iterates end at slightly different points within the tolerances (measured: up to
  // 6 mm), far below the registration error itself (3 cm rms).
  for (const auto& [id, pose] : cholesky.Estimates()) {
    EXPECT_TRUE(pose.IsApprox(schur.Estimates().at(id), 0.01)) << "submap " << id;
  }
}

// registration.window_submaps: only pairs with one of the newest submaps are registered; older
// pairs keep their relative pose (frozen edges) while every submap still moves.
TEST(PoseGraph, OlderPairsAreFrozenAtTheirRelativePose) {
  PoseGraphConfig config;
  config.registration.window_submaps = 4;
  PoseGraph graph = BuildGraph(config);
  ASSERT_GE(graph.num_nodes(), 8u);
  const std::map<uint32_t, Pose4Dof> before = graph.Estimates();
  const uint32_t registered_from = std::prev(before.end(), 4)->first;
  int32_t registered = 0, frozen = 0;
  for (const auto& [a, b] : OverlappingPairs(Flight().submaps, before)) {
    (std::max(a, b) >= registered_from ? registered : frozen) += 1;
  }
  ASSERT_GT(frozen, 0);
  const OptimizeResult result = graph.Optimize();
  ASSERT_NE(result.termination, Termination::kFailed) << result.message;
  EXPECT_EQ(result.edges.registration_pairs, registered);
  EXPECT_EQ(result.edges.frozen_pairs, frozen);
  EXPECT_EQ(result.edges.odometry, static_cast<int32_t>(graph.num_nodes()) - 1);
  // The frozen pairs of the drifted odometry stay close to it: the old part moves as a whole.
  const std::map<uint32_t, Pose4Dof> after = graph.Estimates();
  const uint32_t first = before.begin()->first;
  for (const auto& [id, pose] : before) {
    if (id >= registered_from - 1) break;
    const Pose4Dof rel_before = before.at(first).Inverse() * pose;
    const Pose4Dof rel_after = after.at(first).Inverse() * after.at(id);
    EXPECT_TRUE(rel_after.IsApprox(rel_before, 0.1)) << "submap " << id;
  }
}

// As the global map runs it: a solve after every new submap. With a window of 4 the drift is
// corrected about as well as registering every pair (the older pairs were registered while they
// were new). Measured: odometry 0.66 m rms, every pair 0.032 m, window of 4 0.045 m.
TEST(PoseGraph, IncrementalWindowedSolvesReduceDriftLikeFullSolves) {
  std::map<std::string, test::PoseErrors> errors;
  for (const int32_t window : {0, 4}) {
    PoseGraphConfig config;
    config.registration.window_submaps = window;
    PoseGraph graph(config);
    for (const auto& [id, s] : Flight().submaps) {
      ASSERT_TRUE(graph.AddSubmap(s).ok());
      ASSERT_TRUE(
          graph.SetRegistrationPairs(OverlappingPairs(Flight().submaps, graph.Estimates())).ok());
      const OptimizeResult result = graph.Optimize();
      ASSERT_NE(result.termination, Termination::kFailed) << result.message;
      EXPECT_NE(result.termination, Termination::kTimeCap) << result.message;
    }
    errors[window == 0 ? "every pair" : "window of 4"] =
        test::Compare(InIdOrder(graph.Estimates()), Flight().truth);
  }
  std::vector<Pose4Dof> odometry;
  for (const auto& [id, s] : Flight().submaps) odometry.push_back(s.submap.T_O_M);
  const test::PoseErrors before = test::Compare(odometry, Flight().truth);
  Print("odometry", before);
  for (const auto& [label, e] : errors) Print(label.c_str(), e);
  EXPECT_LT(errors.at("window of 4").rms_position_m, 0.25 * before.rms_position_m);
  EXPECT_LT(errors.at("window of 4").rms_position_m, 2.0 * errors.at("every pair").rms_position_m);
}

TEST(PoseGraph, AdoptRejectsACopyThatIsNotAPrefix) {
  PoseGraph graph = BuildGraph(PoseGraphConfig{}, 5);
  PoseGraph other = BuildGraph(PoseGraphConfig{}, 6);  // one node more
  EXPECT_FALSE(graph.Adopt(other).ok());
  PoseGraph solved = graph;
  ASSERT_NE(solved.Optimize().termination, Termination::kFailed);
  const uint64_t version = graph.version();
  ASSERT_TRUE(graph.Adopt(solved).ok());
  EXPECT_EQ(graph.version(), version + 1);
  ExpectBitIdentical(graph.Estimates(), solved.Estimates());
}

}  // namespace
}  // namespace glocal::submaps
