#pragma once

// Helpers shared by the generators (not part of the public API).

#include <string>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/world/world.h"

namespace glocal::world::internal {

// Number of cells along a maze axis of outer size `size_m` such that every cell is between
// min and max wide once the n + 1 walls of `wall_m` are taken off (odd counts preferred, so
// the origin is a cell centre); 0 when no count fits.
int MazeCellCount(double size_m, double wall_m, double min_width_m, double max_width_m);

// Sets route_clearance_m from the mesh and fails when the route comes closer than
// kMinRouteClearanceM; `hint` says what to change.
Result<World> CheckRoute(World world, const std::string& what, const std::string& hint);

// "Invalid <what> config:\n  field: value: requirement\n..." when the config has errors.
template <class T>
Status ValidateForGenerator(const T& config, const std::string& what) {
  const ConfigErrors errors = ValidateConfig(config, what);
  if (errors.ok()) return Status::Ok();
  return Error{"invalid " + what + " config:\n" + errors.ToString()};
}

// A number for descriptions: at most `digits` decimals, no trailing zeros.
std::string Num(double value, int digits = 2);

}  // namespace glocal::world::internal
