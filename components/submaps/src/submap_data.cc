#include "glocal/submaps/submap_data.h"

#include <algorithm>
#include <bit>
#include <unordered_set>

#include "glocal/submaps/registration_cost.h"
#include "glocal/voxel/mesh_extraction.h"

namespace glocal::submaps {

void SubmapProcessingConfig::Validate(ConfigErrors& e) const {
  e.Check(surface_min_weight >= 0.0, "surface_min_weight", surface_min_weight, "must be >= 0");
}

int32_t ObservedBits::count() const {
  int32_t n = 0;
  for (uint64_t w : words_) n += std::popcount(w);
  return n;
}

std::vector<voxel::BlockIndex> ProcessedSubmap::ObservedBlocks() const {
  std::vector<voxel::BlockIndex> out;
  out.reserve(observed.size());
  for (const auto& [b, bits] : observed) out.push_back(b);
  return out;
}

bool ProcessedSubmap::Observed(const voxel::VoxelIndex& v_M) const {
  const voxel::Grid& g = grid();
  auto it = observed.find(g.BlockOf(v_M));
  return it != observed.end() && it->second.test(g.Linear(g.LocalOf(v_M)));
}

std::optional<Transform> ProcessedSubmap::SensorPoseAt(SimTime stamp) const {
  const std::vector<SimTime>& stamps = submap.scan_stamps;
  if (stamps.empty() || stamp < stamps.front() || stamp > submap.end) return std::nullopt;
  const auto it = std::upper_bound(stamps.begin(), stamps.end(), stamp);
  return submap.T_O_S[static_cast<size_t>(it - stamps.begin()) - 1];
}

SimTime ProcessedSubmap::middle_stamp() const {
  return submap.scan_stamps.empty() ? submap.start
                                    : submap.scan_stamps[submap.scan_stamps.size() / 2];
}

ProcessedSubmap ProcessSubmap(voxel::Submap submap, const SubmapProcessingConfig& config) {
  const ConfigErrors errors = ValidateConfig(config, "submap_processing");
  if (!errors.ok()) Die("invalid SubmapProcessingConfig:\n" + errors.ToString());
  voxel::EsdfLayer esdf_layer(submap.tsdf.config());
  ProcessedSubmap out{.submap = std::move(submap),
                      .esdf = std::move(esdf_layer),
                      .surface_M = {},
                      .surface_normals_M = {},
                      .observed_bounds_M = {}};
  const voxel::TsdfLayer& tsdf = out.submap.tsdf;
  out.distances = voxel::DistancesOf(tsdf);
  const voxel::Grid& grid = tsdf.grid();

  voxel::EsdfIntegrator esdf(config.esdf);
  esdf.Update(tsdf, out.esdf);

  // Observed mask and bounds.
  const float half = static_cast<float>(0.5 * grid.voxel_size());
  for (const voxel::BlockIndex& b : tsdf.SortedBlocks()) {
    const voxel::TsdfBlock& block = *tsdf.Find(b);
    ObservedBits bits(grid.voxels_per_block());
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      if (!block.at(i).observed()) continue;
      bits.set(i);
      const Eigen::Vector3f c = grid.Center(grid.GlobalOf(b, grid.Unlinear(i))).cast<float>();
      out.observed_bounds_M.extend(c - Eigen::Vector3f::Constant(half));
      out.observed_bounds_M.extend(c + Eigen::Vector3f::Constant(half));
    }
    if (bits.count() > 0) out.observed.emplace(b, std::move(bits));
  }

  // Isosurface vertices; marching cubes repeats a vertex for every triangle sharing it.
  voxel::MeshConfig mesh_config;
  mesh_config.min_weight = config.surface_min_weight;
  const world::TriangleMesh mesh = voxel::ExtractMesh(tsdf, mesh_config);
  struct Hash {
    size_t operator()(const Eigen::Vector3f& p) const {
      size_t h = 0;
      for (int i = 0; i < 3; ++i) h = h * 1000003u ^ std::hash<float>()(p[i]);
      return h;
    }
  };
  std::unordered_set<Eigen::Vector3f, Hash> seen;
  out.surface_M.reserve(mesh.vertices.size() / 3);
  for (const Eigen::Vector3f& v : mesh.vertices) {
    if (seen.insert(v).second) out.surface_M.push_back(v);
  }
  out.surface_normals_M.reserve(out.surface_M.size());
  for (const Eigen::Vector3f& v : out.surface_M) {
    out.surface_normals_M.push_back(SurfaceNormal(tsdf, v.cast<double>()));
  }
  return out;
}

}  // namespace glocal::submaps
