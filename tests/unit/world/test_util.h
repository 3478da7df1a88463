#pragma once

// Helpers for the world tests: temporary files, order-free mesh comparison, a brute-force ray
// cast to check the Embree index against, and closure checks.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "glocal/common/random.h"
#include "glocal/world/generators.h"
#include "glocal/world/mesh.h"
#include "glocal/world/mesh_index.h"

namespace glocal::world::testing {

// A path in the temp directory unique to this process and test; removed by the destructor.
class TempFile {
 public:
  explicit TempFile(const std::string& suffix) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = info->name();
    std::replace(name.begin(), name.end(), '/', '_');  // parameterized tests: "Name/0"
    path_ = std::filesystem::temp_directory_path() /
            ("glocal_world_" + std::to_string(::getpid()) + "_" + name + suffix);
  }
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::string str() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

inline TriangleMesh OneTriangle() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  return m;
}

// A box, a tilted triangle with awkward coordinates and a quad: no two vertices alike.
inline TriangleMesh Sample() {
  TriangleMesh m;
  AppendBox(Eigen::AlignedBox3d(Vector3(-1.25, -0.5, 0.0), Vector3(2.0, 1.5, 3.125)), m);
  TriangleMesh extra;
  extra.vertices = {{5.1f, 6.3f, -7.7f},
                    {8.25f, 6.0f, -7.1f},
                    {6.0f, 9.875f, -4.0f},
                    {10.0f, 10.0f, 10.0f},
                    {11.0f, 10.0f, 10.5f}};
  extra.triangles = {{0, 1, 2}, {1, 3, 4}};
  m.Append(extra);
  return m;
}

// The index of a mesh the test expects to be valid.
inline MeshIndex MakeIndex(const TriangleMesh& mesh) {
  Result<MeshIndex> index = MeshIndex::Create(mesh);
  EXPECT_TRUE(index.ok()) << index.reason();
  return std::move(index).value();
}

using Triangle = std::array<Eigen::Vector3f, 3>;

inline bool Less(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
}

// Every triangle as its three corners, rotated (orientation kept) to start at the smallest
// corner, then sorted: equal for meshes with the same oriented triangles in any order.
inline std::vector<Triangle> CanonicalTriangles(const TriangleMesh& mesh) {
  std::vector<Triangle> out;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    Triangle tri{mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]};
    const int first =
        static_cast<int>(std::min_element(tri.begin(), tri.end(), Less) - tri.begin());
    std::rotate(tri.begin(), tri.begin() + first, tri.end());
    out.push_back(tri);
  }
  std::sort(out.begin(), out.end(), [](const Triangle& a, const Triangle& b) {
    for (int i = 0; i < 3; ++i) {
      if (Less(a[i], b[i])) return true;
      if (Less(b[i], a[i])) return false;
    }
    return false;
  });
  return out;
}

inline double MaxTriangleDifference(const std::vector<Triangle>& a,
                                    const std::vector<Triangle>& b) {
  double worst = 0.0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    for (int k = 0; k < 3; ++k) {
      worst = std::max(worst, static_cast<double>((a[i][k] - b[i][k]).cwiseAbs().maxCoeff()));
    }
  }
  return worst;
}

// Möller–Trumbore over every triangle: the nearest hit distance along a unit direction.
inline std::optional<double> BruteForceRaycast(const TriangleMesh& mesh, const Vector3& origin,
                                               const Vector3& direction) {
  std::optional<double> best;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Vector3 v0 = mesh.vertices[t[0]].cast<double>();
    const Vector3 e1 = mesh.vertices[t[1]].cast<double>() - v0;
    const Vector3 e2 = mesh.vertices[t[2]].cast<double>() - v0;
    const Vector3 p = direction.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-12) continue;
    const Vector3 s = origin - v0;
    const double u = s.dot(p) / det;
    if (u < 0.0 || u > 1.0) continue;
    const Vector3 q = s.cross(e1);
    const double v = direction.dot(q) / det;
    if (v < 0.0 || u + v > 1.0) continue;
    const double d = e2.dot(q) / det;
    if (d > 0.0 && (!best || d < *best)) best = d;
  }
  return best;
}

inline Vector3 RandomDirection(Rng& rng) {
  for (;;) {
    const Vector3 d(rng.Normal(0, 1), rng.Normal(0, 1), rng.Normal(0, 1));
    if (d.norm() > 1e-6) return d.normalized();
  }
}

struct ClosureStats {
  int rays = 0;
  int missed = 0;      // escaped: a hole
  int back_faces = 0;  // the first hit faces away from the free space
  int outside = 0;     // the hit lies outside the box
};

// Casts `per_point` random rays from every `stride`-th point.
inline ClosureStats CastFrom(const MeshIndex& index, const std::vector<Vector3>& points,
                             size_t stride, int per_point, const Eigen::AlignedBox3d& box,
                             uint64_t seed) {
  Rng rng(seed, "test/closure");
  ClosureStats s;
  for (size_t i = 0; i < points.size(); i += stride) {
    for (int k = 0; k < per_point; ++k) {
      const Vector3 d = RandomDirection(rng);
      const std::optional<RayHit> hit = index.Raycast(points[i], d, 1e5);
      ++s.rays;
      if (!hit) {
        ++s.missed;
        continue;
      }
      s.back_faces += !hit->front_face;
      const Vector3 p = points[i] + hit->distance_m * d;
      s.outside += !box.contains(p) && box.exteriorDistance(p) > 1e-3;
    }
  }
  return s;
}

inline double RouteLength(const std::vector<Vector3>& route) {
  double length = 0.0;
  for (size_t i = 1; i < route.size(); ++i) length += (route[i] - route[i - 1]).norm();
  return length;
}

}  // namespace glocal::world::testing
