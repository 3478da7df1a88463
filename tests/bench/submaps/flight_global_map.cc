// The global map on a simulated route flight, in one process and with the ground truth beside
// it: the mission's simulator (world, drift, place recognition) flies the generator's route,
// the sliding window cuts submaps, and the global map bends them. After every submap and every
// loop closure the tool compares where the map puts each submap, seen from the robot's current
// odometry pose, with where it truly is, for the optimized poses and for the raw odometry.
//
//   build/tests/bench/submaps/flight_global_map --mission config/missions/tunnels.yaml
//       --drift moderate --seed 1 --duration 1200 --out /tmp/flight
// writes errors.csv (one row per submap), closures.csv, and errors.png; prints a summary.

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "glocal/app/mission.h"
#include "glocal/common/yaml_config.h"
#include "glocal/sensing/simulator.h"
#include "glocal/sliding_window/sliding_window.h"
#include "glocal/submaps/global_map.h"

namespace fs = std::filesystem;
using namespace glocal;

namespace {

struct ScanTruth {
  Transform T_W_S;
  Transform T_O_S;
};

// The world pose of the odometry frame at a scan: T_W_O = T_W_S * T_O_S^-1 (4-DoF drift).
Pose4Dof WorldFromOdometry(const ScanTruth& s) {
  return Pose4Dof::FromTransform(s.T_W_S * s.T_O_S.inverse());
}

struct Errors {
  double mean_m = 0.0, max_m = 0.0, mean_yaw_deg = 0.0;
};

template <class T>
T Require(Result<T> r, const std::string& what) {
  if (!r.ok()) {
    std::cerr << what << ": " << r.reason() << std::endl;
    std::exit(2);
  }
  return std::move(r).value();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"global map on a simulated route flight, against the ground truth"};
  std::string mission_file = "config/missions/tunnels.yaml", drift = "moderate", out = "";
  uint64_t seed = 1;
  double duration_s = 600.0;
  cli.add_option("--mission", mission_file, "mission YAML (its sensing and sliding_window)");
  cli.add_option("--drift", drift, "drift level");
  cli.add_option("--seed", seed, "run seed");
  cli.add_option("--duration", duration_s, "sim seconds to fly (the route may end earlier)");
  cli.add_option("--out", out, "folder for errors.csv, closures.csv, errors.png");
  int32_t registration_window = submaps::PoseGraphRegistrationConfig{}.window_submaps;
  cli.add_option("--registration-window", registration_window,
                 "pose_graph.registration.window_submaps (0: register every pair)");
  CLI11_PARSE(cli, argc, argv);

  app::MissionOverrides overrides;
  overrides.seed = seed;
  overrides.drift = drift;
  const app::Mission mission = Require(app::LoadMission(mission_file, overrides), "mission");
  const auto sensing_config =
      Require(ConfigFromYaml<sensing::SensingConfig>(mission.Section("sensing"), "sensing"),
              "sensing config");
  const auto window_config = Require(ConfigFromYaml<sliding_window::SlidingWindowConfig>(
                                         mission.Section("sliding_window"), "sliding_window"),
                                     "sliding_window config");
  submaps::GlobalMapConfig map_config;
  map_config.layer = window_config.layer;
  map_config.pose_graph.registration.window_submaps = registration_window;
  if (sensing_config.place_recognition.information_diag.size() == 4) {
    map_config.pose_graph.loop_closure_information =
        sensing_config.place_recognition.information_diag;
  }

  auto sim_created = sensing::Simulator::Create(sensing_config, seed);
  std::unique_ptr<sensing::Simulator> sim = Require(std::move(sim_created), "simulator");
  sliding_window::SlidingWindow window(window_config);
  submaps::GlobalMap map(map_config);

  // The route is flown as a perfect planner would: toward its true waypoints (the tool sees the
  // truth), each re-expressed in the drifting odometry frame at every control step, so the flight
  // covers the whole route while the map has to cope with the drift.
  const std::vector<Vector3> route = sim->RouteO();  // == world frame at t = 0
  size_t waypoint = 0;
  const auto command = [&] {
    const Pose4Dof T_O_W = sim->odometry_pose_O() * sim->true_pose_W().Inverse();
    const Vector3 leg = route[waypoint] - sim->true_pose_W().position();
    sim->SetCommand(T_O_W * Pose4Dof(route[waypoint], std::atan2(leg.y(), leg.x())), 1.0, false);
  };
  command();

  if (!out.empty()) fs::create_directories(out);
  std::ofstream errors_csv(out.empty() ? "/dev/null" : out + "/errors.csv");
  errors_csv << "time_s,submaps,odom_mean_m,odom_max_m,map_mean_m,map_max_m,odom_yaw_deg,"
                "map_yaw_deg,near_odom_mean_m,near_map_mean_m,optimize_s,closures_accepted\n";
  std::ofstream closures_csv(out.empty() ? "/dev/null" : out + "/closures.csv");
  closures_csv << "time_s,stamp_a_s,stamp_b_s,id_a,id_b,accepted,initial_error_m,"
                  "initial_error_deg,refined_error_m,refined_error_deg,reason\n";

  std::map<SimTime, ScanTruth> truth;  // every scan
  std::map<uint32_t, Pose4Dof> true_T_W_M;
  const auto evaluate = [&](SimTime now, double optimize_s) {
    const Pose4Dof T_W_O_now = WorldFromOdometry(truth.rbegin()->second);
    const Vector3 robot_W = truth.rbegin()->second.T_W_S.translation();
    double sum_o = 0, sum_m = 0, max_o = 0, max_m = 0, yaw_o = 0, yaw_m = 0, near_o = 0,
           near_m = 0;
    int n = 0, near = 0;
    for (const auto& [id, T_O_M] : map.poses()) {
      const Pose4Dof t = true_T_W_M.at(id);
      const Pose4Dof est = T_W_O_now * T_O_M;
      const Pose4Dof odo = T_W_O_now * map.submaps().at(id).submap.T_O_M;
      const double em = (est.position() - t.position()).norm();
      const double eo = (odo.position() - t.position()).norm();
      sum_m += em;
      sum_o += eo;
      max_m = std::max(max_m, em);
      max_o = std::max(max_o, eo);
      yaw_m += std::abs(WrapAngle(est.yaw() - t.yaw()));
      yaw_o += std::abs(WrapAngle(odo.yaw() - t.yaw()));
      ++n;
      if ((t.position() - robot_W).norm() < 20.0) {
        near_m += em;
        near_o += eo;
        ++near;
      }
    }
    const double deg = 180.0 / M_PI;
    errors_csv << fmt::format("{:.1f},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.3f},{:.3f},{:.4f},{:.4f},"
                              "{:.4f},{}\n",
                              now.seconds(), n, sum_o / n, max_o, sum_m / n, max_m,
                              yaw_o / n * deg, yaw_m / n * deg, near ? near_o / near : 0.0,
                              near ? near_m / near : 0.0, optimize_s,
                              map.stats().loop_closures_accepted);
    return Errors{sum_m / n, max_m, yaw_m / n * deg};
  };
  const auto log_closure = [&](SimTime now, const submaps::LoopClosureReport& r) {
    // True relative pose of the two submap frames, and the errors of the measured and refined
    // closure against it.
    double e0 = NAN, y0 = NAN, e1 = NAN, y1 = NAN;
    if (r.id_a && r.id_b && r.T_a_b_measured) {
      const Pose4Dof T = true_T_W_M.at(*r.id_a).Inverse() * true_T_W_M.at(*r.id_b);
      const Pose4Dof d0 = T.Inverse() * *r.T_a_b_measured;
      e0 = d0.position().norm();
      y0 = std::abs(d0.yaw()) * 180.0 / M_PI;
      if (r.refined) {
        const Pose4Dof d1 = T.Inverse() * r.refined->T_a_b;
        e1 = d1.position().norm();
        y1 = std::abs(d1.yaw()) * 180.0 / M_PI;
      }
    }
    closures_csv << fmt::format("{:.1f},{:.1f},{:.1f},{},{},{},{:.4f},{:.3f},{:.4f},{:.3f},\"{}\"\n",
                                now.seconds(), r.stamp_a.seconds(), r.stamp_b.seconds(),
                                r.id_a ? static_cast<int64_t>(*r.id_a) : -1,
                                r.id_b ? static_cast<int64_t>(*r.id_b) : -1, r.accepted() ? 1 : 0,
                                e0, y0, e1, y1, r.error);
  };

  const SimTime end = SimTime::FromSeconds(duration_s);
  const SimTime step = SimTime::FromSeconds(0.05);
  sensing::SimulatorOutput output;
  SimTime now = SimTime::Zero();
  sim->AdvanceTo(now, output);
  Errors last{};
  bool route_done = false;
  while (now < end && !route_done) {
    bool changed = false;
    for (const sensing::ScanSample& scan : output.scans) {
      truth[scan.stamp] = {scan.T_W_S, scan.T_O_S};
      if (Status s = window.AddScan(scan.stamp, scan.T_O_S, scan.points_S); !s.ok()) {
        std::cerr << "scan: " << s.reason() << "\n";
      }
      if (std::optional<voxel::Submap> cut = window.CutSubmapIfDue(scan.stamp)) {
        const size_t mid = cut->scan_stamps.size() / 2;
        true_T_W_M[cut->id] = WorldFromOdometry(truth.at(cut->scan_stamps[mid])) * cut->T_O_M;
        if (Status s = map.AddSubmap(std::move(*cut)); !s.ok()) {
          std::cerr << "submap: " << s.reason() << "\n";
          return 1;
        }
        changed = true;
      }
    }
    for (const sensing::LoopClosureEvent& c : output.loop_closures) {
      submaps::LoopClosureInput in;
      in.stamp_a = c.stamp_from;
      in.stamp_b = c.stamp_to;
      in.T_Ba_Bb = c.T_from_to;
      in.information = Eigen::Vector4d(sensing_config.place_recognition.information_diag.data())
                           .asDiagonal();
      in.T_B_S = sim->lidar().T_B_S();
      in.received = now;
      if (std::optional<submaps::LoopClosureReport> r = map.AddLoopClosure(in)) {
        log_closure(now, *r);
        changed |= r->accepted();
      }
    }
    for (const submaps::LoopClosureReport& r : map.TakeDecidedClosures(now)) {
      log_closure(now, r);
      changed |= r.accepted();
    }
    if (changed) {
      const submaps::OptimizeResult result = map.Optimize();
      last = evaluate(now, result.solve_time_s);
    }
    output.clear();
    if ((route[waypoint] - sim->true_pose_W().position()).norm() < 0.2) {
      if (++waypoint == route.size()) {
        route_done = true;
        break;
      }
    }
    command();
    now += step;
    sim->AdvanceTo(now, output);
    if (sim->collisions() > 0) {
      std::cout << "collision at " << now.seconds() << " s; stopping\n";
      break;
    }
  }
  const submaps::GlobalMapStats& st = map.stats();
  std::cout << fmt::format(
      "{:.0f} s flown, {} submaps, loop closures {} received / {} accepted / {} rejected / {} "
      "expired; optimizations {} ({:.2f} s), processing {:.2f} s\n"
      "final: map mean {:.3f} m (max {:.3f} m), mean yaw {:.3f} deg\n",
      now.seconds(), st.submaps, st.loop_closures_received, st.loop_closures_accepted,
      st.loop_closures_rejected, st.loop_closures_expired, st.optimizations, st.optimization_s,
      st.processing_s, last.mean_m, last.max_m, last.mean_yaw_deg);
  errors_csv.close();
  if (!out.empty()) {
    const std::string script = fmt::format(R"(
import csv, matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
rows = list(csv.DictReader(open("{0}/errors.csv")))
t = [float(r["time_s"]) / 60 for r in rows]
fig, ax = plt.subplots(figsize=(8, 4))
for key, label in [("odom_mean_m", "odometry, mean over submaps"), ("map_mean_m", "global map, mean"),
                   ("odom_max_m", "odometry, max"), ("map_max_m", "global map, max")]:
    ax.plot(t, [float(r[key]) for r in rows], label=label)
ax.set_xlabel("time [min]"); ax.set_ylabel("submap position error seen from the robot [m]")
ax.grid(True); ax.legend(); fig.tight_layout(); fig.savefig("{0}/errors.png", dpi=120)
)",
                                           out);
    std::ofstream(out + "/plot.py") << script;
    if (std::system((std::string(GLOCAL_PYTHON) + " " + out + "/plot.py").c_str()) != 0) {
      std::cerr << "plot failed\n";
    }
  }
  return 0;
}
