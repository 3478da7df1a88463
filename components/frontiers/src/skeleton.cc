#include "glocal/frontiers/skeleton.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <unordered_map>

#include "glocal/common/result.h"
#include "glocal/voxel/queries.h"

namespace glocal::frontiers {
namespace {

using voxel::UnknownSpace;
using voxel::VoxelIndex;

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

// Radius queries over this many cells fall back to scanning every bucket.
constexpr double kMaxQueryCells = 4096.0;

Eigen::Vector3i CellOf(const VoxelIndex& v, int32_t cell_voxels) {
  return {voxel::FloorDiv(v.x(), cell_voxels), voxel::FloorDiv(v.y(), cell_voxels),
          voxel::FloorDiv(v.z(), cell_voxels)};
}

struct Candidate {
  VoxelIndex voxel;
  Eigen::Vector3i cell;
  float clearance_m;
  int64_t centre_distance;  // squared distance to the cell centre, in half voxels
};

uint32_t FindRoot(std::vector<uint32_t>& parent, uint32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

// The candidates of every allocated ESDF block, sorted by cell, then voxel (IndexLess).
std::vector<Candidate> FindCandidates(const voxel::EsdfLayer& esdf, double radius_m,
                                      int32_t cell_voxels) {
  const voxel::Grid& grid = esdf.grid();
  std::vector<Candidate> out;
  for (const voxel::BlockIndex& b : esdf.SortedBlocks()) {
    const voxel::EsdfBlock& block = *esdf.Find(b);
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      const VoxelIndex v = grid.GlobalOf(b, grid.Unlinear(i));
      if (!voxel::IsSphereTraversable(esdf, grid.Center(v), radius_m,
                                      UnknownSpace::kConservative)) {
        continue;
      }
      const Eigen::Vector3i cell = CellOf(v, cell_voxels);
      // Doubled coordinates keep the centre of an even cell on the integer lattice.
      const Eigen::Matrix<int64_t, 3, 1> offset =
          (2 * v - (2 * cell_voxels * cell + Eigen::Vector3i::Constant(cell_voxels - 1)))
              .cast<int64_t>();
      out.push_back({v, cell, block.at(i).conservative_distance_m, offset.squaredNorm()});
    }
  }
  std::sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) {
    if (a.cell != b.cell) return voxel::IndexLess(a.cell, b.cell);
    return voxel::IndexLess(a.voxel, b.voxel);
  });
  return out;
}

// Better vertex first: more clearance, then nearer the cell centre, then IndexLess (the order of
// the candidates, which breaks the remaining ties since indices are distinct).
bool BetterVertex(const Candidate& a, const Candidate& b) {
  if (a.clearance_m != b.clearance_m) return a.clearance_m > b.clearance_m;
  return a.centre_distance < b.centre_distance;
}

}  // namespace

void SkeletonConfig::Validate(ConfigErrors& e) const {
  e.Check(std::isfinite(robot_radius_m) && robot_radius_m > 0.0 && robot_radius_m <= 10.0,
          "robot_radius_m", robot_radius_m, "must be in (0, 10]");
  e.Check(std::isfinite(vertex_spacing_m) && vertex_spacing_m > 0.0 && vertex_spacing_m <= 10.0,
          "vertex_spacing_m", vertex_spacing_m, "must be in (0, 10]");
  // The upper bound keeps the edge search to a few cells around each vertex.
  e.Check(std::isfinite(max_edge_length_m) && max_edge_length_m >= vertex_spacing_m &&
              max_edge_length_m <= 4.0 * vertex_spacing_m,
          "max_edge_length_m", max_edge_length_m,
          "must be in [vertex_spacing_m, 4 * vertex_spacing_m]");
}

SkeletonGraph::SkeletonGraph(std::vector<SkeletonVertex> vertices,
                             std::span<const std::pair<uint32_t, uint32_t>> edges,
                             double robot_radius_m)
    : vertices_(std::move(vertices)), robot_radius_m_(robot_radius_m) {
  const size_t n = vertices_.size();
  if (n >= kNone) Die("SkeletonGraph: too many vertices");
  std::vector<std::pair<uint32_t, uint32_t>> directed;
  directed.reserve(2 * edges.size());
  for (const auto& [a, b] : edges) {
    if (a >= n || b >= n || a == b) {
      Die("SkeletonGraph: edge (" + std::to_string(a) + ", " + std::to_string(b) +
          ") is a self-loop or out of range for " + std::to_string(n) + " vertices");
    }
    directed.emplace_back(a, b);
    directed.emplace_back(b, a);
  }
  std::sort(directed.begin(), directed.end());
  directed.erase(std::unique(directed.begin(), directed.end()), directed.end());
  row_begin_.assign(n + 1, 0);
  edges_.reserve(directed.size());
  for (const auto& [a, b] : directed) {
    ++row_begin_[a + 1];
    edges_.push_back({b, (vertices_[a].p_M - vertices_[b].p_M).norm()});
  }
  std::partial_sum(row_begin_.begin(), row_begin_.end(), row_begin_.begin());

  std::vector<std::pair<Eigen::Vector3i, uint32_t>> keyed;
  keyed.reserve(n);
  for (uint32_t v = 0; v < n; ++v) {
    keyed.emplace_back((vertices_[v].p_M / kBucketSizeM).array().floor().cast<int32_t>(), v);
  }
  std::sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) {
    if (a.first != b.first) return voxel::IndexLess(a.first, b.first);
    return a.second < b.second;
  });
  bucket_vertices_.reserve(n);
  for (const auto& [cell, v] : keyed) {
    if (buckets_.empty() || buckets_.back().cell != cell) {
      const auto at = static_cast<uint32_t>(bucket_vertices_.size());
      buckets_.push_back({cell, at, at});
    }
    bucket_vertices_.push_back(v);
    ++buckets_.back().end;
  }
}

std::vector<uint32_t> SkeletonGraph::VerticesWithin(const Eigen::Vector3d& p_M, double radius_m,
                                                    size_t max_count) const {
  if (!p_M.allFinite() || !std::isfinite(radius_m) || radius_m < 0.0) {
    Die("SkeletonGraph::VerticesWithin: point and radius must be finite, radius >= 0");
  }
  const double r2 = radius_m * radius_m;
  std::vector<std::pair<double, uint32_t>> found;
  const auto visit = [&](const Bucket& bucket) {
    for (uint32_t i = bucket.begin; i < bucket.end; ++i) {
      const uint32_t v = bucket_vertices_[i];
      const double d2 = (vertices_[v].p_M - p_M).squaredNorm();
      if (d2 <= r2) found.emplace_back(d2, v);
    }
  };
  const Eigen::Vector3i lo =
      ((p_M.array() - radius_m) / kBucketSizeM).floor().cast<int32_t>().matrix();
  const Eigen::Vector3i hi =
      ((p_M.array() + radius_m) / kBucketSizeM).floor().cast<int32_t>().matrix();
  const Eigen::Array3d extent = (hi - lo).cast<double>().array() + 1.0;
  if (extent.prod() > std::min(kMaxQueryCells, static_cast<double>(buckets_.size()))) {
    for (const Bucket& bucket : buckets_) visit(bucket);
  } else {
    for (int32_t z = lo.z(); z <= hi.z(); ++z) {
      for (int32_t y = lo.y(); y <= hi.y(); ++y) {
        for (int32_t x = lo.x(); x <= hi.x(); ++x) {
          const Eigen::Vector3i cell(x, y, z);
          const auto it = std::lower_bound(buckets_.begin(), buckets_.end(), cell,
                                           [](const Bucket& b, const Eigen::Vector3i& c) {
                                             return voxel::IndexLess(b.cell, c);
                                           });
          if (it != buckets_.end() && it->cell == cell) visit(*it);
        }
      }
    }
  }
  const size_t n = std::min(found.size(), max_count);
  std::partial_sort(found.begin(), found.begin() + static_cast<std::ptrdiff_t>(n), found.end());
  std::vector<uint32_t> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) out.push_back(found[i].second);
  return out;
}

std::vector<uint32_t> SkeletonGraph::Components() const {
  std::vector<uint32_t> component(vertices_.size(), kNone);
  uint32_t next = 0;
  std::vector<uint32_t> stack;
  for (uint32_t seed = 0; seed < vertices_.size(); ++seed) {
    if (component[seed] != kNone) continue;
    component[seed] = next;
    stack.push_back(seed);
    while (!stack.empty()) {
      const uint32_t v = stack.back();
      stack.pop_back();
      for (const SkeletonEdge& e : Neighbours(v)) {
        if (component[e.to] == kNone) {
          component[e.to] = next;
          stack.push_back(e.to);
        }
      }
    }
    ++next;
  }
  return component;
}

namespace {

// The steps of BuildSkeleton (see the header), sharing the candidates and the vertices so far.
class SkeletonBuilder {
 public:
  SkeletonBuilder(const voxel::EsdfLayer& esdf, const SkeletonConfig& config)
      : esdf_(esdf),
        grid_(esdf.grid()),
        config_(config),
        cell_voxels_(std::max<int32_t>(1, static_cast<int32_t>(std::lround(
                                              config.vertex_spacing_m * grid_.inv_voxel_size())))) {
    // IsSegmentTraversable checks its samples at r plus up to half its spacing (<= voxel / 2).
    const double segment_margin = 0.25 * grid_.voxel_size();
    candidates_ = FindCandidates(esdf, config.robot_radius_m + segment_margin, cell_voxels_);
    cover_.assign(candidates_.size(), kNone);
    vertex_at_.assign(candidates_.size(), kNone);
  }

  SkeletonGraph Build(SkeletonStats* stats) {
    Cover();
    const size_t cover_vertices = vertices_.size();
    Connect();
    Bridge();
    SkeletonGraph graph(std::move(vertices_), edges_, config_.robot_radius_m);
    if (stats != nullptr) {
      stats->candidate_voxels = candidates_.size();
      stats->cover_vertices = cover_vertices;
      stats->bridge_vertices = graph.num_vertices() - cover_vertices;
      const std::vector<uint32_t> components = graph.Components();
      stats->components =
          components.empty() ? 0 : *std::max_element(components.begin(), components.end()) + 1;
    }
    return graph;
  }

 private:
  Eigen::Vector3d Centre(size_t candidate) const {
    return grid_.Center(candidates_[candidate].voxel);
  }
  bool Traversable(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    return voxel::IsSegmentTraversable(esdf_, a, b, config_.robot_radius_m,
                                       UnknownSpace::kConservative);
  }
  uint32_t AddVertex(size_t candidate) {
    const auto id = static_cast<uint32_t>(vertices_.size());
    vertices_.push_back({Centre(candidate), candidates_[candidate].clearance_m});
    vertex_cells_.push_back(candidates_[candidate].cell);
    vertex_at_[candidate] = id;
    return id;
  }

  // Step 2, cell by cell (the candidates are grouped by cell, so the vertices are too).
  void Cover() {
    const double cover_sq = config_.vertex_spacing_m * config_.vertex_spacing_m;
    std::vector<size_t> remaining;
    std::vector<size_t> kept;
    for (size_t begin = 0; begin < candidates_.size();) {
      size_t end = begin;
      while (end < candidates_.size() && candidates_[end].cell == candidates_[begin].cell) ++end;
      remaining.resize(end - begin);
      std::iota(remaining.begin(), remaining.end(), begin);
      while (!remaining.empty()) {
        size_t best = remaining.front();
        for (size_t i : remaining) {
          if (BetterVertex(candidates_[i], candidates_[best])) best = i;
        }
        const uint32_t id = AddVertex(best);
        const Eigen::Vector3d p = Centre(best);
        cover_[best] = id;
        kept.clear();
        for (size_t i : remaining) {
          if (i == best) continue;
          const Eigen::Vector3d q = Centre(i);
          if ((q - p).squaredNorm() <= cover_sq && Traversable(p, q)) {
            cover_[i] = id;
          } else {
            kept.push_back(i);
          }
        }
        remaining.swap(kept);
      }
      begin = end;
    }
  }

  // Step 3: each pair of vertices within reach is tried once, from its IndexLess-first cell.
  void Connect() {
    const size_t n = vertices_.size();
    const double cell_m = cell_voxels_ * grid_.voxel_size();
    const auto reach = static_cast<int32_t>(std::ceil(config_.max_edge_length_m / cell_m));
    const double max_edge_sq = config_.max_edge_length_m * config_.max_edge_length_m;
    for (uint32_t u = 0; u < n; ++u) {
      for (int32_t dz = -reach; dz <= reach; ++dz) {
        for (int32_t dy = -reach; dy <= reach; ++dy) {
          for (int32_t dx = -reach; dx <= reach; ++dx) {
            const Eigen::Vector3i cell = vertex_cells_[u] + Eigen::Vector3i(dx, dy, dz);
            if (voxel::IndexLess(cell, vertex_cells_[u])) continue;
            const auto first =
                static_cast<uint32_t>(std::lower_bound(vertex_cells_.begin(), vertex_cells_.end(),
                                                       cell, voxel::IndexLess) -
                                      vertex_cells_.begin());
            for (uint32_t w = std::max(first, u + 1); w < n && vertex_cells_[w] == cell; ++w) {
              if ((vertices_[u].p_M - vertices_[w].p_M).squaredNorm() <= max_edge_sq &&
                  Traversable(vertices_[u].p_M, vertices_[w].p_M)) {
                edges_.emplace_back(u, w);
              }
            }
          }
        }
      }
    }
  }

  // Step 4, over the candidates in IndexLess order.
  void Bridge() {
    std::unordered_map<VoxelIndex, size_t, voxel::IndexHash> candidate_of;  // lookups only
    candidate_of.reserve(candidates_.size());
    for (size_t i = 0; i < candidates_.size(); ++i) candidate_of.emplace(candidates_[i].voxel, i);
    parent_.resize(vertices_.size());
    std::iota(parent_.begin(), parent_.end(), 0u);
    for (const auto& [a, b] : edges_) Unite(a, b);

    std::vector<Eigen::Vector3i> forward;  // half of the 18-neighbourhood, one of each +- pair
    for (int32_t dz = -1; dz <= 1; ++dz) {
      for (int32_t dy = -1; dy <= 1; ++dy) {
        for (int32_t dx = -1; dx <= 1; ++dx) {
          const Eigen::Vector3i o(dx, dy, dz);
          const int32_t l1 = o.cwiseAbs().sum();
          if (l1 <= 2 && voxel::IndexLess(Eigen::Vector3i::Zero(), o)) forward.push_back(o);
        }
      }
    }
    std::vector<size_t> by_voxel(candidates_.size());
    std::iota(by_voxel.begin(), by_voxel.end(), size_t{0});
    std::sort(by_voxel.begin(), by_voxel.end(), [&](size_t a, size_t b) {
      return voxel::IndexLess(candidates_[a].voxel, candidates_[b].voxel);
    });
    for (size_t a : by_voxel) {
      for (const Eigen::Vector3i& o : forward) {
        const auto it = candidate_of.find(candidates_[a].voxel + o);
        if (it == candidate_of.end()) continue;
        const size_t b = it->second;
        if (FindRoot(parent_, cover_[a]) == FindRoot(parent_, cover_[b])) continue;
        // Adjacent candidates clear r plus the margin, so this holds by the query's sampling;
        // checked all the same, so the graph's guarantee never rests on that reasoning.
        if (!Traversable(Centre(a), Centre(b))) continue;
        const uint32_t va = BridgeVertex(a);
        const uint32_t vb = BridgeVertex(b);
        edges_.emplace_back(va, vb);
        Unite(va, vb);
      }
    }
  }

  // The vertex at a candidate, added with an edge to its cover vertex (a segment the cover
  // checked) if there is none yet.
  uint32_t BridgeVertex(size_t candidate) {
    if (vertex_at_[candidate] != kNone) return vertex_at_[candidate];
    const uint32_t id = AddVertex(candidate);
    parent_.push_back(id);
    edges_.emplace_back(cover_[candidate], id);
    Unite(cover_[candidate], id);
    return id;
  }

  void Unite(uint32_t a, uint32_t b) {
    const uint32_t ra = FindRoot(parent_, a);
    const uint32_t rb = FindRoot(parent_, b);
    if (ra != rb) parent_[std::max(ra, rb)] = std::min(ra, rb);
  }

  const voxel::EsdfLayer& esdf_;
  const voxel::Grid& grid_;
  const SkeletonConfig& config_;
  const int32_t cell_voxels_;
  std::vector<Candidate> candidates_;
  std::vector<uint32_t> cover_;      // per candidate: the vertex that covers it
  std::vector<uint32_t> vertex_at_;  // per candidate: the vertex placed on it, or kNone
  std::vector<SkeletonVertex> vertices_;
  std::vector<Eigen::Vector3i> vertex_cells_;
  std::vector<std::pair<uint32_t, uint32_t>> edges_;
  std::vector<uint32_t> parent_;  // union-find over the vertices (step 4)
};

}  // namespace

SkeletonGraph BuildSkeleton(const voxel::EsdfLayer& esdf_M, const SkeletonConfig& config,
                            SkeletonStats* stats) {
  const ConfigErrors errors = ValidateConfig(config, "skeleton");
  if (!errors.ok()) Die("invalid SkeletonConfig:\n" + errors.ToString());
  return SkeletonBuilder(esdf_M, config).Build(stats);
}

}  // namespace glocal::frontiers
