#include "test_support.h"

#include <unistd.h>

namespace glocal::evaluation::test {

void AddQuad(world::TriangleMesh& mesh, const Vector3& a, const Vector3& b, const Vector3& c,
             const Vector3& d) {
  const int base = static_cast<int>(mesh.vertices.size());
  for (const Vector3* p : {&a, &b, &c, &d}) mesh.vertices.push_back(p->cast<float>());
  mesh.triangles.emplace_back(base, base + 1, base + 2);
  mesh.triangles.emplace_back(base, base + 2, base + 3);
}

void AddBoxSurface(world::TriangleMesh& mesh, const Vector3& lo, const Vector3& hi) {
  auto corner = [&](int i) {
    return Vector3((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
  };
  AddQuad(mesh, corner(0), corner(2), corner(6), corner(4));  // x = lo
  AddQuad(mesh, corner(1), corner(5), corner(7), corner(3));  // x = hi
  AddQuad(mesh, corner(0), corner(4), corner(5), corner(1));  // y = lo
  AddQuad(mesh, corner(2), corner(3), corner(7), corner(6));  // y = hi
  AddQuad(mesh, corner(0), corner(1), corner(3), corner(2));  // z = lo
  AddQuad(mesh, corner(4), corner(6), corner(7), corner(5));  // z = hi
}

world::TriangleMesh BoxSurface(const Vector3& lo, const Vector3& hi) {
  world::TriangleMesh mesh;
  AddBoxSurface(mesh, lo, hi);
  return mesh;
}

world::TriangleMesh TwoRooms(const Vector3& o, double w, double h, bool door, double door_y0,
                             double door_y1, double door_z_top) {
  world::TriangleMesh mesh = BoxSurface(o, o + Vector3(2 * w, w, h));
  const double x = o.x() + w;
  auto p = [&](double y, double z) { return Vector3(x, y, z); };
  const double y0 = o.y();
  const double y1 = o.y() + w;
  const double z0 = o.z();
  const double z1 = o.z() + h;
  if (!door) {
    AddQuad(mesh, p(y0, z0), p(y1, z0), p(y1, z1), p(y0, z1));
    return mesh;
  }
  AddQuad(mesh, p(y0, z0), p(door_y0, z0), p(door_y0, z1), p(y0, z1));  // left of the door
  AddQuad(mesh, p(door_y1, z0), p(y1, z0), p(y1, z1), p(door_y1, z1));  // right of it
  AddQuad(mesh, p(door_y0, door_z_top), p(door_y1, door_z_top), p(door_y1, z1),
          p(door_y0, z1));  // above it
  return mesh;
}

std::filesystem::path ScratchDir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("glocal_evaluation_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace glocal::evaluation::test
