#include "glocal/voxel/mesh_extraction.h"

// Lorensen & Cline's case tables in Paul Bourke's 256-entry form, as PCL ships them
// (pcl::edgeTable, pcl::triTable); only the tables are used, not PCL's grid-based mesher.
#include <pcl/surface/marching_cubes.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <unordered_map>

namespace glocal::voxel {
namespace {

// Bourke's cube numbering: corners 0-3 counter-clockwise around the z = 0 face (seen from +z),
// 4-7 above them. Edge e joins corners kEdgeCorners[e].
constexpr int32_t kCornerOffsets[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                          {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
constexpr int32_t kEdgeCorners[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                         {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};

// A lattice edge: from voxel `low` one step along +axis.
struct EdgeKey {
  VoxelIndex low;
  int32_t axis;
  bool operator==(const EdgeKey& o) const { return axis == o.axis && low == o.low; }
};
struct EdgeKeyHash {
  size_t operator()(const EdgeKey& k) const {
    return IndexHash{}(k.low) ^ (static_cast<size_t>(k.axis) * 2654435761u);
  }
};

bool Usable(const TsdfVoxel& v, float min_weight) {
  return v.observed() && v.weight_value() >= min_weight;
}

class Mesher {
 public:
  Mesher(const TsdfLayer& layer, float min_weight)
      : layer_(layer), grid_(layer.grid()), vps_(grid_.voxels_per_side()), min_weight_(min_weight) {
    // Per edge: the corner it starts from (the lower one) and its axis.
    for (int32_t e = 0; e < 12; ++e) {
      const auto& a = kCornerOffsets[kEdgeCorners[e][0]];
      const auto& b = kCornerOffsets[kEdgeCorners[e][1]];
      const bool a_low = a[0] + a[1] + a[2] < b[0] + b[1] + b[2];
      edge_low_corner_[e] = a_low ? kEdgeCorners[e][0] : kEdgeCorners[e][1];
      for (int32_t axis = 0; axis < 3; ++axis) {
        if (a[axis] != b[axis]) edge_axis_[e] = axis;
      }
    }
  }

  world::TriangleMesh Run() {
    for (const BlockIndex& index : layer_.SortedBlocks()) MeshBlock(index);
    return std::move(mesh_);
  }

 private:
  void MeshBlock(const BlockIndex& index) {
    // neighbours[dx + 2 dy + 4 dz]: the block itself and those a cube can reach into.
    std::array<const TsdfBlock*, 8> neighbours;
    for (int32_t n = 0; n < 8; ++n) {
      neighbours[n] = layer_.Find(index + Eigen::Vector3i(n & 1, (n >> 1) & 1, (n >> 2) & 1));
    }
    const TsdfBlock& block = *neighbours[0];

    std::array<float, 8> distances;
    for (int32_t linear = 0; linear < grid_.voxels_per_block(); ++linear) {
      if (!Usable(block.at(linear), min_weight_)) continue;
      const Eigen::Vector3i local = grid_.Unlinear(linear);
      bool complete = true;
      int32_t cube = 0;
      for (int32_t c = 0; c < 8 && complete; ++c) {
        const TsdfVoxel* voxel = Corner(neighbours, local, c);
        complete = voxel != nullptr && Usable(*voxel, min_weight_);
        if (!complete) break;
        distances[c] = voxel->distance_m();
        if (distances[c] < 0.0f) cube |= 1 << c;
      }
      if (!complete || pcl::edgeTable[cube] == 0) continue;

      const VoxelIndex origin = grid_.GlobalOf(index, local);
      std::array<int32_t, 12> vertices;
      for (int32_t e = 0; e < 12; ++e) {
        if (pcl::edgeTable[cube] & (1u << e)) vertices[e] = EdgeVertex(origin, e, distances);
      }
      const int* row = pcl::triTable[cube];
      for (int32_t t = 0; row[t] != -1; t += 3) {
        // The table's triangles are counter-clockwise seen from the inside (negative) corners
        // in this numbering; the mesh wants them seen from the free side.
        mesh_.triangles.emplace_back(vertices[row[t]], vertices[row[t + 2]], vertices[row[t + 1]]);
      }
    }
  }

  const TsdfVoxel* Corner(const std::array<const TsdfBlock*, 8>& neighbours,
                          const Eigen::Vector3i& local, int32_t corner) const {
    Eigen::Vector3i q(local.x() + kCornerOffsets[corner][0], local.y() + kCornerOffsets[corner][1],
                      local.z() + kCornerOffsets[corner][2]);
    int32_t n = 0;
    for (int32_t axis = 0; axis < 3; ++axis) {
      if (q[axis] == vps_) {
        q[axis] = 0;
        n |= 1 << axis;
      }
    }
    const TsdfBlock* block = neighbours[n];
    return block ? &block->at(grid_.Linear(q)) : nullptr;
  }

  int32_t EdgeVertex(const VoxelIndex& origin, int32_t edge,
                     const std::array<float, 8>& distances) {
    const int32_t low = edge_low_corner_[edge];
    const int32_t high =
        kEdgeCorners[edge][0] == low ? kEdgeCorners[edge][1] : kEdgeCorners[edge][0];
    const EdgeKey key{origin + Eigen::Vector3i(kCornerOffsets[low][0], kCornerOffsets[low][1],
                                               kCornerOffsets[low][2]),
                      edge_axis_[edge]};
    const auto [it, inserted] =
        vertex_of_edge_.try_emplace(key, static_cast<int32_t>(mesh_.vertices.size()));
    if (inserted) {
      // Always from the low end, so the position is the same whichever cube creates it.
      const double d_low = distances[low];
      const double t = d_low / (d_low - static_cast<double>(distances[high]));
      Eigen::Vector3d p = grid_.Center(key.low);
      p[key.axis] += t * grid_.voxel_size();
      mesh_.vertices.push_back(p.cast<float>());
    }
    return it->second;
  }

  const TsdfLayer& layer_;
  const Grid& grid_;
  const int32_t vps_;
  const float min_weight_;
  std::array<int32_t, 12> edge_low_corner_{};
  std::array<int32_t, 12> edge_axis_{};
  std::unordered_map<EdgeKey, int32_t, EdgeKeyHash> vertex_of_edge_;
  world::TriangleMesh mesh_;
};

}  // namespace

void MeshConfig::Validate(ConfigErrors& e) const {
  e.Check(std::isfinite(min_weight) && min_weight >= 0.0, "min_weight", min_weight,
          "must be finite and >= 0");
}

world::TriangleMesh ExtractMesh(const TsdfLayer& layer, const MeshConfig& config) {
  const ConfigErrors errors = ValidateConfig(config, "mesh");
  if (!errors.ok()) {
    std::cerr << "glocal: invalid MeshConfig:\n" << errors.ToString();
    std::abort();
  }
  return Mesher(layer, static_cast<float>(config.min_weight)).Run();
}

std::vector<Eigen::Vector3f> SurfacePoints(const TsdfLayer& layer, float max_abs_distance_m,
                                           float min_weight) {
  std::vector<Eigen::Vector3f> points;
  const Grid& grid = layer.grid();
  for (const BlockIndex& index : layer.SortedBlocks()) {
    const TsdfBlock& block = *layer.Find(index);
    for (int32_t linear = 0; linear < grid.voxels_per_block(); ++linear) {
      const TsdfVoxel& v = block.at(linear);
      if (!Usable(v, min_weight) || !(std::abs(v.distance_m()) < max_abs_distance_m)) continue;
      points.push_back(grid.Center(grid.GlobalOf(index, grid.Unlinear(linear))).cast<float>());
    }
  }
  return points;
}

}  // namespace glocal::voxel
