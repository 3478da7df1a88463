#pragma once

// Per-submap traversability skeletons for the global planner (paper §"Global Planning",
// reference §8.1), computed once from a finished submap's ESDF in its own frame M, so a skeleton
// moves with its submap when the pose graph moves it.
//
// Not a GVD (whose vertices exist only where two obstacles are within the ESDF's range, so the
// original left gaps in spaces wider than ~4 m, reference §12 item 10) but a cover of the free
// space by straight, checked segments:
//   1. Candidates: the voxels whose centre clears robot_radius_m plus the segment margin under
//      the conservative policy (unknown space is an obstacle). The margin is the most that
//      voxel::IsSegmentTraversable inflates its radius by (a quarter voxel), so a straight
//      traversable segment can end at any candidate.
//   2. Vertices: the space is cut into cubic cells of about vertex_spacing_m. In each cell the
//      candidate with the largest clearance (ties: nearest the cell centre, then IndexLess)
//      becomes a vertex; it covers every candidate of the cell within vertex_spacing_m that it
//      reaches by a traversable straight segment. Uncovered candidates repeat the step, so a
//      cell split by an obstacle gets one vertex per side.
//   3. Edges: vertex pairs at most max_edge_length_m apart whose straight segment is traversable.
//   4. Bridges: wherever two 18-adjacent candidates are covered by vertices that are still in
//      different components, both candidates become vertices joined by the chain
//      vertex - candidate - candidate - vertex (each link a traversable segment).
// Guarantees: every vertex and every edge is traversable with voxel::IsSphereTraversable /
// IsSegmentTraversable at robot_radius_m under kConservative; every candidate is within
// vertex_spacing_m of a vertex it reaches by a traversable straight segment; candidates that are
// 18-connected lie in one connected component of the graph. The result depends only on the
// ESDF's voxels and the config (blocks in SortedBlocks order), never on hash order.
//
// Cost: O(voxels) for the candidates, O(candidates x cover rounds x segment samples) for the
// cover (a cell of 5^3 voxels, segments of at most vertex_spacing_m), O(vertices x vertices
// within max_edge_length_m x segment samples) for the edges; linear in the submap's volume.

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/voxel/grid.h"
#include "glocal/voxel/voxels.h"

namespace glocal::frontiers {

struct SkeletonConfig {
  // Radius of the sphere every vertex and edge must clear (maze 0.9 m; tunnels use 1.2 m). Must
  // be at least the global path search's radius, or its edges fail the search's own checks
  // (the original's GVD radius 1.0 m vs A* 1.1 m, reference §12 item 10).
  double robot_radius_m = 0.9;
  // Cell edge, rounded to whole voxels (at least one), and the farthest a vertex covers.
  double vertex_spacing_m = 1.0;
  // Longest edge; at least vertex_spacing_m so that neighbouring cells can be joined.
  double max_edge_length_m = 2.0;

  template <class V>
  void VisitFields(V& v) {
    v("robot_radius_m", robot_radius_m, "vertices and edges clear a sphere of this radius");
    v("vertex_spacing_m", vertex_spacing_m,
      "cell edge of the vertex cover; every traversable voxel is this close to a vertex");
    v("max_edge_length_m", max_edge_length_m, "longest straight edge between vertices");
  }
  void Validate(ConfigErrors& e) const;
};

struct SkeletonVertex {
  Eigen::Vector3d p_M = Eigen::Vector3d::Zero();  // a voxel centre
  // Conservative ESDF distance of the voxel (unknown space counts as obstacle), clamped to the
  // ESDF's max distance.
  float clearance_m = 0.0f;
};

struct SkeletonEdge {
  uint32_t to = 0;
  double length_m = 0.0;
};

// An undirected graph of vertices in M with their edges in compressed rows, and a bucket grid
// for radius queries. Immutable once built.
class SkeletonGraph {
 public:
  // An empty graph.
  SkeletonGraph() = default;
  // Builds the rows from undirected edges (pairs of vertex indices, either order; duplicates are
  // merged). Self-loops and indices out of range are invariant violations (abort).
  // robot_radius_m: the radius the vertices and edges were checked with.
  SkeletonGraph(std::vector<SkeletonVertex> vertices,
                std::span<const std::pair<uint32_t, uint32_t>> edges, double robot_radius_m);

  const std::vector<SkeletonVertex>& vertices() const { return vertices_; }
  const SkeletonVertex& vertex(uint32_t v) const { return vertices_[v]; }
  size_t num_vertices() const { return vertices_.size(); }
  size_t num_edges() const { return edges_.size() / 2; }
  bool empty() const { return vertices_.empty(); }
  double robot_radius_m() const { return robot_radius_m_; }

  // The edges of v, sorted by neighbour index.
  std::span<const SkeletonEdge> Neighbours(uint32_t v) const {
    return {edges_.data() + row_begin_[v], edges_.data() + row_begin_[v + 1]};
  }

  // Vertices within radius_m of p_M (inclusive), by distance, ties by index; only the nearest
  // max_count of them if given. O(vertices in the buckets the ball touches).
  std::vector<uint32_t> VerticesWithin(const Eigen::Vector3d& p_M, double radius_m,
                                       size_t max_count = SIZE_MAX) const;

  // Connected component of every vertex, numbered 0.. in order of their smallest vertex.
  std::vector<uint32_t> Components() const;

 private:
  struct Bucket {
    Eigen::Vector3i cell;
    uint32_t begin;  // into bucket_vertices_
    uint32_t end;
  };

  std::vector<SkeletonVertex> vertices_;
  std::vector<uint32_t> row_begin_{0};  // vertices + 1 entries
  std::vector<SkeletonEdge> edges_;     // both directions
  double robot_radius_m_ = 0.0;
  // Radius queries look at a few buckets of this edge (about the linking distance).
  static constexpr double kBucketSizeM = 2.0;

  // Vertices bucketed by cubic cells of kBucketSizeM, buckets in IndexLess order.
  std::vector<Bucket> buckets_;
  std::vector<uint32_t> bucket_vertices_;
};

// What a skeleton build found, for logs and tests.
struct SkeletonStats {
  size_t candidate_voxels = 0;  // voxels that clear the radius plus the segment margin
  size_t cover_vertices = 0;    // vertices of step 2
  size_t bridge_vertices = 0;   // vertices added by step 4
  size_t components = 0;        // connected components of the graph
};

// The skeleton of one submap's ESDF (in M). The config must be valid (ValidateConfig; aborts
// otherwise). The ESDF must have been computed with EsdfConfig::conservative, or it has no
// conservative distances and the graph is empty. stats may be null.
SkeletonGraph BuildSkeleton(const voxel::EsdfLayer& esdf_M, const SkeletonConfig& config,
                            SkeletonStats* stats = nullptr);

}  // namespace glocal::frontiers
