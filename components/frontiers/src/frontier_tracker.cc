#include "glocal/frontiers/frontier_tracker.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numbers>
#include <string>
#include <unordered_set>
#include <utility>

namespace glocal::frontiers {

namespace {

void InsertSorted(std::vector<uint32_t>& ids, uint32_t id) {
  const auto it = std::lower_bound(ids.begin(), ids.end(), id);
  if (it == ids.end() || *it != id) ids.insert(it, id);
}

}  // namespace

void FrontierTrackerConfig::Validate(ConfigErrors& e) const {
  e.Check(min_cluster_voxels >= 1, "min_cluster_voxels", min_cluster_voxels, "must be >= 1");
  e.Check(std::isfinite(reposition_distance_m) && reposition_distance_m >= 0.0,
          "reposition_distance_m", reposition_distance_m, "must be finite and >= 0");
  e.Check(std::isfinite(reposition_yaw_deg) && reposition_yaw_deg >= 0.0, "reposition_yaw_deg",
          reposition_yaw_deg, "must be finite and >= 0");
}

std::vector<std::vector<voxel::VoxelIndex>> RegionGrow(const std::vector<voxel::VoxelIndex>& voxels,
                                                       int32_t min_voxels, uint64_t& small) {
  std::unordered_set<voxel::VoxelIndex, voxel::IndexHash> unvisited(voxels.begin(), voxels.end());
  std::vector<std::vector<voxel::VoxelIndex>> groups;
  std::deque<voxel::VoxelIndex> queue;
  for (const voxel::VoxelIndex& seed : voxels) {
    if (unvisited.erase(seed) == 0) continue;
    std::vector<voxel::VoxelIndex> group;
    queue.push_back(seed);
    while (!queue.empty()) {
      const voxel::VoxelIndex v = queue.front();
      queue.pop_front();
      group.push_back(v);
      for (int32_t dz = -1; dz <= 1; ++dz) {
        for (int32_t dy = -1; dy <= 1; ++dy) {
          for (int32_t dx = -1; dx <= 1; ++dx) {
            const voxel::VoxelIndex n = v + voxel::VoxelIndex(dx, dy, dz);
            if (unvisited.erase(n) > 0) queue.push_back(n);
          }
        }
      }
    }
    if (static_cast<int64_t>(group.size()) < min_voxels) {
      ++small;
      continue;
    }
    groups.push_back(std::move(group));
  }
  return groups;
}

FrontierCluster ToCluster(const std::vector<voxel::VoxelIndex>& group, const voxel::Grid& grid) {
  FrontierCluster c;
  c.points_O.reserve(group.size());
  for (const voxel::VoxelIndex& v : group) {
    c.points_O.push_back(grid.Center(v));
    c.centroid_O += c.points_O.back();
  }
  if (!group.empty()) c.centroid_O /= static_cast<double>(group.size());
  return c;
}

FrontierTracker::FrontierTracker(const FrontierTrackerConfig& config)
    : config_(config), grid_(config.layer), index_(config.spatial_index) {
  const ConfigErrors errors = ValidateConfig(config_, "frontier_tracker");
  if (!errors.ok()) Die("invalid FrontierTrackerConfig:\n" + errors.ToString());
}

Status FrontierTracker::AddSubmap(SubmapFrontiers submap) {
  const uint32_t id = submap.id;
  if (submaps_.contains(id)) {
    return Error{"frontiers: submap " + std::to_string(id) + " was added before"};
  }
  const voxel::Grid& grid = submap.observed.grid();
  if (grid.voxel_size() != grid_.voxel_size() ||
      grid.voxels_per_side() != grid_.voxels_per_side()) {
    return Error{"frontiers: submap " + std::to_string(id) + " has another voxel grid"};
  }
  submaps_.emplace(id, std::move(submap));
  const auto newest = newest_poses_.find(id);
  Place(id, newest != newest_poses_.end() ? newest->second : submaps_.at(id).T_O_M_odometry);
  return Status::Ok();
}

void FrontierTracker::SetPoses(const std::map<uint32_t, Pose4Dof>& poses) {
  for (const auto& [id, pose] : poses) newest_poses_[id] = pose;
}

std::map<uint32_t, Pose4Dof> FrontierTracker::placed_poses() const {
  std::map<uint32_t, Pose4Dof> out;
  for (const auto& [id, p] : placed_) out.emplace(id, p.T_O_M);
  return out;
}

bool FrontierTracker::ObservedBy(uint32_t id, const Placement& p,
                                 const Eigen::Vector3d& c_O) const {
  return submaps_.at(id).observed.Observed(grid_.VoxelOf(p.T_M_O * c_O));
}

void FrontierTracker::CountObservations(uint32_t id, const Placement& p, int32_t delta) {
  // The index's cells of the submap cover its observed blocks: nothing outside can be observed.
  for (const voxel::CellIndex& cell : index_.CellsOf(id)) {
    const auto bucket = buckets_.find(cell);
    if (bucket == buckets_.end()) continue;
    for (const voxel::VoxelIndex& v : bucket->second) {
      ++rechecked_;
      if (!ObservedBy(id, p, grid_.Center(v))) continue;
      Entry& entry = entries_.at(v);
      const bool was_unobserved = entry.observers == 0;
      entry.observers += delta;
      if (entry.observers < 0) Die("frontiers: negative observer count");
      if (was_unobserved) unobserved_.erase(v);
      if (entry.observers == 0) unobserved_.insert(v);
    }
  }
}

void FrontierTracker::Place(uint32_t id, const Pose4Dof& T_O_M) {
  const SubmapFrontiers& s = submaps_.at(id);
  Placement p;
  p.T_O_M = T_O_M;
  const Transform T = T_O_M.ToTransform();
  p.T_M_O = T.inverse();
  p.voxels_O.reserve(s.candidates_M.size());
  // Each O voxel belongs to the M voxel its centre falls in (as every other lookup here), so a
  // rotated submap's candidates leave no holes, and a candidate's owners never observe it.
  for (const voxel::VoxelIndex& c : s.candidates_M) {
    const voxel::VoxelIndex landing = grid_.VoxelOf(T * grid_.Center(c));
    for (int32_t dz = -1; dz <= 1; ++dz) {
      for (int32_t dy = -1; dy <= 1; ++dy) {
        for (int32_t dx = -1; dx <= 1; ++dx) {
          const voxel::VoxelIndex v = landing + voxel::VoxelIndex(dx, dy, dz);
          if (grid_.VoxelOf(p.T_M_O * grid_.Center(v)) == c) p.voxels_O.push_back(v);
        }
      }
    }
  }
  std::sort(p.voxels_O.begin(), p.voxels_O.end(), voxel::IndexLess);
  p.voxels_O.erase(std::unique(p.voxels_O.begin(), p.voxels_O.end()), p.voxels_O.end());
  // The candidates already there that this submap observes, then its own (which it does not).
  index_.Insert(id, T_O_M, grid_, s.observed.blocks());
  CountObservations(id, p, +1);
  for (const voxel::VoxelIndex& v : p.voxels_O) {
    const Eigen::Vector3d c_O = grid_.Center(v);
    auto [it, inserted] = entries_.try_emplace(v);
    InsertSorted(it->second.owners, id);
    if (!inserted) continue;
    buckets_[index_.CellOf(c_O)].push_back(v);
    for (uint32_t other : index_.SubmapsAt(c_O)) {
      const auto placed = placed_.find(other);
      if (placed != placed_.end() && ObservedBy(other, placed->second, c_O)) ++it->second.observers;
    }
    ++rechecked_;
    if (it->second.observers == 0) unobserved_.insert(v);
  }
  placed_.insert_or_assign(id, std::move(p));
}

void FrontierTracker::Unplace(uint32_t id) {
  const Placement p = std::move(placed_.at(id));
  placed_.erase(id);
  CountObservations(id, p, -1);
  index_.Remove(id);
  for (const voxel::VoxelIndex& v : p.voxels_O) {
    const auto it = entries_.find(v);
    if (it == entries_.end())
      Die("frontiers: a candidate of submap " + std::to_string(id) + " lost");
    std::vector<uint32_t>& owners = it->second.owners;
    owners.erase(std::remove(owners.begin(), owners.end(), id), owners.end());
    if (!owners.empty()) continue;
    entries_.erase(it);
    const voxel::CellIndex cell = index_.CellOf(grid_.Center(v));
    std::vector<voxel::VoxelIndex>& bucket = buckets_.at(cell);
    const auto slot = std::find(bucket.begin(), bucket.end(), v);
    if (slot == bucket.end()) Die("frontiers: a candidate is missing from its cell");
    *slot = bucket.back();  // order within a cell does not matter: counts commute
    bucket.pop_back();
    if (bucket.empty()) buckets_.erase(cell);
    unobserved_.erase(v);
  }
}

FrontierSet FrontierTracker::Update(const ObservedView* also_observed) {
  FrontierSet out;
  const double max_yaw = config_.reposition_yaw_deg * std::numbers::pi / 180.0;
  std::vector<std::pair<uint32_t, Pose4Dof>> moved;
  for (const auto& [id, p] : placed_) {
    const auto newest = newest_poses_.find(id);
    if (newest == newest_poses_.end()) continue;
    const Pose4Dof delta = p.T_O_M.Inverse() * newest->second;
    if (delta.position().norm() > config_.reposition_distance_m ||
        std::abs(delta.yaw()) > max_yaw) {
      moved.emplace_back(id, newest->second);
    }
  }
  for (const auto& [id, pose] : moved) {
    Unplace(id);
    Place(id, pose);
  }
  out.replaced = moved.size();
  out.rechecked = rechecked_;
  rechecked_ = 0;

  std::vector<voxel::VoxelIndex> active;
  active.reserve(unobserved_.size());
  for (const voxel::VoxelIndex& v : unobserved_) {
    if (also_observed != nullptr && also_observed->Observed(grid_.Center(v))) continue;
    active.push_back(v);
  }
  std::sort(active.begin(), active.end(), voxel::IndexLess);  // a fixed seed order
  out.candidates = entries_.size();
  out.active = active.size();
  for (const std::vector<voxel::VoxelIndex>& group :
       RegionGrow(active, config_.min_cluster_voxels, out.small_clusters)) {
    FrontierCluster cluster = ToCluster(group, grid_);
    for (const voxel::VoxelIndex& v : group) {
      for (uint32_t id : entries_.at(v).owners) InsertSorted(cluster.owners, id);
    }
    out.clusters.push_back(std::move(cluster));
  }
  return out;
}

}  // namespace glocal::frontiers
