#include "glocal/sliding_window/sliding_window.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>

namespace glocal::sliding_window {

void ExpiryConfig::Validate(ConfigErrors& e) const {
  e.CheckOneOf("policy", policy, {"time", "count", "distance", "uncertainty"});
  e.Check(time_s > 0.0, "time_s", time_s, "must be > 0");
  e.Check(count >= 1, "count", count, "must be >= 1");
  e.Check(distance_m > 0.0, "distance_m", distance_m, "must be > 0");
  e.Check(uncertainty_m > 0.0, "uncertainty_m", uncertainty_m, "must be > 0");
}

void PublishConfig::Validate(ConfigErrors& e) const {
  e.Check(max_batches_per_step >= 1 && max_batches_per_step <= 64, "max_batches_per_step",
          max_batches_per_step, "must be in [1, 64]");
  e.Check(resend_submaps >= 0 && resend_submaps <= 64, "resend_submaps", resend_submaps,
          "must be in [0, 64]");
}

void SlidingWindowConfig::Validate(ConfigErrors& e) const {
  e.Check(esdf_period_s > 0.0, "esdf_period_s", esdf_period_s, "must be > 0");
  e.Check(submap_period_s > 0.0, "submap_period_s", submap_period_s, "must be > 0");
  // The integer sums of a voxel hold ~40 000 maximal observations (voxel/voxels.h); the
  // submap message holds 1024 scan poses.
  e.Check(max_scans >= 1 && max_scans <= 1024, "max_scans", max_scans, "must be in [1, 1024]");
  if (expiry.policy == "count") {
    e.Check(expiry.count <= max_scans, "expiry.count", expiry.count, "must be <= max_scans");
  }
  if (expiry.policy == "uncertainty") {
    e.Check(drift.enabled(), "expiry.policy", expiry.policy,
            "needs a drift model with a nonzero sigma (the drift level is '" + drift.level +
                "'): with none, no scan would ever expire");
  }
}

double PredictedRelativeErrorM(const DriftConfig& drift, double dt_s, double path_m) {
  dt_s = std::max(dt_s, 0.0);
  const double g = dt_s * std::min(dt_s, drift.redraw_period_s);
  const double translation =
      (2.0 * drift.sigma_xy_mps * drift.sigma_xy_mps + drift.sigma_z_mps * drift.sigma_z_mps) * g;
  const double heading = drift.sigma_yaw_radps * drift.sigma_yaw_radps * g;
  return std::sqrt(translation + heading * path_m * path_m / 3.0);
}

namespace {

template <class Config>
const Config& Checked(const Config& config, const char* what) {
  const ConfigErrors errors = ValidateConfig(config, "sliding_window");
  if (!errors.ok()) {
    std::cerr << "glocal: invalid " << what << ":\n" << errors.ToString();
    std::abort();
  }
  return config;
}

Status CheckPose(const Transform& T) {
  if (!T.matrix().allFinite()) return Error{"pose has non-finite entries"};
  const Eigen::Matrix3d L = T.linear();
  if ((L.transpose() * L - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      L.determinant() < 0.0) {
    return Error{"pose is not a rigid transform (rotation not orthonormal)"};
  }
  return Status::Ok();
}

}  // namespace

SlidingWindow::SlidingWindow(const SlidingWindowConfig& config)
    : config_(Checked(config, "SlidingWindowConfig")),
      integrator_(config_.integrator),
      esdf_integrator_(config_.esdf),
      tsdf_(config_.layer),
      esdf_(config_.layer) {}

Status SlidingWindow::AddScan(SimTime stamp, const Transform& T_O_S,
                              std::span<const Eigen::Vector3f> points_S) {
  if (last_stamp_ && stamp <= *last_stamp_) {
    ++stats_.scans_rejected_stale;
    return Error{"scan stamped " + std::to_string(stamp.seconds()) +
                 " s is not after the newest scan (" + std::to_string(last_stamp_->seconds()) +
                 " s)"};
  }
  if (Status s = CheckPose(T_O_S); !s.ok()) {
    ++stats_.scans_rejected_bad_pose;
    return Error{"scan stamped " + std::to_string(stamp.seconds()) + " s skipped: " + s.reason()};
  }

  Scan scan;
  scan.stamp = stamp;
  scan.T_O_S = T_O_S;
  scan.path_m =
      scans_.empty()
          ? last_path_m_
          : scans_.back().path_m + (T_O_S.translation() - scans_.back().T_O_S.translation()).norm();
  voxel::RangeImageStats image_stats;
  scan.image = integrator_.MakeRangeImage(points_S, &image_stats);
  stats_.points_non_finite += image_stats.non_finite;
  stats_.points_too_close += image_stats.too_close;
  stats_.points_out_of_fov += image_stats.out_of_fov;
  voxel::IntegrationResult result = integrator_.Integrate(
      scan.image, T_O_S, integrator_.TouchedBlocks(scan.image, T_O_S, tsdf_.grid()), tsdf_);
  stats_.voxel_updates += result.voxel_updates;
  tsdf_dirty_.insert(result.blocks.begin(), result.blocks.end());
  scan.blocks = std::move(result.blocks);
  if (!last_cut_) last_cut_ = stamp;
  last_stamp_ = stamp;
  scans_.push_back(std::move(scan));
  ++stats_.scans_integrated;

  // A scan older than the clock already is (it arrived late) expires by the clock as well.
  Advance(std::max(stamp, last_now_));
  stats_.peak_blocks = std::max(stats_.peak_blocks, tsdf_.num_blocks());
  stats_.peak_scans = std::max(stats_.peak_scans, scans_.size());
  return Status::Ok();
}

bool SlidingWindow::Expired(const Scan& scan, SimTime now, double path_now, size_t scans) const {
  if (scans > static_cast<size_t>(config_.max_scans)) return true;
  const ExpiryConfig& e = config_.expiry;
  const double age_s = (now - scan.stamp).seconds();
  if (e.policy == "time") return age_s > e.time_s;
  if (e.policy == "count") return scans > static_cast<size_t>(e.count);
  if (e.policy == "distance") return path_now - scan.path_m > e.distance_m;
  return PredictedRelativeErrorM(config_.drift, age_s, path_now - scan.path_m) > e.uncertainty_m;
}

void SlidingWindow::Advance(SimTime now) {
  last_now_ = std::max(last_now_, now);
  while (!scans_.empty() && Expired(scans_.front(), now, scans_.back().path_m, scans_.size())) {
    ExpireOldest();
  }
}

void SlidingWindow::ExpireOldest() {
  Scan& scan = scans_.front();
  const voxel::IntegrationResult result =
      integrator_.Deintegrate(scan.image, scan.T_O_S, scan.blocks, tsdf_);
  stats_.voxel_updates += result.voxel_updates;
  tsdf_dirty_.insert(scan.blocks.begin(), scan.blocks.end());
  if (scans_.size() == 1) last_path_m_ = scan.path_m;
  scans_.pop_front();
  ++stats_.scans_expired;
}

bool SlidingWindow::EsdfDue(SimTime now) const {
  return !last_esdf_ || (now - *last_esdf_).seconds() >= config_.esdf_period_s - 1e-9;
}

voxel::EsdfUpdate SlidingWindow::UpdateEsdf(SimTime now) {
  last_esdf_ = now;
  voxel::EsdfUpdate update = esdf_integrator_.Update(tsdf_, esdf_);
  esdf_dirty_.insert(update.changed.begin(), update.changed.end());
  esdf_dirty_.insert(update.removed.begin(), update.removed.end());
  ++stats_.esdf_updates;
  return update;
}

std::optional<Submap> SlidingWindow::CutSubmapIfDue(SimTime now) {
  if (scans_.empty() || !last_cut_ ||
      (now - *last_cut_).seconds() < config_.submap_period_s - 1e-9) {
    return std::nullopt;
  }
  last_cut_ = now;
  const voxel::Grid& grid = tsdf_.grid();
  const Eigen::Vector3d middle = scans_[scans_.size() / 2].T_O_S.translation();
  const voxel::BlockIndex shift = (middle / grid.block_size()).array().floor().cast<int32_t>();

  Submap submap{.id = next_submap_id_++,
                .start = scans_.front().stamp,
                .end = scans_.back().stamp,
                .T_O_M = Pose4Dof(grid.BlockOrigin(shift), 0.0),
                .scan_stamps = {},
                .T_O_S = {},
                .tsdf = voxel::TsdfLayer(config_.layer)};
  for (const Scan& scan : scans_) {
    submap.scan_stamps.push_back(scan.stamp);
    submap.T_O_S.push_back(scan.T_O_S);
  }
  tsdf_.ForEachBlock([&](const voxel::TsdfBlock& block) {
    voxel::TsdfBlock& copy = submap.tsdf.Allocate(block.index() - shift);
    copy.voxels() = block.voxels();
    copy.used = block.used;
  });
  ++stats_.submaps;
  return submap;
}

BlockChanges SlidingWindow::Take(std::unordered_set<voxel::BlockIndex, voxel::IndexHash>& dirty,
                                 const auto& layer) {
  BlockChanges changes;
  for (const voxel::BlockIndex& b : dirty) {
    (layer.Find(b) ? changes.changed : changes.removed).push_back(b);
  }
  dirty.clear();
  std::sort(changes.changed.begin(), changes.changed.end(), voxel::IndexLess);
  std::sort(changes.removed.begin(), changes.removed.end(), voxel::IndexLess);
  return changes;
}

BlockChanges SlidingWindow::TakeTsdfChanges() { return Take(tsdf_dirty_, tsdf_); }
BlockChanges SlidingWindow::TakeEsdfChanges() { return Take(esdf_dirty_, esdf_); }

std::optional<SimTime> SlidingWindow::oldest_stamp() const {
  if (scans_.empty()) return std::nullopt;
  return scans_.front().stamp;
}
std::optional<SimTime> SlidingWindow::newest_stamp() const {
  if (scans_.empty()) return std::nullopt;
  return scans_.back().stamp;
}

}  // namespace glocal::sliding_window
