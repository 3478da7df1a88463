#include "test_meshes.h"

#include <algorithm>
#include <limits>

namespace glocal::sensing::test {

namespace {
// Appends quad (a, b, c, d) as two triangles whose normal faces `inside`.
void AddQuad(world::TriangleMesh& mesh, const Vector3& a, const Vector3& b, const Vector3& c,
             const Vector3& d, const Vector3& inside) {
  const int base = static_cast<int>(mesh.vertices.size());
  for (const Vector3* v : {&a, &b, &c, &d}) mesh.vertices.push_back(v->cast<float>());
  const Vector3 normal = (b - a).cross(c - a);
  if (normal.dot(inside - a) >= 0.0) {
    mesh.triangles.emplace_back(base, base + 1, base + 2);
    mesh.triangles.emplace_back(base, base + 2, base + 3);
  } else {
    mesh.triangles.emplace_back(base, base + 2, base + 1);
    mesh.triangles.emplace_back(base, base + 3, base + 2);
  }
}
}  // namespace

world::TriangleMesh BoxRoom(const Eigen::AlignedBox3d& box) {
  world::TriangleMesh mesh;
  const Vector3 lo = box.min();
  const Vector3 hi = box.max();
  const Vector3 c = box.center();
  const auto corner = [&](int x, int y, int z) {
    return Vector3(x ? hi.x() : lo.x(), y ? hi.y() : lo.y(), z ? hi.z() : lo.z());
  };
  for (int side = 0; side < 2; ++side) {
    AddQuad(mesh, corner(0, 0, side), corner(1, 0, side), corner(1, 1, side), corner(0, 1, side),
            c);  // floor, ceiling
    AddQuad(mesh, corner(side, 0, 0), corner(side, 1, 0), corner(side, 1, 1), corner(side, 0, 1),
            c);  // x walls
    AddQuad(mesh, corner(0, side, 0), corner(1, side, 0), corner(1, side, 1), corner(0, side, 1),
            c);  // y walls
  }
  return mesh;
}

double RayBoxDistance(const Eigen::AlignedBox3d& box, const Vector3& origin,
                      const Vector3& direction) {
  double t = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (direction[k] > 0.0) t = std::min(t, (box.max()[k] - origin[k]) / direction[k]);
    if (direction[k] < 0.0) t = std::min(t, (box.min()[k] - origin[k]) / direction[k]);
  }
  return t;
}

}  // namespace glocal::sensing::test
