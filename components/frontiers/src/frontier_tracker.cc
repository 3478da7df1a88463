#include "glocal/frontiers/frontier_tracker.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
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

// A set of voxels, one bit per voxel of 16^3 blocks, remembering the block of the last lookup:
// region growing tests 26 neighbours per voxel, nearly all in the block of the one before.
class VoxelBits {
 public:
  explicit VoxelBits(const std::vector<voxel::VoxelIndex>& voxels) {
    for (const voxel::VoxelIndex& v : voxels) {
      const voxel::BlockIndex b = BlockOf(v);
      Words& words = blocks_[b];
      const int32_t i = Bit(v);
      words[i >> 6] |= uint64_t{1} << (i & 63);
    }
  }

  // Removes v; false if it was not in the set.
  bool Erase(const voxel::VoxelIndex& v) {
    Words* words = WordsOf(BlockOf(v));
    if (words == nullptr) return false;
    const int32_t i = Bit(v);
    uint64_t& word = (*words)[i >> 6];
    const uint64_t bit = uint64_t{1} << (i & 63);
    if ((word & bit) == 0) return false;
    word &= ~bit;
    return true;
  }

  // Removes the members among mid - x, mid, mid + x and appends them to `out` in that order.
  // A row of a block is 16 bits of one word: inside the block, one test for all three.
  void TakeRow(const voxel::VoxelIndex& mid, std::vector<voxel::VoxelIndex>& out) {
    const int32_t lx = mid.x() & kMask;
    if (lx == 0 || lx == kMask) {
      for (int32_t dx = -1; dx <= 1; ++dx) {
        const voxel::VoxelIndex v = mid + voxel::VoxelIndex(dx, 0, 0);
        if (Erase(v)) out.push_back(v);
      }
      return;
    }
    Words* words = WordsOf(BlockOf(mid));
    if (words == nullptr) return;
    const int32_t i = Bit(mid) - 1;
    uint64_t& word = (*words)[i >> 6];
    const uint64_t hits = (word >> (i & 63)) & 7u;
    if (hits == 0) return;
    word &= ~(hits << (i & 63));
    for (int32_t dx = -1; dx <= 1; ++dx) {
      if ((hits >> (dx + 1)) & 1u) out.push_back(mid + voxel::VoxelIndex(dx, 0, 0));
    }
  }

 private:
  static constexpr int32_t kShift = 4;  // 16 voxels per block side
  static constexpr int32_t kMask = (1 << kShift) - 1;
  using Words = std::array<uint64_t, (1 << (3 * kShift)) / 64>;

  static voxel::BlockIndex BlockOf(const voxel::VoxelIndex& v) {
    return {v.x() >> kShift, v.y() >> kShift, v.z() >> kShift};
  }
  static int32_t Bit(const voxel::VoxelIndex& v) {
    return (v.x() & kMask) | (v.y() & kMask) << kShift | (v.z() & kMask) << (2 * kShift);
  }

  Words* WordsOf(const voxel::BlockIndex& b) {
    if (!have_block_ || b != block_) {
      const auto it = blocks_.find(b);
      words_ = it == blocks_.end() ? nullptr : &it->second;
      block_ = b;
      have_block_ = true;
    }
    return words_;
  }

  std::unordered_map<voxel::BlockIndex, Words, voxel::IndexHash> blocks_;
  bool have_block_ = false;
  voxel::BlockIndex block_ = voxel::BlockIndex::Zero();
  Words* words_ = nullptr;
};

}  // namespace

void FrontierTrackerConfig::Validate(ConfigErrors& e) const {
  e.Check(min_cluster_voxels >= 1, "min_cluster_voxels", min_cluster_voxels, "must be >= 1");
  e.Check(std::isfinite(reposition_distance_m) && reposition_distance_m >= 0.0,
          "reposition_distance_m", reposition_distance_m, "must be finite and >= 0");
  e.Check(std::isfinite(reposition_yaw_deg) && reposition_yaw_deg >= 0.0, "reposition_yaw_deg",
          reposition_yaw_deg, "must be finite and >= 0");
  const auto corner = [](const std::vector<double>& c) {
    return c.size() == 3 &&
           std::all_of(c.begin(), c.end(), [](double x) { return std::isfinite(x); });
  };
  const auto text = [](const std::vector<double>& c) {
    std::string out = "[";
    for (size_t i = 0; i < c.size(); ++i) out += (i > 0 ? ", " : "") + std::to_string(c[i]);
    return out + "]";
  };
  if (bounds_min_m.empty() != bounds_max_m.empty()) {
    const bool min_missing = bounds_min_m.empty();
    e.Check(false, min_missing ? "bounds_min_m" : "bounds_max_m", std::string("[]"),
            "must be given with the other corner (both empty: unbounded)");
  } else if (!bounds_min_m.empty()) {
    e.Check(corner(bounds_min_m), "bounds_min_m", text(bounds_min_m),
            "must be 3 finite values: x, y, z");
    e.Check(corner(bounds_max_m), "bounds_max_m", text(bounds_max_m),
            "must be 3 finite values: x, y, z");
    if (corner(bounds_min_m) && corner(bounds_max_m)) {
      e.Check(bounds_min_m[0] <= bounds_max_m[0] && bounds_min_m[1] <= bounds_max_m[1] &&
                  bounds_min_m[2] <= bounds_max_m[2],
              "bounds_max_m", text(bounds_max_m), "must be >= bounds_min_m on every axis");
    }
  }
}

Eigen::AlignedBox3d FrontierTrackerConfig::Bounds() const {
  if (bounds_min_m.empty()) {
    const double inf = std::numeric_limits<double>::infinity();
    return Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-inf), Eigen::Vector3d::Constant(inf));
  }
  return Eigen::AlignedBox3d(Eigen::Vector3d(bounds_min_m[0], bounds_min_m[1], bounds_min_m[2]),
                             Eigen::Vector3d(bounds_max_m[0], bounds_max_m[1], bounds_max_m[2]));
}

std::vector<std::vector<voxel::VoxelIndex>> RegionGrow(const std::vector<voxel::VoxelIndex>& voxels,
                                                       int32_t min_voxels, uint64_t& small) {
  VoxelBits unvisited(voxels);
  std::vector<std::vector<voxel::VoxelIndex>> groups;
  std::vector<voxel::VoxelIndex> group;
  for (const voxel::VoxelIndex& seed : voxels) {
    if (!unvisited.Erase(seed)) continue;
    // The group is its own breadth-first queue: voxels are appended as they are met.
    group.clear();
    group.push_back(seed);
    for (size_t next = 0; next < group.size(); ++next) {
      const voxel::VoxelIndex v = group[next];
      for (int32_t dz = -1; dz <= 1; ++dz) {
        for (int32_t dy = -1; dy <= 1; ++dy) {
          unvisited.TakeRow(v + voxel::VoxelIndex(0, dy, dz), group);
        }
      }
    }
    if (static_cast<int64_t>(group.size()) < min_voxels) {
      ++small;
      continue;
    }
    groups.push_back(group);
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
  bounds_ = config_.Bounds();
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
  Place(id, newest != newest_poses_.end() ? newest->second : submaps_.at(id).T_O_M_odometry,
        /*search=*/true);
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

std::vector<FrontierTracker::Observer> FrontierTracker::ObserversAt(
    const Eigen::Vector3d& c_O, const std::vector<uint32_t>& moved) const {
  std::vector<Observer> out;
  for (uint32_t id : index_.SubmapsAt(c_O)) {
    const auto placed = placed_.find(id);
    if (placed == placed_.end()) continue;
    out.push_back({.id = id,
                   .placement = &placed->second,
                   .observed = ObservedMask::Lookup(submaps_.at(id).observed),
                   .moved = std::binary_search(moved.begin(), moved.end(), id)});
  }
  return out;
}

uint32_t FrontierTracker::FirstWitness(std::vector<Observer>& observers, const Eigen::Vector3d& c_O,
                                       uint32_t owner, bool moved_only) {
  // Outward from the owner's place in id order: i0, i0 - 1, i0 + 1, i0 - 2, ...
  const auto begin = std::lower_bound(observers.begin(), observers.end(), owner,
                                      [](const Observer& o, uint32_t id) { return o.id < id; });
  const int64_t n = static_cast<int64_t>(observers.size());
  const int64_t i0 = begin - observers.begin();
  for (int64_t k = 0; k < 2 * n; ++k) {
    const int64_t i = k % 2 == 0 ? i0 + k / 2 : i0 - 1 - k / 2;
    if (i < 0 || i >= n) continue;
    Observer& o = observers[static_cast<size_t>(i)];
    if (o.id == owner || (moved_only && !o.moved)) continue;
    ++rechecked_;
    if (o.observed.Observed(grid_.VoxelOf(o.placement->T_M_O * c_O))) return o.id;
  }
  return kNoWitness;
}

void FrontierTracker::WitnessBy(uint32_t id, const Placement& p) {
  // The index's cells of the submap cover its observed blocks: nothing outside can be observed.
  ObservedMask::Lookup observed(submaps_.at(id).observed);
  for (const voxel::CellIndex& cell : index_.CellsOf(id)) {
    const auto bucket = buckets_.find(cell);
    if (bucket == buckets_.end()) continue;
    for (Member& m : bucket->second) {
      if (m.witness != kNoWitness) continue;
      ++rechecked_;
      const voxel::VoxelIndex& v = entries_[m.slot].voxel;
      if (!observed.Observed(grid_.VoxelOf(p.T_M_O * grid_.Center(v)))) continue;
      m.witness = id;
      unobserved_.erase(v);
    }
  }
}

void FrontierTracker::Rewitness(const std::vector<uint32_t>& moved,
                                std::vector<voxel::CellIndex> cells) {
  std::sort(cells.begin(), cells.end(), voxel::IndexLess);
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  const auto was_moved = [&moved](uint32_t id) {
    return std::binary_search(moved.begin(), moved.end(), id);
  };
  for (const voxel::CellIndex& cell : cells) {
    const auto bucket = buckets_.find(cell);
    if (bucket == buckets_.end()) continue;
    std::vector<Observer> observers;
    bool have_observers = false;
    for (Member& m : bucket->second) {
      const bool none = m.witness == kNoWitness;
      if (!none && m.witness != kPending && !was_moved(m.witness)) continue;
      const Entry& entry = entries_[m.slot];
      const Eigen::Vector3d c_O = grid_.Center(entry.voxel);
      if (!have_observers) {  // the cell's placed submaps, looked up once
        observers = ObserversAt(c_O, moved);
        have_observers = true;
      }
      m.witness = FirstWitness(observers, c_O, entry.owners.front(), /*moved_only=*/none);
      if (m.witness == kNoWitness) {
        unobserved_.insert(entry.voxel);
      } else {
        unobserved_.erase(entry.voxel);
      }
    }
  }
}

void FrontierTracker::Place(uint32_t id, const Pose4Dof& T_O_M, bool search) {
  const SubmapFrontiers& s = submaps_.at(id);
  Placement p;
  p.T_O_M = T_O_M;
  const Transform T = T_O_M.ToTransform();
  p.T_M_O = T.inverse();
  p.voxels_O.reserve(s.candidates_M.size());
  // Each O voxel belongs to the M voxel its centre falls in (as every other lookup here), so a
  // rotated submap's candidates leave no holes, and a candidate's owners never observe it. The
  // 27 O voxels around where a candidate lands are its possible preimages; their centres in M
  // are the landing voxel's plus fixed steps.
  std::array<Eigen::Vector3d, 27> steps_M;
  for (int32_t k = 0; k < 27; ++k) {
    const Eigen::Vector3d d(k % 3 - 1, (k / 3) % 3 - 1, k / 9 - 1);
    steps_M[k] = p.T_M_O.linear() * (d * grid_.voxel_size());
  }
  for (const voxel::VoxelIndex& c : s.candidates_M) {
    const voxel::VoxelIndex landing = grid_.VoxelOf(T * grid_.Center(c));
    const Eigen::Vector3d landing_M = p.T_M_O * grid_.Center(landing);
    for (int32_t k = 0; k < 27; ++k) {
      if (grid_.VoxelOf(landing_M + steps_M[k]) == c) {
        p.voxels_O.push_back(landing + voxel::VoxelIndex(k % 3 - 1, (k / 3) % 3 - 1, k / 9 - 1));
      }
    }
  }
  std::sort(p.voxels_O.begin(), p.voxels_O.end(), voxel::IndexLess);
  p.voxels_O.erase(std::unique(p.voxels_O.begin(), p.voxels_O.end()), p.voxels_O.end());
  // The candidates already there that nothing observed yet and this submap observes, then its
  // own (which it does not).
  index_.Insert(id, T_O_M, grid_, s.observed.blocks());
  if (search) WitnessBy(id, p);
  // A new candidate's witness is searched among the placed submaps of its cell (this one is
  // not placed yet), each cell's looked up once.
  std::unordered_map<voxel::CellIndex, std::vector<Observer>, voxel::IndexHash> observers_in;
  for (const voxel::VoxelIndex& v : p.voxels_O) {
    const auto [it, inserted] = slot_of_.try_emplace(v, 0);
    if (!inserted) {
      InsertSorted(entries_[it->second].owners, id);
      continue;
    }
    if (free_slots_.empty()) {
      it->second = static_cast<uint32_t>(entries_.size());
      entries_.emplace_back();
    } else {
      it->second = free_slots_.back();
      free_slots_.pop_back();
    }
    Entry& entry = entries_[it->second];
    entry.voxel = v;
    entry.owners.assign(1, id);
    const Eigen::Vector3d c_O = grid_.Center(v);
    const voxel::CellIndex here = index_.CellOf(c_O);
    std::vector<Member>& bucket = buckets_[here];
    entry.bucket_slot = static_cast<uint32_t>(bucket.size());
    bucket.push_back({.slot = it->second, .witness = kPending});
    if (!search) {
      pending_cells_.push_back(here);
      continue;
    }
    auto observers = observers_in.find(here);
    if (observers == observers_in.end()) {
      observers = observers_in.emplace(here, ObserversAt(c_O)).first;
    }
    bucket.back().witness = FirstWitness(observers->second, c_O, id);
    if (bucket.back().witness == kNoWitness) unobserved_.insert(v);
  }
  placed_.insert_or_assign(id, std::move(p));
}

void FrontierTracker::Unplace(uint32_t id) {
  const Placement p = std::move(placed_.at(id));
  placed_.erase(id);
  index_.Remove(id);
  for (const voxel::VoxelIndex& v : p.voxels_O) {
    const auto it = slot_of_.find(v);
    if (it == slot_of_.end())
      Die("frontiers: a candidate of submap " + std::to_string(id) + " lost");
    const uint32_t slot = it->second;
    Entry& entry = entries_[slot];
    std::vector<uint32_t>& owners = entry.owners;
    owners.erase(std::remove(owners.begin(), owners.end(), id), owners.end());
    if (!owners.empty()) continue;
    const voxel::CellIndex cell = index_.CellOf(grid_.Center(v));
    std::vector<Member>& bucket = buckets_.at(cell);
    if (entry.bucket_slot >= bucket.size() || bucket[entry.bucket_slot].slot != slot) {
      Die("frontiers: a candidate is missing from its cell");
    }
    // Order within a cell does not matter: witnesses are per candidate.
    bucket[entry.bucket_slot] = bucket.back();
    entries_[bucket.back().slot].bucket_slot = entry.bucket_slot;
    bucket.pop_back();
    if (bucket.empty()) buckets_.erase(cell);
    unobserved_.erase(v);
    slot_of_.erase(it);
    free_slots_.push_back(slot);
  }
}

bool FrontierTracker::ObservedByASubmap(const voxel::VoxelIndex& v_O) const {
  const Eigen::Vector3d c_O = grid_.Center(v_O);
  for (uint32_t id : index_.SubmapsAt(c_O)) {
    const auto p = placed_.find(id);
    if (p == placed_.end()) continue;
    if (submaps_.at(id).observed.Observed(grid_.VoxelOf(p->second.T_M_O * c_O))) return true;
  }
  return false;
}

FrontierSet FrontierTracker::Update(const ObservedView* also_observed,
                                    std::span<const voxel::VoxelIndex> window_candidates_O) {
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
  // All moved ones out, all back in, then one witness search per candidate they touched (not
  // one per submap that moved: a submap taken out before its witness moved would search twice).
  std::vector<uint32_t> moved_ids;
  std::vector<voxel::CellIndex> cells;
  for (const auto& [id, pose] : moved) {
    moved_ids.push_back(id);  // sorted: placed_ is
    const std::vector<voxel::CellIndex>& before = index_.CellsOf(id);
    cells.insert(cells.end(), before.begin(), before.end());
    Unplace(id);
  }
  for (const auto& [id, pose] : moved) {
    Place(id, pose, /*search=*/false);
    const std::vector<voxel::CellIndex>& after = index_.CellsOf(id);
    cells.insert(cells.end(), after.begin(), after.end());
  }
  cells.insert(cells.end(), pending_cells_.begin(), pending_cells_.end());
  pending_cells_.clear();
  if (!moved.empty()) Rewitness(moved_ids, std::move(cells));
  out.replaced = moved.size();
  out.rechecked = rechecked_;
  rechecked_ = 0;

  std::vector<voxel::VoxelIndex> active;
  active.reserve(unobserved_.size());
  for (const voxel::VoxelIndex& v : unobserved_) {
    if (!bounds_.contains(grid_.Center(v))) continue;
    if (also_observed != nullptr && also_observed->Observed(grid_.Center(v))) continue;
    active.push_back(v);
  }
  out.candidates = slot_of_.size();
  for (const voxel::VoxelIndex& v : window_candidates_O) {
    if (!bounds_.contains(grid_.Center(v))) continue;
    if (slot_of_.contains(v) || ObservedByASubmap(v)) continue;
    if (also_observed != nullptr && also_observed->Observed(grid_.Center(v))) continue;
    active.push_back(v);
    ++out.window_candidates;
  }
  out.candidates += out.window_candidates;
  // Distinct: the window's are distinct and none is a stored candidate.
  std::sort(active.begin(), active.end(), voxel::IndexLess);  // a fixed seed order
  out.active = active.size();
  for (const std::vector<voxel::VoxelIndex>& group :
       RegionGrow(active, config_.min_cluster_voxels, out.small_clusters)) {
    FrontierCluster cluster = ToCluster(group, grid_);
    for (const voxel::VoxelIndex& v : group) {
      const auto slot = slot_of_.find(v);
      if (slot == slot_of_.end()) continue;  // the window's: no submap owns it yet
      for (uint32_t id : entries_[slot->second].owners) InsertSorted(cluster.owners, id);
    }
    out.clusters.push_back(std::move(cluster));
  }
  return out;
}

}  // namespace glocal::frontiers
