#pragma once

// Reachable free space: the voxels of the task box a robot starting at start_W could ever
// see from inside, found without any run. The mesh is voxelized conservatively (every voxel
// whose closed cube touches a triangle is occupied, tested exactly with Akenine-Moller's
// separating-axis triangle-box test), so even a zero-thickness surface separates the voxels on
// its two sides; the free voxels 6-connected to the start's voxel inside the box are
// reachable. ReachableCoverage() then says when a run is done: 100 % means every reachable
// free voxel was observed. (The robot's own size is ignored: a gap of one free voxel counts
// as reachable.)

#include <cstdint>

#include <Eigen/Geometry>

#include "glocal/common/result.h"
#include "glocal/common/transform.h"
#include "glocal/evaluation/coverage.h"
#include "glocal/evaluation/grid.h"
#include "glocal/world/mesh.h"

namespace glocal::evaluation {

class ReachableSpace {
 public:
  // Fails if (task_box, voxel_size_m) cannot make a grid (GridIndex::Check), if start_W lies
  // outside the grid's voxels, or if the start's voxel is occupied.
  static Result<ReachableSpace> Build(const world::TriangleMesh& mesh,
                                      const Eigen::AlignedBox3d& task_box, double voxel_size_m,
                                      const Vector3& start_W);

  uint64_t reachable_voxels() const { return reachable_voxels_; }
  uint64_t occupied_voxels() const { return occupied_voxels_; }
  bool Reachable(uint64_t linear) const { return reachable_.Test(linear); }
  bool Occupied(uint64_t linear) const { return occupied_.Test(linear); }
  const VoxelBitset& reachable() const { return reachable_; }
  const VoxelBitset& occupied() const { return occupied_; }
  const GridIndex& index() const { return index_; }
  const Vector3& start_W() const { return start_W_; }
  double reachable_volume_m3() const {
    return static_cast<double>(reachable_voxels_) * index_.voxel_volume_m3();
  }
  uint64_t memory_bytes() const { return occupied_.memory_bytes() + reachable_.memory_bytes(); }

 private:
  ReachableSpace(const GridIndex& index, const Vector3& start_W)
      : index_(index), start_W_(start_W), occupied_(index.size()), reachable_(index.size()) {}

  GridIndex index_;
  Vector3 start_W_;
  VoxelBitset occupied_;
  VoxelBitset reachable_;
  uint64_t occupied_voxels_ = 0;
  uint64_t reachable_voxels_ = 0;
};

// Akenine-Moller (2001): does the closed triangle (v0, v1, v2) overlap the closed cube of
// the given centre and half edge? Exposed for tests.
bool TriangleBoxOverlap(const Vector3& box_center, const Vector3& box_half_size, const Vector3& v0,
                        const Vector3& v1, const Vector3& v2);

// Marks in `occupied` every voxel of `index` a triangle of `mesh` touches; returns how many
// were newly marked.
uint64_t VoxelizeMesh(const world::TriangleMesh& mesh, const GridIndex& index,
                      VoxelBitset& occupied);

// |observed AND reachable| / |reachable|. The two must share one grid (asserted).
double ReachableCoverage(const CoverageGrid& coverage, const ReachableSpace& reachable);
uint64_t ObservedReachableVoxels(const CoverageGrid& coverage, const ReachableSpace& reachable);

}  // namespace glocal::evaluation
