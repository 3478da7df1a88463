#include "glocal/evaluation/reachable.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "check.h"

namespace glocal::evaluation {

namespace {

// Rounding must never open a gap in a surface: every test treats a voxel as a cube this much
// (relative to the voxel size) larger than it is.
constexpr double kRelativeSlack = 1e-6;

// floor((v - origin) / s) on axis k, clamped to [-1, dims] like GridIndex::IndexOf.
int AxisIndex(const GridIndex& index, int k, double v) {
  const double f = std::floor((v - index.origin()[k]) / index.voxel_size_m());
  return static_cast<int>(std::clamp(f, -1.0, static_cast<double>(index.dims()[k])));
}

std::string Format(const Vector3& p) {
  std::ostringstream s;
  s << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return s.str();
}

// Projections of the triangle and of the cube (radius r) on `axis` are disjoint.
bool Separated(const Vector3& axis, const Vector3& v0, const Vector3& v1, const Vector3& v2,
               const Vector3& h) {
  const double p0 = axis.dot(v0);
  const double p1 = axis.dot(v1);
  const double p2 = axis.dot(v2);
  const double r =
      h.x() * std::abs(axis.x()) + h.y() * std::abs(axis.y()) + h.z() * std::abs(axis.z());
  return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
}

}  // namespace

bool TriangleBoxOverlap(const Vector3& box_center, const Vector3& box_half_size, const Vector3& a,
                        const Vector3& b, const Vector3& c) {
  const Vector3 v0 = a - box_center;
  const Vector3 v1 = b - box_center;
  const Vector3 v2 = c - box_center;
  const Vector3& h = box_half_size;
  // The cube's face normals: the triangle's bounding box against the cube.
  for (int k = 0; k < 3; ++k) {
    if (std::min({v0[k], v1[k], v2[k]}) > h[k] || std::max({v0[k], v1[k], v2[k]}) < -h[k]) {
      return false;
    }
  }
  // The triangle's plane.
  const std::array<Vector3, 3> edges = {v1 - v0, v2 - v1, v0 - v2};
  const Vector3 normal = edges[0].cross(edges[1]);
  const double r =
      h.x() * std::abs(normal.x()) + h.y() * std::abs(normal.y()) + h.z() * std::abs(normal.z());
  if (std::abs(normal.dot(v0)) > r) return false;
  // The nine cross products of the cube's axes with the triangle's edges.
  for (const Vector3& edge : edges) {
    for (int k = 0; k < 3; ++k) {
      if (Separated(Vector3::Unit(k).cross(edge), v0, v1, v2, h)) return false;
    }
  }
  return true;
}

uint64_t VoxelizeMesh(const world::TriangleMesh& mesh, const GridIndex& index,
                      VoxelBitset& occupied) {
  GLOCAL_EVAL_CHECK(occupied.size() == index.size(),
                    "bitset of " << occupied.size() << " for a grid of " << index.size());
  const double s = index.voxel_size_m();
  const double slack = kRelativeSlack * s;
  const Vector3 half = Vector3::Constant(0.5 * s + slack);
  const Vector3& lo = index.origin();
  const Eigen::Vector3i last = index.dims() - Eigen::Vector3i::Ones();
  uint64_t marked = 0;

  auto test_and_mark = [&](const Eigen::Vector3i& voxel, const Vector3& v0, const Vector3& v1,
                           const Vector3& v2) {
    const uint64_t linear = index.LinearUnchecked(voxel);
    if (occupied.Test(linear)) return;
    if (TriangleBoxOverlap(index.Center(voxel), half, v0, v1, v2)) {
      occupied.Set(linear);
      ++marked;
    }
  };

  for (const Eigen::Vector3i& tri : mesh.triangles) {
    const Vector3 v0 = mesh.vertices[static_cast<size_t>(tri[0])].cast<double>();
    const Vector3 v1 = mesh.vertices[static_cast<size_t>(tri[1])].cast<double>();
    const Vector3 v2 = mesh.vertices[static_cast<size_t>(tri[2])].cast<double>();
    const Vector3 tmin = v0.cwiseMin(v1).cwiseMin(v2);
    const Vector3 tmax = v0.cwiseMax(v1).cwiseMax(v2);
    Eigen::Vector3i first = index.IndexOf(tmin - Vector3::Constant(slack));
    Eigen::Vector3i end = index.IndexOf(tmax + Vector3::Constant(slack));
    if ((end.array() < 0).any() || (first.array() > last.array()).any()) continue;
    first = first.cwiseMax(Eigen::Vector3i::Zero());
    end = end.cwiseMin(last);

    const Vector3 normal = (v1 - v0).cross(v2 - v0);
    int k = 0;
    normal.cwiseAbs().maxCoeff(&k);
    if (normal.norm() <= 1e-12 * std::max(1.0, (tmax - tmin).squaredNorm())) {
      // Degenerate (a segment or a point): the SAT still decides, over the whole bounding box.
      for (int z = first.z(); z <= end.z(); ++z) {
        for (int y = first.y(); y <= end.y(); ++y) {
          for (int x = first.x(); x <= end.x(); ++x) test_and_mark({x, y, z}, v0, v1, v2);
        }
      }
      continue;
    }
    // Walk the columns along the normal's dominant axis k and test only the voxels that the
    // triangle's plane crosses over each column, so a large slanted triangle costs its area,
    // not its bounding box's volume.
    const int a = (k + 1) % 3;
    const int b = (k + 2) % 3;
    const double d = normal.dot(v0);
    for (int ia = first[a]; ia <= end[a]; ++ia) {
      for (int ib = first[b]; ib <= end[b]; ++ib) {
        const double a0 = lo[a] + ia * s - slack;
        const double a1 = lo[a] + (ia + 1) * s + slack;
        const double b0 = lo[b] + ib * s - slack;
        const double b1 = lo[b] + (ib + 1) * s + slack;
        double kmin = std::numeric_limits<double>::infinity();
        double kmax = -kmin;
        for (double pa : {a0, a1}) {
          for (double pb : {b0, b1}) {
            const double pk = (d - normal[a] * pa - normal[b] * pb) / normal[k];
            kmin = std::min(kmin, pk);
            kmax = std::max(kmax, pk);
          }
        }
        const int k_first = std::max(first[k], AxisIndex(index, k, kmin - slack));
        const int k_end = std::min(end[k], AxisIndex(index, k, kmax + slack));
        Eigen::Vector3i voxel;
        voxel[a] = ia;
        voxel[b] = ib;
        for (int ik = k_first; ik <= k_end; ++ik) {
          voxel[k] = ik;
          test_and_mark(voxel, v0, v1, v2);
        }
      }
    }
  }
  return marked;
}

Result<ReachableSpace> ReachableSpace::Build(const world::TriangleMesh& mesh,
                                             const Eigen::AlignedBox3d& task_box,
                                             double voxel_size_m, const Vector3& start_W) {
  if (Status status = GridIndex::Check(task_box, voxel_size_m); !status.ok()) {
    return Error{"reachable space: " + status.reason()};
  }
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      return Error{"reachable space: mesh vertex " + std::to_string(i) + " is not finite"};
    }
  }
  const int n_vertices = static_cast<int>(mesh.vertices.size());
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    if ((t.array() < 0).any() || (t.array() >= n_vertices).any()) {
      return Error{"reachable space: triangle " + std::to_string(i) +
                   " refers to a vertex outside [0, " + std::to_string(n_vertices) + ")"};
    }
  }
  ReachableSpace space(GridIndex(task_box, voxel_size_m), start_W);
  const GridIndex& index = space.index_;
  const Eigen::Vector3i start = index.IndexOf(start_W);
  const std::optional<uint64_t> start_linear = index.Linear(start);
  if (!start_linear) {
    return Error{"reachable space: start " + Format(start_W) + " lies outside the task box " +
                 Format(task_box.min()) + " .. " + Format(task_box.max()) +
                 " (or beyond its last voxel)"};
  }
  space.occupied_voxels_ = VoxelizeMesh(mesh, index, space.occupied_);
  if (space.occupied_.Test(*start_linear)) {
    return Error{"reachable space: the voxel of the start " + Format(start_W) + " (centre " +
                 Format(index.Center(start)) + ", edge " + std::to_string(voxel_size_m) +
                 " m) touches the mesh"};
  }

  // Breadth-first by layers: memory is the widest front, not the whole reachable set.
  const Eigen::Vector3i dims = index.dims();
  std::vector<Eigen::Vector3i> front = {start};
  std::vector<Eigen::Vector3i> next;
  space.reachable_.Set(*start_linear);
  space.reachable_voxels_ = 1;
  while (!front.empty()) {
    next.clear();
    for (const Eigen::Vector3i& voxel : front) {
      for (int k = 0; k < 3; ++k) {
        for (int delta : {-1, 1}) {
          Eigen::Vector3i neighbour = voxel;
          neighbour[k] += delta;
          if (neighbour[k] < 0 || neighbour[k] >= dims[k]) continue;
          const uint64_t linear = index.LinearUnchecked(neighbour);
          if (space.occupied_.Test(linear) || !space.reachable_.Set(linear)) continue;
          ++space.reachable_voxels_;
          next.push_back(neighbour);
        }
      }
    }
    front.swap(next);
  }
  return space;
}

uint64_t ObservedReachableVoxels(const CoverageGrid& coverage, const ReachableSpace& reachable) {
  GLOCAL_EVAL_CHECK(coverage.index() == reachable.index(),
                    "coverage and reachable space on different grids");
  return coverage.observed().CountAnd(reachable.reachable());
}

double ReachableCoverage(const CoverageGrid& coverage, const ReachableSpace& reachable) {
  // Never zero: the start voxel is always reachable.
  return static_cast<double>(ObservedReachableVoxels(coverage, reachable)) /
         static_cast<double>(reachable.reachable_voxels());
}

}  // namespace glocal::evaluation
