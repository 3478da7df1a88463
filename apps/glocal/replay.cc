#include "replay.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "glocal/common/yaml_config.h"
#include "glocal/evaluation/run_record.h"
#include "glocal/frontiers/frontier_service.h"
#include "glocal/submaps/persistence.h"

namespace glocal::launcher {

namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;
using Sample = evaluation::TrajectorySample;

nlohmann::json Json(const Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// The drift at t: D = T_W_B_true * T_O_B_estimate^-1, which maps what the odometry says into
// the world (from the last sample at or before t).
Pose4Dof DriftAt(const std::vector<Sample>& samples, SimTime t) {
  auto it = std::upper_bound(samples.begin(), samples.end(), t,
                             [](SimTime when, const Sample& s) { return when < s.t; });
  if (it != samples.begin()) --it;
  return it->true_W * it->estimate_O.Inverse();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// How far each submap's pose is from where the truth puts it: the submap's pose consistent with
// the newest submap's (which the pose graph leaves at its odometry pose) is
// D(t_new)^-1 * D(t_i) * T_O_Mi_odometry, with t the middle scan's stamp (the one the window
// centred the submap on), t_new that of the graph's newest node. For the poses the graph gives now
// and, for comparison, for the odometry poses (no correction at all).
nlohmann::json PoseErrors(const std::vector<voxel::Submap>& submaps, uint32_t newest_id,
                          const std::map<uint32_t, Pose4Dof>& current,
                          const std::vector<Sample>& samples) {
  const auto middle = [](const voxel::Submap& s) {
    return s.scan_stamps.empty() ? s.start : s.scan_stamps[s.scan_stamps.size() / 2];
  };
  const auto found =
      std::find_if(submaps.begin(), submaps.end(),
                   [newest_id](const voxel::Submap& s) { return s.id == newest_id; });
  const voxel::Submap& newest = found == submaps.end() ? submaps.back() : *found;
  const Pose4Dof D_new_inv = DriftAt(samples, middle(newest)).Inverse();
  nlohmann::json rows = nlohmann::json::array();
  std::vector<double> odometry_m, current_m, odometry_deg, current_deg;
  for (const voxel::Submap& s : submaps) {
    const auto now = current.find(s.id);
    if (now == current.end()) continue;
    const Pose4Dof truth = D_new_inv * DriftAt(samples, middle(s)) * s.T_O_M;
    const auto error = [&truth](const Pose4Dof& p, std::vector<double>& m,
                                std::vector<double>& deg) {
      m.push_back((p.position() - truth.position()).norm());
      deg.push_back(std::abs(WrapAngle(p.yaw() - truth.yaw())) * 180.0 / std::numbers::pi);
    };
    error(s.T_O_M, odometry_m, odometry_deg);
    error(now->second, current_m, current_deg);
    rows.push_back({{"submap", s.id},
                    {"t_s", middle(s).seconds()},
                    {"odometry_m", odometry_m.back()},
                    {"current_m", current_m.back()},
                    {"odometry_yaw_deg", odometry_deg.back()},
                    {"current_yaw_deg", current_deg.back()}});
  }
  const auto summary = [](const std::vector<double>& v) {
    return nlohmann::json{{"median", Median(v)},
                          {"max", v.empty() ? 0.0 : *std::max_element(v.begin(), v.end())}};
  };
  return {{"relative_to_submap", newest.id},         {"odometry_m", summary(odometry_m)},
          {"current_m", summary(current_m)},         {"odometry_yaw_deg", summary(odometry_deg)},
          {"current_yaw_deg", summary(current_deg)}, {"submaps", rows}};
}

// Which skeleton vertices could reach the cluster: those within the reach distance of one of
// its points, and of those, the ones that see such a point (every point tried, unlike the
// search, which tries goal_max_checks spread-out points per vertex).
nlohmann::json Reach(const frontiers::FrontierService& service, const frontiers::SubmapsView& view,
                     const std::map<uint32_t, Pose4Dof>& poses,
                     const frontiers::FrontierCluster& cluster) {
  const double reach = service.config().path.goal_reach_distance_m;
  Eigen::AlignedBox3d box;
  for (const Vector3d& p : cluster.points_O) box.extend(p);
  double nearest = std::numeric_limits<double>::infinity();
  uint64_t within = 0, seeing = 0;
  for (const auto& [id, graph] : service.skeletons()) {
    const auto pose = poses.find(id);
    if (pose == poses.end()) continue;
    for (const frontiers::SkeletonVertex& v : graph.vertices()) {
      const Vector3d p_O = pose->second * v.p_M;
      const double to_box = box.exteriorDistance(p_O);
      if (to_box > reach && to_box >= nearest) continue;  // neither near nor the nearest
      bool near = false, sees = false;
      for (const Vector3d& q_O : cluster.points_O) {
        const double d = (q_O - p_O).norm();
        nearest = std::min(nearest, d);
        if (d > reach) continue;
        near = true;
        if (!sees && view.Visible(p_O, q_O)) sees = true;
      }
      within += near ? 1 : 0;
      seeing += sees ? 1 : 0;
    }
  }
  return {{"nearest_vertex_m", std::isfinite(nearest) ? nlohmann::json(nearest) : nullptr},
          {"vertices_within_reach", within},
          {"vertices_seeing_it", seeing}};
}

}  // namespace

Result<nlohmann::json> ReplayFrontiers(const ReplayRequest& request) {
  const fs::path config_file = request.run_dir / "config.yaml";
  YAML::Node root;
  try {
    root = YAML::LoadFile(config_file.string());
  } catch (const YAML::Exception& e) {
    return Error{"cannot read " + config_file.string() + ": " + e.what()};
  }
  const YAML::Node section = root["components"]["frontiers"];
  if (!section) return Error{config_file.string() + ": no components.frontiers section"};
  Result<frontiers::FrontiersConfig> config =
      ConfigFromYaml<frontiers::FrontiersConfig>(section, "components.frontiers");
  if (!config.ok()) return Error{config_file.string() + ": " + config.reason()};

  const fs::path store = submaps::StoreDir(request.run_dir);
  Result<std::vector<voxel::Submap>> submaps = submaps::LoadStoredSubmaps(store);
  if (!submaps.ok()) return submaps.error();
  if (submaps->empty()) return Error{store.string() + ": no submaps"};
  Result<std::optional<submaps::PoseGraphState>> graph = submaps::LoadStoredPoseGraph(store);
  if (!graph.ok()) return graph.error();

  // A live run may not have written its trajectory yet.
  const Result<std::vector<Sample>> trajectory =
      evaluation::ReadTrajectory(request.run_dir / "trajectory.csv");
  Vector3d from_O;
  if (request.from_O) {
    from_O = *request.from_O;
  } else if (!trajectory.ok() || trajectory->empty()) {
    return Error{(trajectory.ok() ? (request.run_dir / "trajectory.csv").string() + ": no samples"
                                  : trajectory.reason()) +
                 " (give the start with --from)"};
  } else {
    from_O = trajectory->back().estimate_O.position();
  }

  frontiers::FrontierService service(*config);
  nlohmann::json skipped = nlohmann::json::array();
  for (const voxel::Submap& s : *submaps) {
    if (Status st = service.AddSubmap(s); !st.ok())
      skipped.push_back({{"submap", s.id}, {"reason", st.reason()}});
  }
  nlohmann::json report;
  report["run"] = request.run_dir.string();
  report["submaps"] = service.tracker().submaps().size();
  report["submaps_not_added"] = skipped;
  std::map<uint32_t, Pose4Dof> poses;  // the pose graph's, else where the submaps were made
  for (const voxel::Submap& s : *submaps) poses.emplace(s.id, s.T_O_M);
  if (*graph) {
    for (const auto& [id, pose] : submaps::PosesInOdometry(**graph)) poses[id] = pose;
    service.SetPoses(poses);
    double max_correction = 0.0;
    for (const submaps::PoseGraphState::Node& n : (*graph)->nodes) {
      max_correction = std::max(max_correction,
                                (poses.at(n.id).position() - n.T_O_M_odometry.position()).norm());
    }
    report["pose_graph"] = {{"version", (*graph)->version},
                            {"loop_closures", (*graph)->loop_closures.size()},
                            {"max_correction_m", max_correction}};
  } else {
    report["pose_graph"] = nullptr;  // the submaps stay at their odometry poses
  }
  if (trajectory.ok() && !trajectory->empty())
    report["submap_pose_errors"] = PoseErrors(
        *submaps, *graph ? (*graph)->nodes.back().id : submaps->back().id, poses, *trajectory);

  const frontiers::FrontierSet& set = service.Update(nullptr);
  const std::map<uint32_t, Pose4Dof> placed = service.tracker().placed_poses();
  const frontiers::SubmapsView view(service.clearances(), placed, service.tracker().spatial_index(),
                                    voxel::Grid(config->tracker.layer));
  nlohmann::json clusters = nlohmann::json::array();
  for (size_t i = 0; i < set.clusters.size(); ++i) {
    const frontiers::FrontierCluster& c = set.clusters[i];
    Eigen::AlignedBox3d box;
    for (const Vector3d& p : c.points_O) box.extend(p);
    clusters.push_back({{"frontier_id", i},
                        {"voxels", c.points_O.size()},
                        {"centroid_O", Json(c.centroid_O)},
                        {"box_min_O", Json(box.min())},
                        {"box_max_O", Json(box.max())},
                        {"owners", c.owners},
                        {"reach", Reach(service, view, placed, c)}});
  }
  report["frontier_set"] = {{"clusters", clusters},
                            {"candidates", set.candidates},
                            {"active", set.active},
                            {"small_clusters", set.small_clusters},
                            {"explored", set.explored()}};

  const auto search_start = std::chrono::steady_clock::now();
  const frontiers::PathAnswer answer = service.Answer({.start_O = from_O});
  const std::chrono::duration<double> search_s = std::chrono::steady_clock::now() - search_start;
  nlohmann::json reply = {{"from_O", Json(from_O)},
                          {"status", frontiers::PathStatusName(answer.status)},
                          {"reason", answer.reason},
                          {"searched_vertices", answer.stats.expanded},
                          {"start_vertices", answer.stats.start_vertices},
                          {"links", answer.stats.links},
                          {"view_checks", answer.stats.view_checks},
                          {"wall_s", search_s.count()}};
  if (answer.status == frontiers::PathStatus::kFound) {
    reply["frontier_id"] = answer.frontier_id;
    reply["length_m"] = answer.path.length_m;
    nlohmann::json points = nlohmann::json::array();
    Result<std::vector<Vector3d>> points_O = frontiers::ToOdometry(answer.path, placed);
    if (!points_O.ok()) return Error{"the answer's path: " + points_O.reason()};
    for (const Vector3d& p : *points_O) points.push_back(Json(p));
    reply["waypoints_O"] = points;
  }
  report["closest_frontier_request"] = reply;
  return report;
}

}  // namespace glocal::launcher
