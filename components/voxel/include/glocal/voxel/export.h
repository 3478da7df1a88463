#pragma once

// Map exports for inspection in standard tools: point clouds as PCD (written through PCL's I/O,
// so CloudCompare, pcl_viewer and Open3D read them) and TSDF surfaces as PLY meshes. Every
// failure names the file.

#include <filesystem>
#include <span>

#include <Eigen/Core>

#include "glocal/common/result.h"
#include "glocal/voxel/mesh_extraction.h"
#include "glocal/voxel/voxels.h"

namespace glocal::voxel {

// Points as a PCD of pcl::PointXYZ, binary (or ASCII with binary = false).
Status WritePcd(std::span<const Eigen::Vector3f> points, const std::filesystem::path& file,
                bool binary = true);

// The centres of the observed voxels as a binary PCD of pcl::PointXYZI with the intensity set
// to the voxel's signed distance in metres; blocks in IndexLess order, voxels in their block's
// linear order.
Status WriteTsdfPcd(const TsdfLayer& layer, const std::filesystem::path& file);

// ExtractMesh(layer, config) as a binary PLY (world::WritePly). The config must be valid.
Status WriteMeshPly(const TsdfLayer& layer, const MeshConfig& config,
                    const std::filesystem::path& file);

}  // namespace glocal::voxel
