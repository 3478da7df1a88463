#pragma once

// Ray and closest-surface queries on a triangle mesh (an Embree 3 BVH): the world's checks
// (start clearance, obstacle containment, route clearance, closure tests) and the simulator's
// lidar and collision queries. Embree works in single precision: rays are cast with float
// origins and directions, so ranges carry a relative error of about 1e-7 (well below a
// millimetre in worlds of a few hundred metres); Distance is exact on the float mesh.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/result.h"
#include "glocal/common/transform.h"
#include "glocal/world/mesh.h"

namespace glocal::world {

struct RayHit {
  double distance_m = 0.0;
  int32_t triangle = -1;
  // The ray met the counter-clockwise (free) side of the triangle.
  bool front_face = false;
};

class MeshIndex {
 public:
  // Builds the BVH (robust, high quality, one build thread so that it is reproducible) from a
  // copy of the mesh, which may be discarded afterwards. Fails on a mesh without triangles, a
  // vertex that is not finite, a triangle index out of range, or an Embree error.
  static Result<MeshIndex> Create(const TriangleMesh& mesh);

  ~MeshIndex();
  MeshIndex(MeshIndex&&) noexcept;
  MeshIndex& operator=(MeshIndex&&) noexcept;
  MeshIndex(const MeshIndex&) = delete;
  MeshIndex& operator=(const MeshIndex&) = delete;

  size_t num_triangles() const;

  // Distance from p to the closest point of any triangle, or max_distance_m if none is closer.
  double Distance(const Vector3& p,
                  double max_distance_m = std::numeric_limits<double>::infinity()) const;

  // First triangle hit along origin + t * direction (direction need not be unit), t in
  // [0, max_distance_m]; distance_m is in metres along the ray. Both faces are hit.
  std::optional<RayHit> Raycast(const Vector3& origin, const Vector3& direction,
                                double max_distance_m) const;

  // Casts every direction (unit length) from one origin, in packets of 16 coherent rays:
  // ranges_out[i] is the distance to the first surface, or +inf when there is none within
  // max_distance_m. The spans must have the same size.
  void CastMany(const Vector3& origin, std::span<const Eigen::Vector3f> unit_directions,
                double max_distance_m, std::span<float> ranges_out) const;

  // Minimum distance from the polyline to the mesh, sampled every step_m along each segment.
  double PolylineClearance(const std::vector<Vector3>& polyline, double step_m) const;

 private:
  struct Impl;
  explicit MeshIndex(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace glocal::world
