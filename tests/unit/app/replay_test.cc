#include "replay.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include <yaml-cpp/yaml.h>

#include "../frontiers/synthetic_maps.h"
#include "glocal/common/yaml_config.h"
#include "glocal/frontiers/frontier_service.h"
#include "glocal/submaps/persistence.h"

namespace glocal::launcher {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;
using Eigen::Vector3i;

// A run folder as a mission leaves it, made by hand: config.yaml, submaps/, trajectory.csv.
// Its one submap is a corridor 8 m long (x), 3.2 m wide and high, closed at x = 0 and open at
// x = 8.2 m, where observed space ends: the one frontier, the unknown voxels at x = 41 that touch
// a free one (26-neighbours): the 16 x 16 of the opening and the ring of 68 around it.
class ReplayRun : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("glocal_replay_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  void WriteConfig() {
    YAML::Node root;
    root["components"]["frontiers"] = ConfigToYaml(frontiers::FrontiersConfig{});
    std::ofstream(dir_ / "config.yaml") << root;
  }
  void WriteSubmap(const Pose4Dof& T_O_M, uint32_t id = 3, double t_s = 0.0) {
    const Vector3i lo(0, 0, 0), hi(40, 15, 15);
    const SimTime t = SimTime::FromSeconds(t_s);
    const voxel::Submap submap{
        .id = id,
        .start = t,
        .end = t,
        .T_O_M = T_O_M,
        .scan_stamps = {t},
        .T_O_S = {T_O_M.ToTransform()},
        .tsdf = frontiers::test::MakeTsdf(lo, hi, frontiers::test::InBox(lo, hi), false,
                                          [](const voxel::VoxelIndex& v) { return v.x() <= 40; })};
    auto store = submaps::SubmapStore::Open(dir_ / "submaps");
    ASSERT_TRUE(store.ok()) << store.reason();
    ASSERT_TRUE(store->WriteSubmap(submap).ok());
  }
  void WriteTrajectory(const Vector3d& last_O) {
    std::ofstream out(dir_ / "trajectory.csv");
    out.precision(17);
    out << "t_s,x_true,y_true,z_true,yaw_true,x_est,y_est,z_est,yaw_est\n";
    out << "0,0,0,0,0,0,0,0,0\n";
    out << "1,9,9,9,0," << last_O.x() << "," << last_O.y() << "," << last_O.z() << ",0\n";
  }

  fs::path dir_;
};

TEST_F(ReplayRun, ListsTheFrontierAndAnswersFromTheLastEstimate) {
  // Whole voxels and a quarter turn: O's grid and M's coincide, so the frontier keeps its voxels.
  const Pose4Dof T_O_M(Vector3d(1.0, -2.0, 0.4), std::numbers::pi / 2);
  WriteConfig();
  WriteSubmap(T_O_M);
  // 1.5 m into the corridor along its centre line, in O.
  const Vector3d start_O = T_O_M * Vector3d(1.5, 1.6, 1.6);
  WriteTrajectory(start_O);

  const Result<nlohmann::json> report = ReplayFrontiers({.run_dir = dir_});
  ASSERT_TRUE(report.ok()) << report.reason();
  const nlohmann::json& r = *report;
  EXPECT_EQ(r["submaps"], 1);
  EXPECT_TRUE(r["pose_graph"].is_null());  // none written: the submap stays where it was made
  const nlohmann::json& clusters = r["frontier_set"]["clusters"];
  ASSERT_EQ(clusters.size(), 1u) << r.dump(2);
  EXPECT_EQ(clusters[0]["voxels"], 18 * 18);
  EXPECT_EQ(clusters[0]["owners"], nlohmann::json::array({3}));
  // The open end's voxels, x = 41 in M (centre 8.3 m), placed at the submap's pose.
  const Vector3d centroid(clusters[0]["centroid_O"][0], clusters[0]["centroid_O"][1],
                          clusters[0]["centroid_O"][2]);
  EXPECT_LT((centroid - T_O_M * Vector3d(8.3, 1.6, 1.6)).norm(), 1e-9);
  EXPECT_GT(clusters[0]["reach"]["vertices_seeing_it"], 0);
  EXPECT_LE(clusters[0]["reach"]["nearest_vertex_m"], 3.0);

  const nlohmann::json& answer = r["closest_frontier_request"];
  EXPECT_EQ(answer["status"], "found") << answer.dump(2);
  EXPECT_EQ(answer["frontier_id"], 0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(answer["from_O"][k].get<double>(), start_O[k], 1e-9);
  const nlohmann::json& end = answer["waypoints_O"].back();
  const Vector3d goal_M = T_O_M.Inverse() * Vector3d(end[0], end[1], end[2]);
  // A point of the frontier: candidates are voxel centres of O's grid, within a voxel of M's.
  EXPECT_NEAR(goal_M.x(), 8.3, 0.2);
  EXPECT_GT(answer["length_m"].get<double>(), 8.3 - 1.5 - 3.0 - 1e-9);
}

// Submap 3 was made at t = 0 without drift, submap 4 at t = 10 s with the odometry 1 m ahead in
// x. Consistent with submap 4 (the newest, which the graph keeps at its odometry pose), submap 3
// belongs 1 m further along x than its odometry pose; the graph put it 0.7 m along.
TEST_F(ReplayRun, SubmapPoseErrorsAreMeasuredAgainstTheTruth) {
  WriteConfig();
  WriteSubmap(Pose4Dof(), 3, 0.0);
  WriteSubmap(Pose4Dof(Vector3d(11.0, 0.0, 0.0), 0.0), 4, 10.0);
  submaps::PoseGraphState graph;
  graph.version = 5;
  graph.nodes = {
      {.id = 3, .T_O_M_odometry = Pose4Dof(), .T_I_M = Pose4Dof({0.7, 0, 0}, 0.0)},
      {.id = 4, .T_O_M_odometry = Pose4Dof({11, 0, 0}, 0.0), .T_I_M = Pose4Dof({11, 0, 0}, 0.0)}};
  graph.nodes_optimized = 2;
  {
    auto store = submaps::SubmapStore::Open(dir_ / "submaps");
    ASSERT_TRUE(store.ok()) << store.reason();
    ASSERT_TRUE(store->WritePoseGraph(graph).ok());
  }
  {
    std::ofstream out(dir_ / "trajectory.csv");
    out << "t_s,x_true,y_true,z_true,yaw_true,x_est,y_est,z_est,yaw_est\n";
    out << "0,0,0,0,0,0,0,0,0\n";
    out << "10,10,0,0,0,11,0,0,0\n";
  }
  const Result<nlohmann::json> report = ReplayFrontiers({.run_dir = dir_});
  ASSERT_TRUE(report.ok()) << report.reason();
  EXPECT_EQ((*report)["pose_graph"]["version"], 5);
  EXPECT_NEAR((*report)["pose_graph"]["max_correction_m"].get<double>(), 0.7, 1e-12);
  const nlohmann::json& errors = (*report)["submap_pose_errors"];
  EXPECT_EQ(errors["relative_to_submap"], 4);
  ASSERT_EQ(errors["submaps"].size(), 2u);
  EXPECT_NEAR(errors["submaps"][0]["odometry_m"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(errors["submaps"][0]["current_m"].get<double>(), 0.3, 1e-12);
  EXPECT_NEAR(errors["submaps"][1]["current_m"].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(errors["current_m"]["max"].get<double>(), 0.3, 1e-12);
  EXPECT_NEAR(errors["odometry_yaw_deg"]["max"].get<double>(), 0.0, 1e-12);
}

TEST_F(ReplayRun, AStartGivenOutsideTheMapHasNoStartVertex) {
  WriteConfig();
  WriteSubmap(Pose4Dof());
  const Result<nlohmann::json> report =
      ReplayFrontiers({.run_dir = dir_, .from_O = Vector3d(50.0, 50.0, 0.0)});
  ASSERT_TRUE(report.ok()) << report.reason();
  EXPECT_EQ((*report)["closest_frontier_request"]["status"], "no_start");
  EXPECT_EQ((*report)["frontier_set"]["clusters"].size(), 1u);
}

TEST_F(ReplayRun, MissingFilesAreNamed) {
  Result<nlohmann::json> report = ReplayFrontiers({.run_dir = dir_});
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.reason().find("config.yaml"), std::string::npos) << report.reason();

  WriteConfig();
  report = ReplayFrontiers({.run_dir = dir_});
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.reason().find("submaps"), std::string::npos) << report.reason();

  WriteSubmap(Pose4Dof());
  report = ReplayFrontiers({.run_dir = dir_});
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.reason().find("trajectory.csv"), std::string::npos) << report.reason();
}

TEST_F(ReplayRun, ABadConfigIsNamedWithItsKey) {
  YAML::Node root;
  root["components"]["frontiers"] = ConfigToYaml(frontiers::FrontiersConfig{});
  root["components"]["frontiers"]["path"]["goal_max_checks"] = 0;
  std::ofstream(dir_ / "config.yaml") << root;
  const Result<nlohmann::json> report = ReplayFrontiers({.run_dir = dir_});
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.reason().find("components.frontiers.path.goal_max_checks"), std::string::npos)
      << report.reason();
}

}  // namespace
}  // namespace glocal::launcher
