#include "glocal/voxel/export.h"

#include <pcl/exceptions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <exception>
#include <string>

namespace glocal::voxel {
namespace {

template <class PointT>
Status Save(const pcl::PointCloud<PointT>& cloud, const std::filesystem::path& file, bool binary) {
  const std::string name = file.string();
  // PCL reports some failures by return code and others (open, mmap) by exception.
  try {
    const int rc =
        binary ? pcl::io::savePCDFileBinary(name, cloud) : pcl::io::savePCDFileASCII(name, cloud);
    if (rc < 0)
      return Error{"cannot write PCD '" + name + "' (PCL returned " + std::to_string(rc) + ")"};
  } catch (const pcl::PCLException& e) {
    return Error{"cannot write PCD '" + name + "': " + e.detailedMessage()};
  } catch (const std::exception& e) {
    return Error{"cannot write PCD '" + name + "': " + e.what()};
  }
  return Status::Ok();
}

}  // namespace

Status WritePcd(std::span<const Eigen::Vector3f> points, const std::filesystem::path& file,
                bool binary) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.resize(points.size());
  bool dense = true;
  for (size_t i = 0; i < points.size(); ++i) {
    cloud[i].getVector3fMap() = points[i];
    dense = dense && points[i].allFinite();
  }
  cloud.is_dense = dense;
  return Save(cloud, file, binary);
}

Status WriteTsdfPcd(const TsdfLayer& layer, const std::filesystem::path& file) {
  pcl::PointCloud<pcl::PointXYZI> cloud;
  const Grid& grid = layer.grid();
  for (const BlockIndex& index : layer.SortedBlocks()) {
    const TsdfBlock& block = *layer.Find(index);
    for (int32_t linear = 0; linear < grid.voxels_per_block(); ++linear) {
      const TsdfVoxel& v = block.at(linear);
      if (!v.observed()) continue;
      pcl::PointXYZI p;
      p.getVector3fMap() = grid.Center(grid.GlobalOf(index, grid.Unlinear(linear))).cast<float>();
      p.intensity = v.distance_m();
      cloud.push_back(p);
    }
  }
  return Save(cloud, file, /*binary=*/true);
}

Status WriteMeshPly(const TsdfLayer& layer, const MeshConfig& config,
                    const std::filesystem::path& file) {
  return world::WritePly(ExtractMesh(layer, config), file);
}

}  // namespace glocal::voxel
