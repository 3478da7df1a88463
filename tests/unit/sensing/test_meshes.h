#pragma once

// Meshes and analytic geometry for the sensing tests.

#include <Eigen/Geometry>

#include "glocal/common/transform.h"
#include "glocal/world/mesh.h"

namespace glocal::sensing::test {

// The inside of an axis-aligned box: 12 triangles, counter-clockwise seen from inside.
world::TriangleMesh BoxRoom(const Eigen::AlignedBox3d& box);

// Distance from an origin inside the box along a unit direction to the box's wall.
double RayBoxDistance(const Eigen::AlignedBox3d& box, const Vector3& origin,
                      const Vector3& direction);

}  // namespace glocal::sensing::test
