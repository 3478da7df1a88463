#include "glocal/frontiers/path_service.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "glocal/common/result.h"
#include "glocal/voxel/queries.h"

namespace glocal::frontiers {

SubmapClearance::SubmapClearance(const voxel::EsdfLayer& esdf) : grid_(esdf.config()) {
  const int32_t voxels = grid_.voxels_per_block();
  const std::vector<voxel::BlockIndex> blocks = esdf.SortedBlocks();
  for (const voxel::BlockIndex& b : blocks) {
    const voxel::EsdfBlock& block = *esdf.Find(b);
    for (int32_t i = 0; i < voxels; ++i) {
      if (block.at(i).state == voxel::VoxelState::kFree) {
        levels_.push_back(block.at(i).conservative_distance_m);
      }
    }
  }
  std::sort(levels_.begin(), levels_.end());
  levels_.erase(std::unique(levels_.begin(), levels_.end()), levels_.end());
  if (levels_.size() > kMaxLevels) {
    // Evenly spaced from 0 to the largest distance, which stays exact.
    const float top = levels_.back();
    exact_ = false;
    levels_.resize(kMaxLevels);
    for (size_t i = 0; i < kMaxLevels; ++i) {
      levels_[i] = top * static_cast<float>(i) / static_cast<float>(kMaxLevels - 1);
    }
    levels_.back() = top;
  }
  for (const voxel::BlockIndex& b : blocks) {
    const voxel::EsdfBlock& block = *esdf.Find(b);
    std::vector<uint8_t> codes(voxels, kUnknown);
    bool any = false;
    for (int32_t i = 0; i < voxels; ++i) {
      const voxel::EsdfVoxel& v = block.at(i);
      if (v.state == voxel::VoxelState::kUnknown) continue;
      any = true;
      if (v.state == voxel::VoxelState::kOccupied) {
        codes[i] = kOccupied;
        continue;
      }
      // The largest level at or below the distance (the distance itself when exact).
      const auto above =
          std::upper_bound(levels_.begin(), levels_.end(), v.conservative_distance_m);
      const size_t level = above == levels_.begin() ? 0 : (above - levels_.begin()) - 1;
      codes[i] = static_cast<uint8_t>(kFree + level);
    }
    if (any) codes_.emplace(b, std::move(codes));
  }
}

uint8_t SubmapClearance::Code(const voxel::VoxelIndex& v) const {
  const auto it = codes_.find(grid_.BlockOf(v));
  if (it == codes_.end()) return kUnknown;
  return it->second[grid_.Linear(grid_.LocalOf(v))];
}

double SubmapClearance::Clearance(const voxel::VoxelIndex& v) const {
  const uint8_t code = Code(v);
  return code >= kFree ? static_cast<double>(levels_[code - kFree]) : 0.0;
}

bool SubmapClearance::Occupied(const voxel::VoxelIndex& v) const { return Code(v) == kOccupied; }

size_t SubmapClearance::MemoryBytes() const {
  return codes_.size() *
             (static_cast<size_t>(grid_.voxels_per_block()) + sizeof(voxel::BlockIndex)) +
         levels_.size() * sizeof(float);
}

SubmapsView::SubmapsView(const std::map<uint32_t, SubmapClearance>& clearances,
                         const std::map<uint32_t, Pose4Dof>& poses,
                         const voxel::SpatialIndex& index, const voxel::Grid& grid)
    : clearances_(clearances), poses_(poses), index_(index), grid_(grid) {}

const std::vector<SubmapsView::Listed>& SubmapsView::SubmapsAt(const Eigen::Vector3d& p_O) const {
  const voxel::CellIndex cell = index_.CellOf(p_O);
  const auto cached = cells_.find(cell);
  if (cached != cells_.end()) return cached->second;
  std::vector<Listed> listed;
  for (uint32_t id : index_.SubmapsAt(p_O)) {
    const auto clearance = clearances_.find(id);
    const auto pose = poses_.find(id);
    if (clearance == clearances_.end() || pose == poses_.end()) continue;
    listed.push_back({&clearance->second, pose->second.ToTransform().inverse()});
  }
  return cells_.emplace(cell, std::move(listed)).first->second;
}

double SubmapsView::ClearanceAt(const Eigen::Vector3d& p_O) const {
  double best = 0.0;
  for (const Listed& s : SubmapsAt(p_O)) {
    best = std::max(best, s.clearance->Clearance(grid_.VoxelOf(s.T_M_O * p_O)));
  }
  return best;
}

bool SubmapsView::SegmentTraversable(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                     double radius_m) const {
  if (!a_O.allFinite() || !b_O.allFinite() || !std::isfinite(radius_m)) return false;
  // As voxel::IsSegmentTraversable, to the bit: its balls, each judged on the voxel containing
  // its centre with the half diagonal added.
  const double h = voxel::HalfDiagonal(grid_);
  return voxel::AllSegmentBalls(
      a_O, b_O, radius_m, 0.5 * grid_.voxel_size(),
      [&](const Eigen::Vector3d& p, double r) { return ClearanceAt(p) >= r + h; });
}

bool SubmapsView::Visible(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O) const {
  if (!a_O.allFinite() || !b_O.allFinite()) return false;
  return voxel::AllSegmentBalls(a_O, b_O, 0.0, 0.5 * grid_.voxel_size(),
                                [&](const Eigen::Vector3d& p, double) {
                                  for (const Listed& s : SubmapsAt(p)) {
                                    if (s.clearance->Occupied(grid_.VoxelOf(s.T_M_O * p))) {
                                      return false;
                                    }
                                  }
                                  return true;
                                });
}

namespace {

PathAnswer Found(GlobalPath path, const PathSearchStats& stats) {
  PathAnswer answer;
  answer.status = PathStatus::kFound;
  answer.path = std::move(path);
  answer.stats = stats;
  return answer;
}

PathAnswer NotFound(PathFailure failure, std::string reason, const PathSearchStats& stats) {
  PathAnswer answer;
  answer.status =
      failure == PathFailure::kNoStartVertex ? PathStatus::kNoStart : PathStatus::kUnreachable;
  answer.reason = std::move(reason);
  answer.stats = stats;
  return answer;
}

PathAnswer FromSearch(PathSearchResult result) {
  if (!result.ok()) return NotFound(result.failure, std::move(result.reason), result.stats);
  return Found(std::move(*result.path), result.stats);
}

PathAnswer Rejected(std::string reason) {
  PathAnswer answer;
  answer.status = PathStatus::kRejected;
  answer.reason = std::move(reason);
  return answer;
}

}  // namespace

void FrontierChoiceConfig::Validate(ConfigErrors& e) const {
  e.Check(ordering == "closest" || ordering == "tour", "ordering", ordering,
          "must be closest or tour");
  e.Check(tour_clusters >= 1 && tour_clusters <= 12, "tour_clusters", tour_clusters,
          "must be in [1, 12]");
}

size_t FirstOfShortestTour(std::span<const double> from_start,
                           const std::vector<std::vector<double>>& between) {
  const size_t n = from_start.size();
  if (n == 0 || n > 12 || between.size() != n) {
    Die("FirstOfShortestTour: needs 1 to 12 goals and an n x n cost table");
  }
  // best[set][last]: the cheapest way from the start through `set` ending at `last`; first
  // remembers where that way began. Among equally cheap ways the lower first index wins.
  const size_t sets = size_t{1} << n;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> best(sets * n, kInf);
  std::vector<uint8_t> first(sets * n, 0);
  for (size_t i = 0; i < n; ++i) {
    best[(size_t{1} << i) * n + i] = from_start[i];
    first[(size_t{1} << i) * n + i] = static_cast<uint8_t>(i);
  }
  for (size_t set = 1; set < sets; ++set) {
    for (size_t last = 0; last < n; ++last) {
      const double cost = best[set * n + last];
      if (!(set >> last & 1) || cost == kInf) continue;
      for (size_t next = 0; next < n; ++next) {
        if (set >> next & 1) continue;
        const size_t to = (set | size_t{1} << next) * n + next;
        const double c = cost + between[last][next];
        if (c < best[to] || (c == best[to] && first[set * n + last] < first[to])) {
          best[to] = c;
          first[to] = first[set * n + last];
        }
      }
    }
  }
  const size_t all = (sets - 1) * n;
  size_t end = 0;
  for (size_t last = 1; last < n; ++last) {
    if (best[all + last] < best[all + end] ||
        (best[all + last] == best[all + end] && first[all + last] < first[all + end])) {
      end = last;
    }
  }
  return first[all + end];
}

PathAnswer AnswerPathRequest(const PathRequest& request, const FrontierSet* frontiers,
                             size_t submaps, const PathSearch& search,
                             const FrontierChoiceConfig& choice) {
  if (!request.start_O.allFinite()) return Rejected("the start is not finite");
  for (const Eigen::Vector3d& a : request.avoid_O) {
    if (!a.allFinite()) return Rejected("a point to avoid is not finite");
  }
  for (const Eigen::Vector3d& x : request.exclude_O) {
    if (!x.allFinite()) return Rejected("a frontier point to exclude is not finite");
  }
  if (!std::isfinite(request.exclude_radius_m) || request.exclude_radius_m < 0.0)
    return Rejected("the exclusion radius is not finite and >= 0");
  if (!request.to_closest_frontier) {
    if (!request.goal_O.allFinite()) return Rejected("the goal is not finite");
    const GoalRegion goal{.id = 0, .points_O = std::span(&request.goal_O, 1)};
    return FromSearch(search.FindPath(request.start_O, goal, request.avoid_O));
  }
  if (frontiers == nullptr || submaps == 0) {
    PathAnswer answer;
    answer.status = PathStatus::kUnreachable;
    answer.reason = frontiers == nullptr ? "no frontier set computed yet"
                                         : "no submap yet: the frontiers are not known";
    return answer;
  }
  if (frontiers->clusters.empty() && !frontiers->explored()) {
    PathAnswer answer;
    answer.status = PathStatus::kUnreachable;
    answer.reason = "the submaps hold no frontier candidate yet";
    return answer;
  }
  if (frontiers->explored()) {
    PathAnswer answer;
    answer.status = PathStatus::kNoFrontierLeft;
    answer.reason = "no frontier left: explored";
    return answer;
  }
  const double radius_sq = request.exclude_radius_m * request.exclude_radius_m;
  const auto excluded = [&](const FrontierCluster& c) {
    return std::any_of(
        request.exclude_O.begin(), request.exclude_O.end(), [&](const Eigen::Vector3d& x) {
          return std::any_of(c.points_O.begin(), c.points_O.end(), [&](const Eigen::Vector3d& p) {
            return (p - x).squaredNorm() <= radius_sq;
          });
        });
  };
  std::vector<GoalRegion> goals;
  goals.reserve(frontiers->clusters.size());
  for (size_t i = 0; i < frontiers->clusters.size(); ++i) {
    if (excluded(frontiers->clusters[i])) continue;
    goals.push_back({.id = static_cast<uint32_t>(i), .points_O = frontiers->clusters[i].points_O});
  }
  if (goals.empty()) {
    PathAnswer answer;
    answer.status = PathStatus::kUnreachable;
    answer.reason = "every frontier left (" + std::to_string(frontiers->clusters.size()) +
                    ") is excluded: path execution gave up on each";
    return answer;
  }
  // The closest frontier is a tour of one.
  const size_t stops = choice.ordering == "tour" ? static_cast<size_t>(choice.tour_clusters) : 1;
  ClosestGoals reached = search.FindClosestGoals(request.start_O, goals, stops, request.avoid_O);
  if (reached.paths.empty()) {
    return NotFound(reached.failure, std::move(reached.reason), reached.stats);
  }
  std::vector<double> from_start;
  for (const GlobalPath& p : reached.paths) from_start.push_back(p.length_m);
  const size_t first = FirstOfShortestTour(from_start, reached.tree_distance_m);
  PathAnswer answer = Found(std::move(reached.paths[first]), reached.stats);
  answer.frontier_id = answer.path.goal_id;
  return answer;
}

}  // namespace glocal::frontiers
