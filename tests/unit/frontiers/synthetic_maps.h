#pragma once

// Hand-made TSDF and ESDF layers for the frontier service's tests: shapes of observed free
// space walled in by observed occupied voxels, everything else unknown.

#include <functional>

#include <Eigen/Core>

#include "glocal/voxel/esdf.h"
#include "glocal/voxel/voxels.h"

namespace glocal::frontiers::test {

// An observed TSDF voxel with the given distance (weight one, one observation).
voxel::TsdfVoxel Observed(double distance_m);
// Writes a voxel, keeping its block's count of observed voxels.
void SetVoxel(voxel::TsdfLayer& layer, const voxel::VoxelIndex& v, const voxel::TsdfVoxel& value);

using FreeShape = std::function<bool(const voxel::VoxelIndex&)>;

// A TSDF over the voxel box [lo, hi] grown by one: voxels of the shape are observed free (0.3 m),
// the voxels 26-adjacent to them are observed occupied (0 m: walls, floor, ceiling), everything
// else and every voxel outside `observed` (if given) is unknown. The z slices are written upwards
// or downwards, so tests can vary the blocks' hash order.
voxel::TsdfLayer MakeTsdf(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi,
                          const FreeShape& free, bool reverse_order = false,
                          const FreeShape& observed = nullptr);

// The ESDF of a TSDF with the default config (conservative distances unless told otherwise).
voxel::EsdfLayer MakeEsdf(const voxel::TsdfLayer& tsdf, bool conservative = true);
voxel::EsdfLayer MakeEsdf(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi,
                          const FreeShape& free);

// The voxels of the closed box [lo, hi].
FreeShape InBox(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi);

}  // namespace glocal::frontiers::test
