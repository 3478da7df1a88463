#pragma once

// Test support: hand-built meshes (quads and box surfaces, zero thickness) and scratch folders.

#include <filesystem>
#include <string>

#include <Eigen/Geometry>

#include "glocal/common/transform.h"
#include "glocal/world/mesh.h"

namespace glocal::evaluation::test {

// The quad a-b-c-d (in order around its boundary) as two triangles.
void AddQuad(world::TriangleMesh& mesh, const Vector3& a, const Vector3& b, const Vector3& c,
             const Vector3& d);

// The six faces of the box [min, max]: 12 triangles.
void AddBoxSurface(world::TriangleMesh& mesh, const Vector3& min, const Vector3& max);
world::TriangleMesh BoxSurface(const Vector3& min, const Vector3& max);

// Two rooms side by side, [x0, x0 + 2w] x [y0, y0 + w] x [z0, z0 + h] split at x0 + w by a
// zero-thickness wall; with a door, the wall has a hole y in door_y, z in [z0, door_z_top].
world::TriangleMesh TwoRooms(const Vector3& origin, double room_size_m, double height_m, bool door,
                             double door_y0 = 0.0, double door_y1 = 0.0, double door_z_top = 0.0);

// A fresh, empty folder under the system temp dir, unique to this process and `name`.
std::filesystem::path ScratchDir(const std::string& name);

}  // namespace glocal::evaluation::test
