#pragma once

// The evaluator: scores a run against ground truth as it happens. Scans are integrated at
// their TRUE sensor pose into the coverage grid (the paper's ground-truth map), poses feed the
// drift metrics, and a row of the time series is written every period of sim time. Finish()
// writes the rest of the run record (trajectory, top-down map) and returns the metrics.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/common/time.h"
#include "glocal/common/transform.h"
#include "glocal/evaluation/coverage.h"
#include "glocal/evaluation/reachable.h"
#include "glocal/evaluation/run_record.h"
#include "glocal/evaluation/trajectory.h"
#include "glocal/world/world.h"

namespace glocal::evaluation {

struct EvaluationConfig {
  world::WorldConfig world;  // usually the mission's `world:` file
  CoverageConfig coverage;
  double timeseries_period_s = 1.0;
  double drift_distance_m = 100.0;  // the paper's drift is the error after the first 100 m

  template <class V>
  void VisitFields(V& v) {
    v("world", world, "the world (set by the mission's world file)");
    v("coverage", coverage, "ground-truth coverage grid");
    v("timeseries_period_s", timeseries_period_s, "sim time between rows of timeseries.csv");
    v("drift_distance_m", drift_distance_m, "drift is reported as the error after this distance");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(timeseries_period_s > 0.0, "timeseries_period_s", timeseries_period_s, "must be > 0");
    e.Check(drift_distance_m > 0.0, "drift_distance_m", drift_distance_m, "must be > 0");
  }
};

struct Metrics {
  double coverage_percent = 0.0;            // observed volume in the task box / box volume
  double coverage_reachable_percent = 0.0;  // observed reachable free voxels / reachable voxels
  double observed_volume_m3 = 0.0;
  double reachable_volume_m3 = 0.0;
  std::optional<double> t50_s;  // first time coverage_reachable_percent reached 50 / 90 %
  std::optional<double> t90_s;
  bool finished = false;  // the planner reported the mission done
  std::string finished_reason;
  bool collided = false;
  uint32_t collisions = 0;
  double distance_m = 0.0;
  std::optional<double> drift_position_m_per_100m;  // error after the first drift_distance_m
  std::optional<double> drift_yaw_deg_per_100m;
  double position_error_final_m = 0.0;
  double yaw_error_final_deg = 0.0;
  double position_error_max_m = 0.0;
  uint64_t trajectory_hash = 0;
  uint64_t scans = 0;
};

class Evaluator {
 public:
  // Builds the world (the same, deterministic, as the simulator's) and its reachable space.
  // `run_dir` empty: no files are written.
  static Result<std::unique_ptr<Evaluator>> Create(const EvaluationConfig& config,
                                                   const std::filesystem::path& run_dir);

  // False: `t` is older than the last pose, which is rejected (TrajectoryMetrics::Add).
  [[nodiscard]] bool AddPose(SimTime t, const Pose4Dof& true_W, const Pose4Dof& estimate_O,
                             uint32_t collisions);
  void AddScan(const Transform& T_W_S, std::span<const float> x_S, std::span<const float> y_S,
               std::span<const float> z_S);
  void NoteFinished(const std::string& reason);
  // Writes the time-series rows due up to `now` (one per period, t = 0 included).
  Status Tick(SimTime now);
  // Ends the run: a last row at `end`, trajectory.csv, world_topdown.{pgm,json}.
  Result<Metrics> Finish(SimTime end);

  Metrics Current() const;
  const world::World& world() const { return world_; }
  const std::vector<TimeSeriesRow>& rows() const { return rows_; }

 private:
  Evaluator(const EvaluationConfig& config, std::filesystem::path run_dir, world::World world,
            ReachableSpace reachable);
  TimeSeriesRow RowAt(SimTime t) const;
  Status Append(const TimeSeriesRow& row);

  EvaluationConfig config_;
  std::filesystem::path run_dir_;
  world::World world_;
  CoverageGrid coverage_;
  ReachableSpace reachable_;
  TrajectoryMetrics trajectory_;
  std::optional<TimeSeriesWriter> timeseries_;
  std::vector<TimeSeriesRow> rows_;
  SimTime period_;
  SimTime next_row_ = SimTime::Zero();
  uint32_t collisions_ = 0;
  bool finished_ = false;
  std::string finished_reason_;
};

}  // namespace glocal::evaluation
