#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "glocal/common/random.h"
#include "glocal/world/generators.h"
#include "internal.h"

namespace glocal::world {

namespace {
constexpr double kAxisStepM = 2.0;      // spacing of the axis points of a tube
constexpr double kTubeGapM = 2.0;       // rock left between tubes that must stay apart
constexpr double kChamberScale = 1.15;  // junction chamber radius / widest tube there
constexpr double kMaxGridPoints = 1.5e8;
}  // namespace

void TunnelsConfig::Validate(ConfigErrors& e) const {
  e.Check(size_x_m > 0.0, "size_x_m", size_x_m, "must be > 0");
  e.Check(size_y_m > 0.0, "size_y_m", size_y_m, "must be > 0");
  e.Check(size_z_m > 0.0, "size_z_m", size_z_m, "must be > 0");
  e.Check(min_diameter_m > 0.0, "min_diameter_m", min_diameter_m, "must be > 0");
  e.Check(max_diameter_m >= min_diameter_m, "max_diameter_m", max_diameter_m,
          "must be >= min_diameter_m (" + ConfigErrors::Describe(min_diameter_m) + ")");
  e.Check(junctions >= 3 && junctions <= 1000, "junctions", junctions, "must be in [3, 1000]");
  e.Check(dead_ends >= 0 && dead_ends <= 1000, "dead_ends", dead_ends, "must be in [0, 1000]");
  e.Check(surface_resolution_m > 0.0 && surface_resolution_m <= 0.25 * min_diameter_m,
          "surface_resolution_m", surface_resolution_m,
          "must be in (0, min_diameter_m / 4 = " + ConfigErrors::Describe(0.25 * min_diameter_m) +
              "] to resolve the narrowest tube");
  if (!e.ok()) return;
  e.Check(size_z_m >= max_diameter_m, "size_z_m", size_z_m,
          "must be >= max_diameter_m (" + ConfigErrors::Describe(max_diameter_m) +
              ") for the widest tube to fit");
  e.Check(size_x_m >= 4.0 * max_diameter_m, "size_x_m", size_x_m,
          "must be >= 4 * max_diameter_m (" + ConfigErrors::Describe(4.0 * max_diameter_m) + ")");
  e.Check(size_y_m >= 4.0 * max_diameter_m, "size_y_m", size_y_m,
          "must be >= 4 * max_diameter_m (" + ConfigErrors::Describe(4.0 * max_diameter_m) + ")");
  const double h = surface_resolution_m;
  const double points = (size_x_m / h + 8) * (size_y_m / h + 8) * (size_z_m / h + 8);
  e.Check(points <= kMaxGridPoints, "surface_resolution_m", surface_resolution_m,
          "gives " + ConfigErrors::Describe(points) + " grid points over the extent, above " +
              ConfigErrors::Describe(kMaxGridPoints) + ": make it coarser");
}

namespace {

using Vector2 = Eigen::Vector2d;

Vector2 Xy(const Vector3& p) { return p.head<2>(); }

double Cross(const Vector2& a, const Vector2& b) { return a.x() * b.y() - a.y() * b.x(); }

bool SegmentsCross(const Vector2& a, const Vector2& b, const Vector2& c, const Vector2& d) {
  const double d1 = Cross(b - a, c - a);
  const double d2 = Cross(b - a, d - a);
  const double d3 = Cross(d - c, a - c);
  const double d4 = Cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

double PointSegmentDistance3(const Vector3& p, const Vector3& a, const Vector3& b) {
  const Vector3 ab = b - a;
  const double len_sq = ab.squaredNorm();
  const double t = len_sq > 0.0 ? std::clamp((p - a).dot(ab) / len_sq, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// How strictly a new tube must keep away from the rest of the network.
enum class Fit {
  kApart,       // kTubeGapM of rock between the tube surfaces
  kClose,       // the surfaces do not touch
  kNoCrossing,  // in plan view the straight lines between the nodes do not cross
  kAny,
};

class NetworkBuilder {
 public:
  NetworkBuilder(const TunnelsConfig& c, uint64_t seed)
      : c_(c),
        rng_(seed, "world/tunnels"),
        r_min_(0.5 * c.min_diameter_m),
        r_max_(0.5 * c.max_diameter_m),
        ax_(0.5 * c.size_x_m - r_max_),
        ay_(0.5 * c.size_y_m - r_max_),
        az_(0.5 * c.size_z_m - r_max_) {}

  Result<TunnelsLayout> Build() {
    PlaceJunctions();
    SpanningTree();
    CloseLeaves();
    if (Status s = AddDeadEnds(); !s) return Error{s.reason()};
    SizeChambers();
    return std::move(layout_);
  }

 private:
  void PlaceJunctions() {
    const int n = c_.junctions;
    spacing_ = 0.75 * std::sqrt(4.0 * ax_ * ay_ / n);
    std::vector<Vector3> p{Vector3::Zero()};  // a tube passes through the centre: the start
    int failures = 0;
    while (static_cast<int>(p.size()) < n) {
      const Vector3 q(rng_.Uniform(-ax_, ax_), rng_.Uniform(-ay_, ay_), rng_.Uniform(-az_, az_));
      bool ok = true;
      for (const Vector3& o : p) ok = ok && (Xy(q) - Xy(o)).norm() >= spacing_;
      if (ok) {
        p.push_back(q);
        failures = 0;
      } else if (++failures == 500) {
        spacing_ *= 0.9;
        failures = 0;
      }
    }
    // Stretch each half-axis so the network spans the whole extent; spacing only grows.
    for (int k = 0; k < 2; ++k) {
      const double limit = k == 0 ? ax_ : ay_;
      double hi = 0.0;
      double lo = 0.0;
      for (const Vector3& q : p) {
        hi = std::max(hi, q[k]);
        lo = std::min(lo, q[k]);
      }
      for (Vector3& q : p) {
        if (q[k] > 0.0 && hi > 0.0) q[k] *= limit / hi;
        if (q[k] < 0.0 && lo < 0.0) q[k] *= -limit / lo;
      }
    }
    for (const Vector3& q : p) layout_.nodes.push_back({q, 0.0, false});
    degree_.assign(p.size(), 0);
  }

  double PlanDistance(int a, int b) const {
    return (Xy(layout_.nodes[a].position) - Xy(layout_.nodes[b].position)).norm();
  }

  // Prim's tree in plan view: its edges never cross.
  void SpanningTree() {
    const int n = static_cast<int>(layout_.nodes.size());
    std::vector<uint8_t> in(n, 0);
    std::vector<double> best(n, std::numeric_limits<double>::infinity());
    std::vector<int> parent(n, -1);
    best[0] = 0.0;
    for (int round = 0; round < n; ++round) {
      int u = -1;
      for (int i = 0; i < n; ++i) {
        if (!in[i] && (u < 0 || best[i] < best[u])) u = i;
      }
      in[u] = 1;
      if (parent[u] >= 0) Add(MakeEdge(parent[u], u, layout_.nodes[u].position));
      for (int v = 0; v < n; ++v) {
        if (!in[v] && PlanDistance(u, v) < best[v]) {
          best[v] = PlanDistance(u, v);
          parent[v] = u;
        }
      }
    }
  }

  // A tube of random width from node a to point q (node b), meandering sideways and up and
  // down between its ends.
  TunnelEdge MakeEdge(int a, int b, const Vector3& q) {
    TunnelEdge edge;
    edge.from = a;
    edge.to = b;
    edge.radius_m = rng_.Uniform(r_min_, r_max_);
    const Vector3 p = layout_.nodes[a].position;
    const Vector3 d = q - p;
    const double length = d.norm();
    const Vector3 side = Vector3(-d.y(), d.x(), 0.0).normalized();
    const double lateral = std::min(0.05 * length, 1.5);
    const double vertical = std::min(0.1 * length, az_);
    const double w1 = rng_.Uniform(-lateral, lateral);
    const double w2 = rng_.Uniform(-lateral, lateral);
    const double v1 = rng_.Uniform(-vertical, vertical);
    const double v2 = rng_.Uniform(-vertical, vertical);
    const int n = std::max(2, static_cast<int>(std::ceil(length / kAxisStepM)) + 1);
    for (int s = 0; s < n; ++s) {
      const double t = static_cast<double>(s) / (n - 1);
      const double s1 = std::sin(std::numbers::pi * t);
      const double s2 = std::sin(2.0 * std::numbers::pi * t);
      Vector3 x = p + t * d + side * (w1 * s1 + w2 * s2);
      x.z() += v1 * s1 + v2 * s2;
      edge.axis.emplace_back(std::clamp(x.x(), -ax_, ax_), std::clamp(x.y(), -ay_, ay_),
                             std::clamp(x.z(), -az_, az_));
    }
    // Ends exactly at the nodes, whatever the rounding of the meander.
    edge.axis.front() = p;
    edge.axis.back() = q;
    return edge;
  }

  void Add(TunnelEdge edge) {
    ++degree_[edge.from];
    ++degree_[edge.to];
    layout_.edges.push_back(std::move(edge));
  }

  bool Adjacent(int a, int b) const {
    for (const TunnelEdge& e : layout_.edges) {
      if ((e.from == a && e.to == b) || (e.from == b && e.to == a)) return true;
    }
    return false;
  }

  static double PolylineDistance(const Vector3& p, const std::vector<Vector3>& axis) {
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 1; i < axis.size(); ++i) {
      best = std::min(best, PointSegmentDistance3(p, axis[i - 1], axis[i]));
    }
    return best;
  }

  // Whether the candidate keeps clear of the network. Near a junction it shares with another
  // tube the two necessarily meet; beyond that they must have diverged.
  bool Fits(const TunnelEdge& candidate, Fit fit) const {
    if (fit == Fit::kAny) return true;
    const Vector3 a = candidate.axis.front();
    const Vector3 b = candidate.axis.back();
    if (fit == Fit::kNoCrossing) {
      for (const TunnelEdge& e : layout_.edges) {
        const bool shared = e.from == candidate.from || e.to == candidate.from ||
                            e.from == candidate.to || e.to == candidate.to;
        if (!shared && SegmentsCross(Xy(a), Xy(b), Xy(layout_.nodes[e.from].position),
                                     Xy(layout_.nodes[e.to].position))) {
          return false;
        }
      }
      return true;
    }
    const double gap = fit == Fit::kApart ? kTubeGapM : 0.0;
    // Points of the candidate every half metre.
    std::vector<Vector3> samples;
    for (size_t i = 1; i < candidate.axis.size(); ++i) {
      const Vector3& p = candidate.axis[i - 1];
      const Vector3& q = candidate.axis[i];
      const int n = std::max(1, static_cast<int>(std::ceil((q - p).norm() / 0.5)));
      for (int s = 0; s < n; ++s) samples.push_back(p + (q - p) * (static_cast<double>(s) / n));
    }
    samples.push_back(b);
    for (const TunnelEdge& e : layout_.edges) {
      const double needed = candidate.radius_m + e.radius_m + gap;
      std::vector<Vector3> shared;
      for (int node : {e.from, e.to}) {
        if (node == candidate.from || node == candidate.to) {
          shared.push_back(layout_.nodes[node].position);
        }
      }
      for (const Vector3& p : samples) {
        bool near_shared = false;
        for (const Vector3& s : shared) near_shared = near_shared || (p - s).norm() < needed + 1.0;
        if (!near_shared && PolylineDistance(p, e.axis) < needed) return false;
      }
    }
    for (int i = 0; i < static_cast<int>(layout_.nodes.size()); ++i) {
      if (i == candidate.from || i == candidate.to) continue;
      const double needed = candidate.radius_m + r_max_ + gap;
      if (PolylineDistance(layout_.nodes[i].position, candidate.axis) < needed) return false;
    }
    return true;
  }

  // Joins every leaf of the tree to a near junction: loops, and no unintended dead ends.
  void CloseLeaves() {
    const int n = static_cast<int>(layout_.nodes.size());
    for (int leaf = 0; leaf < n; ++leaf) {
      if (degree_[leaf] != 1) continue;
      std::vector<int> candidates;
      for (int v = 0; v < n; ++v) {
        if (v != leaf && !Adjacent(leaf, v)) candidates.push_back(v);
      }
      std::stable_sort(candidates.begin(), candidates.end(),
                       [&](int x, int y) { return PlanDistance(leaf, x) < PlanDistance(leaf, y); });
      bool done = false;
      for (Fit fit : {Fit::kApart, Fit::kNoCrossing, Fit::kAny}) {
        for (int v : candidates) {
          if (fit == Fit::kApart && PlanDistance(leaf, v) > 2.5 * spacing_) break;
          TunnelEdge edge = MakeEdge(leaf, v, layout_.nodes[v].position);
          if (Fits(edge, fit)) {
            Add(std::move(edge));
            ++layout_.loops;
            done = true;
            break;
          }
        }
        if (done) break;
      }
    }
    if (layout_.loops > 0) return;
    // A tree without leaves to close still gets one loop: revisits make loop closures.
    for (int a = 0; a < n && layout_.loops == 0; ++a) {
      for (int b = a + 1; b < n; ++b) {
        if (Adjacent(a, b) || PlanDistance(a, b) > 2.5 * spacing_) continue;
        TunnelEdge edge = MakeEdge(a, b, layout_.nodes[b].position);
        if (Fits(edge, Fit::kApart)) {
          Add(std::move(edge));
          ++layout_.loops;
          break;
        }
      }
    }
  }

  Status AddDeadEnds() {
    const int junctions = static_cast<int>(layout_.nodes.size());
    for (int k = 0; k < c_.dead_ends; ++k) {
      // The least connected junctions branch first.
      std::vector<int> order(junctions);
      for (int i = 0; i < junctions; ++i) order[i] = i;
      std::stable_sort(order.begin(), order.end(),
                       [&](int x, int y) { return degree_[x] < degree_[y]; });
      bool placed = false;
      const int end = static_cast<int>(layout_.nodes.size());
      for (Fit fit : {Fit::kApart, Fit::kClose}) {
        for (int j : order) {
          for (int attempt = 0; attempt < 40 && !placed; ++attempt) {
            const double angle = rng_.Uniform(0.0, 2.0 * std::numbers::pi);
            const double length = rng_.Uniform(0.4, 0.8) * spacing_;
            const double dz = rng_.Uniform(-1.0, 1.0) * std::min(az_, 0.15 * length);
            const Vector3& p = layout_.nodes[j].position;
            const Vector3 q(p.x() + length * std::cos(angle), p.y() + length * std::sin(angle),
                            std::clamp(p.z() + dz, -az_, az_));
            if (std::abs(q.x()) > ax_ || std::abs(q.y()) > ay_) continue;
            TunnelEdge edge = MakeEdge(j, end, q);
            if (!Fits(edge, fit)) continue;
            layout_.nodes.push_back({q, 0.0, true});
            degree_.push_back(0);
            Add(std::move(edge));
            placed = true;
          }
          if (placed) break;
        }
        if (placed) break;
      }
      if (!placed) {
        return Error{"tunnels: only " + std::to_string(k) + " of " + std::to_string(c_.dead_ends) +
                     " dead ends fit in the " + internal::Num(c_.size_x_m) + " x " +
                     internal::Num(c_.size_y_m) + " m extent; lower dead_ends or enlarge it"};
      }
    }
    layout_.dead_ends = c_.dead_ends;
    return Status::Ok();
  }

  // A junction is a chamber a little wider than its widest tube.
  void SizeChambers() {
    for (const TunnelEdge& e : layout_.edges) {
      for (int node : {e.from, e.to}) {
        TunnelNode& n = layout_.nodes[node];
        if (!n.dead_end) n.radius_m = std::max(n.radius_m, e.radius_m);
      }
    }
    for (TunnelNode& n : layout_.nodes) {
      if (!n.dead_end) n.radius_m = std::min(r_max_, kChamberScale * n.radius_m);
    }
  }

  const TunnelsConfig& c_;
  Rng rng_;
  double r_min_, r_max_;
  double ax_, ay_, az_;  // half-extent of the tube axes
  double spacing_ = 0.0;
  std::vector<int> degree_;
  TunnelsLayout layout_;
};

// The free space as a signed distance (negative inside a tube) sampled on a grid.
class DistanceGrid {
 public:
  DistanceGrid(const Eigen::AlignedBox3d& box, double h) : h_(h), origin_(box.min()) {
    for (int k = 0; k < 3; ++k) {
      n_[k] = static_cast<int>(std::ceil(box.sizes()[k] / h)) + 1;
    }
    f_.assign(static_cast<size_t>(n_[0]) * n_[1] * n_[2], kFar);
  }

  // Union with the set of points within r of segment ab (a sphere when a == b).
  void AddCapsule(const Vector3& a, const Vector3& b, double r) {
    std::array<int, 3> lo;
    std::array<int, 3> hi;
    for (int k = 0; k < 3; ++k) {
      // Beyond r + 2h the value cannot decide a sign change on a grid edge.
      const double margin = r + 2.0 * h_;
      lo[k] = std::max(
          0, static_cast<int>(std::floor((std::min(a[k], b[k]) - margin - origin_[k]) / h_)));
      hi[k] =
          std::min(n_[k] - 1,
                   static_cast<int>(std::ceil((std::max(a[k], b[k]) + margin - origin_[k]) / h_)));
    }
    for (int z = lo[2]; z <= hi[2]; ++z) {
      for (int y = lo[1]; y <= hi[1]; ++y) {
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const double d = PointSegmentDistance3(Point(x, y, z), a, b) - r;
          float& f = f_[Index(x, y, z)];
          f = std::min(f, static_cast<float>(d));
        }
      }
    }
  }

  // Naive surface nets: one vertex per cell the surface passes (the mean of its edge
  // crossings), one quad per grid edge with a sign change. The result is closed wherever the
  // grid border is solid, and faces the free (negative) side.
  TriangleMesh Mesh() const {
    TriangleMesh mesh;
    const std::array<int, 3> cells{n_[0] - 1, n_[1] - 1, n_[2] - 1};
    std::vector<int32_t> vertex(static_cast<size_t>(cells[0]) * cells[1] * cells[2], -1);
    const auto cell_index = [&](int x, int y, int z) {
      return static_cast<size_t>(x) +
             static_cast<size_t>(cells[0]) * (y + static_cast<size_t>(cells[1]) * z);
    };
    static constexpr int kEdges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                          {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (int z = 0; z < cells[2]; ++z) {
      for (int y = 0; y < cells[1]; ++y) {
        for (int x = 0; x < cells[0]; ++x) {
          float v[8];
          int inside = 0;
          for (int c = 0; c < 8; ++c) {
            v[c] = f_[Index(x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1))];
            inside += v[c] < 0.0f;
          }
          if (inside == 0 || inside == 8) continue;
          Vector3 sum = Vector3::Zero();
          int count = 0;
          for (const auto& e : kEdges) {
            const float f0 = v[e[0]];
            const float f1 = v[e[1]];
            if ((f0 < 0.0f) == (f1 < 0.0f)) continue;
            const double t = static_cast<double>(f0) / (static_cast<double>(f0) - f1);
            const Vector3 p0 = Corner(e[0]);
            sum += p0 + t * (Corner(e[1]) - p0);
            ++count;
          }
          const Vector3 p = Point(x, y, z) + h_ * (sum / count);
          vertex[cell_index(x, y, z)] = static_cast<int32_t>(mesh.vertices.size());
          mesh.vertices.push_back(p.cast<float>());
        }
      }
    }
    for (int z = 0; z < n_[2]; ++z) {
      for (int y = 0; y < n_[1]; ++y) {
        for (int x = 0; x < n_[0]; ++x) {
          const std::array<int, 3> g{x, y, z};
          const bool in0 = f_[Index(x, y, z)] < 0.0f;
          for (int a = 0; a < 3; ++a) {
            std::array<int, 3> g1 = g;
            if (++g1[a] >= n_[a]) continue;
            const bool in1 = f_[Index(g1[0], g1[1], g1[2])] < 0.0f;
            if (in0 == in1) continue;
            const int b = (a + 1) % 3;
            const int c = (a + 2) % 3;
            // The grid border is solid, so the four cells around a crossing edge exist.
            assert(g[b] >= 1 && g[c] >= 1 && g[b] < cells[b] && g[c] < cells[c]);
            const auto cell = [&](int db, int dc) {
              std::array<int, 3> q = g;
              q[b] -= db;
              q[c] -= dc;
              return vertex[cell_index(q[0], q[1], q[2])];
            };
            // Counter-clockwise seen from +a; reversed when the free side is -a.
            std::array<int32_t, 4> quad{cell(1, 1), cell(0, 1), cell(0, 0), cell(1, 0)};
            if (!in1) std::swap(quad[1], quad[3]);
            const auto at = [&](int i) { return mesh.vertices[quad[i]]; };
            if ((at(0) - at(2)).squaredNorm() <= (at(1) - at(3)).squaredNorm()) {
              mesh.triangles.emplace_back(quad[0], quad[1], quad[2]);
              mesh.triangles.emplace_back(quad[0], quad[2], quad[3]);
            } else {
              mesh.triangles.emplace_back(quad[1], quad[2], quad[3]);
              mesh.triangles.emplace_back(quad[1], quad[3], quad[0]);
            }
          }
        }
      }
    }
    return mesh;
  }

 private:
  static constexpr float kFar = 1e3f;

  size_t Index(int x, int y, int z) const {
    return static_cast<size_t>(x) +
           static_cast<size_t>(n_[0]) * (y + static_cast<size_t>(n_[1]) * z);
  }
  Vector3 Point(int x, int y, int z) const { return origin_ + h_ * Vector3(x, y, z); }
  static Vector3 Corner(int c) { return Vector3(c & 1, (c >> 1) & 1, (c >> 2) & 1); }

  double h_;
  Vector3 origin_;
  std::array<int, 3> n_;
  std::vector<float> f_;
};

}  // namespace

Result<TunnelsLayout> MakeTunnelsLayout(const TunnelsConfig& config, uint64_t seed) {
  if (Status s = internal::ValidateForGenerator(config, "tunnels"); !s) return Error{s.reason()};
  return NetworkBuilder(config, seed).Build();
}

Result<World> GenerateTunnels(const TunnelsConfig& config, uint64_t seed) {
  Result<TunnelsLayout> made = MakeTunnelsLayout(config, seed);
  if (!made) return made.error();
  const TunnelsLayout& layout = *made;
  const Vector3 half(0.5 * config.size_x_m, 0.5 * config.size_y_m, 0.5 * config.size_z_m);
  const Eigen::AlignedBox3d extent(-half, half);
  const double h = config.surface_resolution_m;
  // Three solid grid layers around the extent close the surface at the border.
  DistanceGrid grid(
      Eigen::AlignedBox3d(-half - Vector3::Constant(3 * h), half + Vector3::Constant(3 * h)), h);
  for (const TunnelEdge& e : layout.edges) {
    for (size_t i = 1; i < e.axis.size(); ++i)
      grid.AddCapsule(e.axis[i - 1], e.axis[i], e.radius_m);
  }
  for (const TunnelNode& n : layout.nodes) {
    if (n.radius_m > 0.0) grid.AddCapsule(n.position, n.position, n.radius_m);
  }

  World world;
  world.mesh = grid.Mesh();
  world.bounds = extent;
  world.bounds.extend(world.mesh.Bounds());
  world.start = Pose4Dof(layout.nodes[0].position, 0.0);

  // Depth-first tour along the tube axes; a tube back to a visited junction is walked there
  // and back, so every tube is flown.
  std::vector<std::vector<int>> incident(layout.nodes.size());
  for (int i = 0; i < static_cast<int>(layout.edges.size()); ++i) {
    incident[layout.edges[i].from].push_back(i);
    incident[layout.edges[i].to].push_back(i);
  }
  const auto walk = [&](int edge, int from) {
    const std::vector<Vector3>& axis = layout.edges[edge].axis;
    if (layout.edges[edge].from == from) {
      world.route.insert(world.route.end(), axis.begin() + 1, axis.end());
    } else {
      world.route.insert(world.route.end(), axis.rbegin() + 1, axis.rend());
    }
  };
  const auto other = [&](int edge, int node) {
    return layout.edges[edge].from == node ? layout.edges[edge].to : layout.edges[edge].from;
  };
  std::vector<uint8_t> visited(layout.nodes.size(), 0);
  std::vector<uint8_t> walked(layout.edges.size(), 0);
  struct Frame {
    int node, via, next;
  };
  std::vector<Frame> stack{{0, -1, 0}};
  visited[0] = 1;
  world.route.push_back(layout.nodes[0].position);
  while (!stack.empty()) {
    Frame& f = stack.back();
    if (f.next == static_cast<int>(incident[f.node].size())) {
      const int via = f.via;
      const int node = f.node;
      stack.pop_back();
      if (via >= 0) walk(via, node);
      continue;
    }
    const int e = incident[f.node][f.next++];
    if (walked[e]) continue;
    walked[e] = 1;
    const int node = f.node;
    const int next = other(e, node);
    walk(e, node);
    if (visited[next]) {
      walk(e, next);
    } else {
      visited[next] = 1;
      stack.push_back({next, e, 0});
    }
  }

  world.description =
      "tunnels " + internal::Num(config.size_x_m) + "x" + internal::Num(config.size_y_m) + "x" +
      internal::Num(config.size_z_m) + " m seed " + std::to_string(seed) + ", " +
      std::to_string(config.junctions) + " junctions, " + std::to_string(layout.dead_ends) +
      " dead ends, " + std::to_string(layout.loops) + " loops, " +
      std::to_string(layout.edges.size()) + " tubes " + internal::Num(config.min_diameter_m) + "-" +
      internal::Num(config.max_diameter_m) + " m wide";
  return internal::CheckRoute(std::move(world), "tunnels",
                              "make the tubes wider or surface_resolution_m finer");
}

}  // namespace glocal::world
