#pragma once

// The temporally local map (paper §"Sliding Window"): a TSDF of only the recent scans, each
// integrated at its odometry pose, so it stays consistent however far the odometry has drifted.
// Every collision check trusts it. Scans leave by an expiry policy and are de-integrated
// exactly (voxel/projective_integrator.h); emptied blocks are freed, so memory is bounded by
// the window, not by the mission. Every submap_period_s the window is emitted, frozen, as a
// submap for the global map.

#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/drift.h"
#include "glocal/common/result.h"
#include "glocal/common/time.h"
#include "glocal/common/transform.h"
#include "glocal/voxel/esdf.h"
#include "glocal/voxel/projective_integrator.h"
#include "glocal/voxel/submap.h"
#include "glocal/voxel/voxels.h"

namespace glocal::sliding_window {

// When a scan leaves the window. All criteria compare the scan with the newest one.
struct ExpiryConfig {
  std::string policy = "time";  // time | count | distance | uncertainty
  double time_s = 10.0;
  int32_t count = 100;
  double distance_m = 10.0;
  double uncertainty_m = 0.15;

  template <class V>
  void VisitFields(V& v) {
    v("policy", policy,
      "time: older than time_s; count: more than count scans; distance: farther than "
      "distance_m along the path; uncertainty: predicted relative pose error above "
      "uncertainty_m");
    v("time_s", time_s, "policy time: scans older than this expire");
    v("count", count, "policy count: the window keeps this many scans");
    v("distance_m", distance_m, "policy distance: path length after which a scan expires");
    v("uncertainty_m", uncertainty_m,
      "policy uncertainty: expire when the predicted std of the relative position error "
      "between capture and now (drift model) exceeds this");
  }
  void Validate(ConfigErrors& e) const;
};

// The node's publishing limits (the core does not publish).
struct PublishConfig {
  int32_t max_batches_per_step = 4;
  // The newest finished submaps are sent again whenever a submap reader matches, so a consumer
  // that restarts (and resumes from what it persisted) misses none cut while it was away.
  int32_t resend_submaps = 4;

  template <class V>
  void VisitFields(V& v) {
    v("max_batches_per_step", max_batches_per_step,
      "block batches (128 blocks each) per map and step; the rest follows in later steps");
    v("resend_submaps", resend_submaps,
      "the newest finished submaps sent again whenever a submap reader (re)matches");
  }
  void Validate(ConfigErrors& e) const;
};

struct SlidingWindowConfig {
  voxel::LayerConfig layer;
  voxel::ProjectiveIntegratorConfig integrator;
  ExpiryConfig expiry;
  // The odometry's drift model (the mission's drift level): the uncertainty policy's prediction.
  DriftConfig drift;
  voxel::EsdfConfig esdf;
  double esdf_period_s = 0.5;
  double submap_period_s = 6.0;
  int32_t max_scans = 1000;
  PublishConfig publish;

  template <class V>
  void VisitFields(V& v) {
    v("layer", layer, "voxel grid of the window");
    v("integrator", integrator, "projective lidar integrator");
    v("expiry", expiry, "when scans leave the window");
    v("drift", drift, "odometry drift model (merged from the mission's drift level)");
    v("esdf", esdf, "the window's ESDF");
    v("esdf_period_s", esdf_period_s, "the ESDF is recomputed this often (sim time)");
    v("submap_period_s", submap_period_s, "a finished submap is cut this often (sim time)");
    v("max_scans", max_scans, "hard cap on the scans in the window, whatever the policy");
    v("publish", publish, "block publishing limits of the node");
  }
  void Validate(ConfigErrors& e) const;
};

// The predicted standard deviation of the relative position error between two odometry poses
// dt_s apart with path_m travelled between them, for the drift model: velocity biases constant
// over redraw periods T give a variance sigma^2 * dt * min(dt, T) per axis; the yaw-rate bias
// likewise gives a heading error of variance sigma_yaw^2 * dt * min(dt, T), whose effect on the
// position grows along the path: heading variance * path^2 / 3 (exact for dt >> T; for a
// constant bias, dt < T, the exact factor is 1/4, so this overestimates by ~15 %).
double PredictedRelativeErrorM(const DriftConfig& drift, double dt_s, double path_m);

using voxel::Submap;

// Blocks changed or removed since the last TakeChanges (IndexLess order).
struct BlockChanges {
  std::vector<voxel::BlockIndex> changed;
  std::vector<voxel::BlockIndex> removed;
  bool empty() const { return changed.empty() && removed.empty(); }
};

struct WindowStats {
  uint64_t scans_integrated = 0;
  uint64_t scans_expired = 0;
  uint64_t scans_rejected_stale = 0;     // stamp not after the newest scan's
  uint64_t scans_rejected_bad_pose = 0;  // non-finite or non-rigid pose
  uint64_t points_non_finite = 0;
  uint64_t points_too_close = 0;
  uint64_t points_out_of_fov = 0;
  uint64_t voxel_updates = 0;  // observations added plus removed
  uint64_t esdf_updates = 0;
  uint64_t submaps = 0;
  size_t peak_blocks = 0;
  size_t peak_scans = 0;
};

class SlidingWindow {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts with its errors.
  explicit SlidingWindow(const SlidingWindowConfig& config);

  // Integrates a scan (points in the sensor frame S, T_O_S its odometry pose at capture), then
  // expires what the policy no longer keeps. A scan is rejected, with the reason, when its stamp
  // is not after the newest scan's (duplicates and reordering: the first one wins) or its pose
  // is unusable; non-finite points are dropped and counted.
  Status AddScan(SimTime stamp, const Transform& T_O_S, std::span<const Eigen::Vector3f> points_S);
  // Expires by the clock too (time and uncertainty policies), when no scan arrives.
  void Advance(SimTime now);

  // ESDF of the window, recomputed when esdf_period_s has passed since the last update.
  bool EsdfDue(SimTime now) const;
  voxel::EsdfUpdate UpdateEsdf(SimTime now);

  // The window as a finished submap when submap_period_s has passed since the last cut (or the
  // first scan), and the window holds scans.
  std::optional<Submap> CutSubmapIfDue(SimTime now);

  BlockChanges TakeTsdfChanges();
  BlockChanges TakeEsdfChanges();

  const voxel::TsdfLayer& tsdf() const { return tsdf_; }
  const voxel::EsdfLayer& esdf() const { return esdf_; }
  const SlidingWindowConfig& config() const { return config_; }
  size_t num_scans() const { return scans_.size(); }
  std::optional<SimTime> oldest_stamp() const;
  std::optional<SimTime> newest_stamp() const;
  const WindowStats& stats() const { return stats_; }

 private:
  struct Scan {
    SimTime stamp;
    Transform T_O_S;
    double path_m;  // path length of the sensor from the first scan to this one
    voxel::RangeImage image;
    std::vector<voxel::BlockIndex> blocks;
  };

  bool Expired(const Scan& scan, SimTime now, double path_now, size_t scans) const;
  void ExpireOldest();
  static BlockChanges Take(std::unordered_set<voxel::BlockIndex, voxel::IndexHash>& dirty,
                           const auto& layer);

  SlidingWindowConfig config_;
  voxel::ProjectiveIntegrator integrator_;
  voxel::EsdfIntegrator esdf_integrator_;
  voxel::TsdfLayer tsdf_;
  voxel::EsdfLayer esdf_;
  std::deque<Scan> scans_;
  std::unordered_set<voxel::BlockIndex, voxel::IndexHash> tsdf_dirty_;
  std::unordered_set<voxel::BlockIndex, voxel::IndexHash> esdf_dirty_;
  SimTime last_now_ = SimTime::Zero();  // the latest time Advance saw
  double last_path_m_ = 0.0;  // path length at the last scan, kept when the window empties
  // Stamp of the newest scan accepted, kept when the window empties: a late duplicate of an
  // expired scan must not come back.
  std::optional<SimTime> last_stamp_;
  std::optional<SimTime> last_esdf_;
  std::optional<SimTime> last_cut_;
  uint32_t next_submap_id_ = 0;
  WindowStats stats_;
};

}  // namespace glocal::sliding_window
