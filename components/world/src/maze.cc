#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "glocal/common/random.h"
#include "glocal/world/generators.h"
#include "internal.h"

namespace glocal::world {

namespace internal {

int MazeCellCount(double size_m, double wall_m, double min_width_m, double max_width_m) {
  if (!(size_m > 0.0 && wall_m > 0.0 && min_width_m > 0.0 && max_width_m >= min_width_m)) {
    return 0;
  }
  // n cells fit when n * (min + wall) <= size - wall <= n * (max + wall).
  const double free = size_m - wall_m;
  const int lo = std::max(1, static_cast<int>(std::ceil(free / (max_width_m + wall_m) - 1e-9)));
  const int hi = static_cast<int>(std::floor(free / (min_width_m + wall_m) + 1e-9));
  if (lo > hi) return 0;
  const double target = free / (0.5 * (min_width_m + max_width_m) + wall_m);
  int best = 0;
  for (int n = lo; n <= hi; ++n) {
    const auto better = [&](int a, int b) {
      if ((a % 2) != (b % 2)) return a % 2 == 1;
      return std::abs(a - target) < std::abs(b - target);
    };
    if (best == 0 || better(n, best)) best = n;
  }
  return best;
}

}  // namespace internal

void MazeConfig::Validate(ConfigErrors& e) const {
  e.Check(size_x_m > 0.0, "size_x_m", size_x_m, "must be > 0");
  e.Check(size_y_m > 0.0, "size_y_m", size_y_m, "must be > 0");
  e.Check(height_m > 0.0, "height_m", height_m, "must be > 0");
  e.Check(min_corridor_width_m > 0.0, "min_corridor_width_m", min_corridor_width_m, "must be > 0");
  e.Check(max_corridor_width_m >= min_corridor_width_m, "max_corridor_width_m",
          max_corridor_width_m,
          "must be >= min_corridor_width_m (" + ConfigErrors::Describe(min_corridor_width_m) + ")");
  e.Check(wall_thickness_m > 0.0, "wall_thickness_m", wall_thickness_m, "must be > 0");
  e.Check(loop_fraction >= 0.0 && loop_fraction <= 1.0, "loop_fraction", loop_fraction,
          "must be in [0, 1]");
  if (!e.ok()) return;
  const std::string widths = "no whole number of corridors " +
                             ConfigErrors::Describe(min_corridor_width_m) + " to " +
                             ConfigErrors::Describe(max_corridor_width_m) + " m wide (walls " +
                             ConfigErrors::Describe(wall_thickness_m) + " m) fills it";
  e.Check(internal::MazeCellCount(size_x_m, wall_thickness_m, min_corridor_width_m,
                                  max_corridor_width_m) > 0,
          "size_x_m", size_x_m, widths);
  e.Check(internal::MazeCellCount(size_y_m, wall_thickness_m, min_corridor_width_m,
                                  max_corridor_width_m) > 0,
          "size_y_m", size_y_m, widths);
}

Vector3 MazeLayout::CellCentre(int32_t column, int32_t row) const {
  return Vector3(x_walls_m[column] + wall_thickness_m + 0.5 * column_widths_m[column],
                 y_walls_m[row] + wall_thickness_m + 0.5 * row_widths_m[row], 0.0);
}

namespace {

// k widths in [lo, hi] summing to total (k * lo <= total <= k * hi): uniform draws moved
// towards the bound they have room to, in proportion to that room.
std::vector<double> FillWidths(int k, double total, double lo, double hi, Rng& rng) {
  std::vector<double> w(k);
  for (double& x : w) x = rng.Uniform(lo, hi);
  const double sum = std::accumulate(w.begin(), w.end(), 0.0);
  double room = 0.0;
  for (double x : w) room += sum < total ? hi - x : x - lo;
  if (room > 0.0) {
    for (double& x : w) {
      const double share = (sum < total ? hi - x : x - lo) / room;
      x = std::clamp(x + (total - sum) * share, lo, hi);
    }
  }
  return w;
}

// Widths of one axis, symmetric about the origin in sum: with an odd count the origin is the
// centre of the middle cell, with an even count it is the middle wall line.
std::vector<double> AxisWidths(int n, double size_m, const MazeConfig& c, Rng& rng) {
  const double free = size_m - (n + 1) * c.wall_thickness_m;
  const double lo = c.min_corridor_width_m;
  const double hi = c.max_corridor_width_m;
  const int k = n / 2;
  double centre = 0.0;
  if (n % 2 == 1) {
    centre = rng.Uniform(std::max(lo, free - 2 * k * hi), std::min(hi, free - 2 * k * lo));
  }
  const double side = 0.5 * (free - centre);
  std::vector<double> widths = FillWidths(k, side, lo, hi, rng);
  if (n % 2 == 1) widths.push_back(centre);
  const std::vector<double> right = FillWidths(k, side, lo, hi, rng);
  widths.insert(widths.end(), right.begin(), right.end());
  return widths;
}

std::vector<double> WallLines(const std::vector<double>& widths, double size_m, double wall_m) {
  std::vector<double> lines{-0.5 * size_m};
  for (double w : widths) lines.push_back(lines.back() + wall_m + w);
  return lines;
}

constexpr int kDx[4] = {1, 0, -1, 0};  // east, north, west, south
constexpr int kDy[4] = {0, 1, 0, -1};

// The passage flag between cell (i, j) and its neighbour in direction d, or nullptr at the
// outer walls.
uint8_t* Passage(MazeLayout& m, int i, int j, int d) {
  const int nx = m.columns();
  const int ny = m.rows();
  const int ni = i + kDx[d];
  const int nj = j + kDy[d];
  if (ni < 0 || nj < 0 || ni >= nx || nj >= ny) return nullptr;
  switch (d) {
    case 0:
      return &m.open_east[i + nx * j];
    case 1:
      return &m.open_north[i + nx * j];
    case 2:
      return &m.open_east[ni + nx * j];
    default:
      return &m.open_north[i + nx * nj];
  }
}

}  // namespace

Result<MazeLayout> MakeMazeLayout(const MazeConfig& config, uint64_t seed) {
  if (Status s = internal::ValidateForGenerator(config, "maze"); !s) return Error{s.reason()};
  Rng rng(seed, "world/maze");
  const double t = config.wall_thickness_m;
  const int nx = internal::MazeCellCount(config.size_x_m, t, config.min_corridor_width_m,
                                         config.max_corridor_width_m);
  const int ny = internal::MazeCellCount(config.size_y_m, t, config.min_corridor_width_m,
                                         config.max_corridor_width_m);
  MazeLayout m;
  m.wall_thickness_m = t;
  m.column_widths_m = AxisWidths(nx, config.size_x_m, config, rng);
  m.row_widths_m = AxisWidths(ny, config.size_y_m, config, rng);
  m.x_walls_m = WallLines(m.column_widths_m, config.size_x_m, t);
  m.y_walls_m = WallLines(m.row_widths_m, config.size_y_m, t);
  m.open_east.assign(nx * ny, 0);
  m.open_north.assign(nx * ny, 0);
  m.start_column = nx / 2;
  m.start_row = ny / 2;

  // Recursive backtracker from the start cell: a uniform-ish spanning tree with long corridors.
  std::vector<uint8_t> visited(nx * ny, 0);
  std::vector<std::pair<int, int>> stack{{m.start_column, m.start_row}};
  visited[m.start_column + nx * m.start_row] = 1;
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    int options[4];
    int count = 0;
    for (int d = 0; d < 4; ++d) {
      const int ni = i + kDx[d];
      const int nj = j + kDy[d];
      if (Passage(m, i, j, d) != nullptr && !visited[ni + nx * nj]) options[count++] = d;
    }
    if (count == 0) {
      stack.pop_back();
      continue;
    }
    const int d = options[rng.UniformIndex(count)];
    *Passage(m, i, j, d) = 1;
    visited[(i + kDx[d]) + nx * (j + kDy[d])] = 1;
    stack.emplace_back(i + kDx[d], j + kDy[d]);
  }

  // The origin is free: with an even count it lies on a wall line, whose walls there go.
  std::vector<uint8_t*> forced;
  const int si = m.start_column;
  const int sj = m.start_row;
  if (nx % 2 == 0 && ny % 2 == 1) forced = {Passage(m, si, sj, 2)};
  if (nx % 2 == 1 && ny % 2 == 0) forced = {Passage(m, si, sj, 3)};
  if (nx % 2 == 0 && ny % 2 == 0) {
    forced = {Passage(m, si, sj, 2), Passage(m, si, sj, 3), Passage(m, si - 1, sj - 1, 0),
              Passage(m, si - 1, sj - 1, 1)};
  }
  for (uint8_t* p : forced) {
    if (p != nullptr && *p == 0) {
      *p = 1;
      ++m.loops;
    }
  }

  std::vector<uint8_t*> closed;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      for (int d = 0; d < 2; ++d) {
        uint8_t* p = Passage(m, i, j, d);
        if (p != nullptr && *p == 0) closed.push_back(p);
      }
    }
  }
  for (size_t i = closed.size(); i > 1; --i) std::swap(closed[i - 1], closed[rng.UniformIndex(i)]);
  const auto opened = static_cast<size_t>(std::lround(config.loop_fraction * closed.size()));
  for (size_t i = 0; i < opened; ++i) *closed[i] = 1;
  m.loops += static_cast<int32_t>(opened);
  return m;
}

Result<World> GenerateMaze(const MazeConfig& config, uint64_t seed) {
  Result<MazeLayout> made = MakeMazeLayout(config, seed);
  if (!made) return made.error();
  MazeLayout& m = *made;
  const int nx = m.columns();
  const int ny = m.rows();
  const double t = m.wall_thickness_m;
  const double hx = 0.5 * config.size_x_m;
  const double hy = 0.5 * config.size_y_m;
  const double hz = 0.5 * config.height_m;

  // The plan alternates wall lines and cells: interval 2k is wall line k, 2k + 1 is cell k.
  std::vector<double> x_edges;
  std::vector<double> y_edges;
  for (double a : m.x_walls_m) x_edges.insert(x_edges.end(), {a, a + t});
  for (double a : m.y_walls_m) y_edges.insert(y_edges.end(), {a, a + t});
  const auto vertical = [&](int line, int row) {  // wall segment on x line `line`
    return row >= 0 && row < ny &&
           (line == 0 || line == nx || m.open_east[(line - 1) + nx * row] == 0);
  };
  const auto horizontal = [&](int line, int column) {  // wall segment on y line `line`
    return column >= 0 && column < nx &&
           (line == 0 || line == ny || m.open_north[column + nx * (line - 1)] == 0);
  };
  const int pi = 2 * nx + 1;
  const int pj = 2 * ny + 1;
  std::vector<uint8_t> solid(pi * pj, 0);
  for (int J = 0; J < pj; ++J) {
    for (int I = 0; I < pi; ++I) {
      const int k = I / 2;
      const int l = J / 2;
      bool s = false;
      if (I % 2 == 0 && J % 2 == 0) {
        // A post stands where any wall segment ends.
        s = vertical(k, l - 1) || vertical(k, l) || horizontal(l, k - 1) || horizontal(l, k);
      } else if (I % 2 == 0) {
        s = vertical(k, l);
      } else if (J % 2 == 0) {
        s = horizontal(l, k);
      }
      solid[I + pi * J] = s;
    }
  }
  World world;
  world.mesh = ExtrudedPlanMesh(x_edges, y_edges, solid, -hz, hz);

  world.bounds = Eigen::AlignedBox3d(Vector3(-hx, -hy, -hz), Vector3(hx, hy, hz));
  world.start = Pose4Dof(Vector3::Zero(), 0.0);

  // Depth-first tour over the passages, every passage walked there and back: loops are
  // closed by walking to the already visited cell and returning.
  world.route.push_back(Vector3::Zero());
  const Vector3 first = m.CellCentre(m.start_column, m.start_row);
  if (!first.isZero(1e-9)) world.route.push_back(first);
  std::vector<uint8_t> visited(nx * ny, 0);
  MazeLayout walked = m;  // passage flags reused as "walked" flags
  std::fill(walked.open_east.begin(), walked.open_east.end(), 0);
  std::fill(walked.open_north.begin(), walked.open_north.end(), 0);
  struct Frame {
    int i, j, next_direction;
  };
  std::vector<Frame> stack{{m.start_column, m.start_row, 0}};
  visited[m.start_column + nx * m.start_row] = 1;
  while (!stack.empty()) {
    Frame& f = stack.back();
    if (f.next_direction == 4) {
      stack.pop_back();
      if (!stack.empty()) world.route.push_back(m.CellCentre(stack.back().i, stack.back().j));
      continue;
    }
    const int d = f.next_direction++;
    const uint8_t* open = Passage(m, f.i, f.j, d);
    if (open == nullptr || *open == 0) continue;
    uint8_t* done = Passage(walked, f.i, f.j, d);
    if (*done != 0) continue;
    *done = 1;
    const int ni = f.i + kDx[d];
    const int nj = f.j + kDy[d];
    world.route.push_back(m.CellCentre(ni, nj));
    if (visited[ni + nx * nj]) {
      world.route.push_back(m.CellCentre(f.i, f.j));
    } else {
      visited[ni + nx * nj] = 1;
      stack.push_back({ni, nj, 0});
    }
  }

  world.description =
      "maze " + internal::Num(config.size_x_m) + "x" + internal::Num(config.size_y_m) + "x" +
      internal::Num(config.height_m) + " m seed " + std::to_string(seed) + ", " +
      std::to_string(nx) + "x" + std::to_string(ny) + " cells, corridors " +
      internal::Num(config.min_corridor_width_m) + "-" +
      internal::Num(config.max_corridor_width_m) + " m, " + std::to_string(m.loops) + " loops";
  return internal::CheckRoute(std::move(world), "maze",
                              "make the corridors wider or the maze higher");
}

}  // namespace glocal::world
