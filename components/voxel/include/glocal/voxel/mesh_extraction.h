#pragma once

// Surfaces of a TSDF layer: the zero level set as a triangle mesh (marching cubes) and the
// near-surface voxels as a point cloud.
//
// Marching cubes runs on the lattice of voxel centres: the cube with origin voxel v has the 8
// voxels v + {0, 1}^3 as corners, so cubes span block boundaries wherever the neighbouring
// blocks exist. A cube is meshed only if all 8 corners are usable (observed, weight at least
// min_weight): the surface is never extrapolated into unknown space. A corner is inside where
// its distance is negative; a vertex lies at the linear zero crossing of its lattice edge and is
// shared by every triangle on that edge. Triangles are counter-clockwise seen from the free
// (positive) side, as world::TriangleMesh expects. The output depends only on the voxels: blocks
// are visited in IndexLess order, voxels in their block's linear order.

#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/voxel/voxels.h"
#include "glocal/world/mesh.h"

namespace glocal::voxel {

struct MeshConfig {
  double min_weight = 0.0;

  template <class V>
  void VisitFields(V& v) {
    v("min_weight", min_weight,
      "voxels with a smaller TSDF weight count as unknown (0: any observed voxel)");
  }
  void Validate(ConfigErrors& e) const;
};

// The zero crossing of the layer's TSDF as a mesh in the layer frame. The config must be valid
// (ValidateConfig); an invalid one aborts with its errors.
world::TriangleMesh ExtractMesh(const TsdfLayer& layer, const MeshConfig& config);

// Centres of the observed voxels with |distance| < max_abs_distance_m and a weight of at least
// min_weight, blocks in IndexLess order and voxels in their block's linear order.
std::vector<Eigen::Vector3f> SurfacePoints(const TsdfLayer& layer, float max_abs_distance_m,
                                           float min_weight);

}  // namespace glocal::voxel
