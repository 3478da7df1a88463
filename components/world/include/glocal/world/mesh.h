#pragma once

// Triangle meshes: the geometry of a simulated world. Loading and writing go through assimp
// (PLY, OBJ, STL in ASCII and binary); the core types are plain Eigen.

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "glocal/common/result.h"
#include "glocal/common/transform.h"

namespace glocal::world {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise seen from the free side

  bool empty() const { return triangles.empty(); }
  Eigen::AlignedBox3d Bounds() const;
  // p <- T * (scale * p) for every vertex.
  void Transform(const glocal::Transform& T, double scale = 1.0);
  void Append(const TriangleMesh& other);
  // Unsigned distance from p to the closest point of any triangle (brute force: for checks
  // and tests; the simulator uses Embree).
  double DistanceTo(const Vector3& p) const;
};

// Loads every mesh of a PLY/OBJ/STL file (ASCII or binary) into one triangle mesh; polygons
// are triangulated. Fails with the file name and assimp's reason, or on a file with no
// triangles.
Result<TriangleMesh> LoadMesh(const std::filesystem::path& file);

// Writes a binary little-endian PLY (or ASCII with binary = false).
Status WritePly(const TriangleMesh& mesh, const std::filesystem::path& file, bool binary = true);

// Writes the mesh with any assimp exporter: "plyb", "ply", "stlb", "stl", "obj", "objnomtl", ...
Status WriteMesh(const TriangleMesh& mesh, const std::filesystem::path& file,
                 const std::string& assimp_format_id);

// Exact closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5).
Vector3 ClosestPointOnTriangle(const Vector3& p, const Vector3& a, const Vector3& b,
                               const Vector3& c);

}  // namespace glocal::world
