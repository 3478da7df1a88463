#include "glocal/planning/local_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <vector>

#include "fake_map.h"
#include "glocal/common/random.h"

namespace glocal::planning {
namespace {

using Eigen::Vector3d;

// value(v) by the definition, for the given active tree (parents[root] == kNoViewpoint): walk
// every node's path to the root and credit its ratio to every viewpoint on that path.
std::vector<double> ReferenceValues(const ViewpointGraph& graph,
                                    const std::vector<ViewpointId>& parents) {
  std::vector<double> values(graph.size(), 0.0);
  for (ViewpointId u = 0; u < graph.size(); ++u) {
    if (parents[u] == kNoViewpoint) continue;
    double gain = 0.0;
    double cost = 0.0;
    for (ViewpointId w = u; parents[w] != kNoViewpoint; w = parents[w]) {
      gain += graph.viewpoint(w).gain_voxels;
      cost += (graph.viewpoint(w).position_O - graph.viewpoint(parents[w]).position_O).norm();
    }
    for (ViewpointId w = u;; w = parents[w]) {
      values[w] = std::max(values[w], gain / cost);
      if (parents[w] == kNoViewpoint) break;
    }
  }
  return values;
}

std::vector<ViewpointId> Parents(const ViewpointGraph& graph) {
  std::vector<ViewpointId> parents(graph.size());
  for (ViewpointId v = 0; v < graph.size(); ++v) parents[v] = graph.parent(v);
  return parents;
}

// w lies in the subtree of v (v included).
bool InSubtree(const std::vector<ViewpointId>& parents, ViewpointId w, ViewpointId v) {
  for (; w != kNoViewpoint; w = parents[w]) {
    if (w == v) return true;
  }
  return false;
}

// The active edges are graph edges and every viewpoint's active path ends at the root.
void ExpectSpanningTree(const ViewpointGraph& graph) {
  ASSERT_EQ(graph.parent(graph.root()), kNoViewpoint);
  for (ViewpointId v = 0; v < graph.size(); ++v) {
    if (v == graph.root()) continue;
    ASSERT_NE(graph.parent(v), kNoViewpoint) << v;
    EXPECT_TRUE(graph.HasEdge(v, graph.parent(v))) << v;
    ViewpointId w = v;
    size_t steps = 0;
    while (w != graph.root() && steps <= graph.size()) {
      w = graph.parent(w);
      ++steps;
    }
    EXPECT_EQ(w, graph.root()) << "viewpoint " << v << " is on a loop";
  }
}

Viewpoint At(double x, double y, double z, double gain) { return {Vector3d(x, y, z), 0.0, gain}; }

TEST(ViewpointGraphTest, ValueOfAChainCountsTheGainBeyond) {
  // root - a (gain 1) - b (gain 5), root - c (gain 2), unit edges: a alone is worth 1 per metre,
  // but the tour through a to b collects 6 in 2 m, so a (3) beats c (2).
  ViewpointGraph graph(At(0, 0, 0, 0));
  const ViewpointId a = graph.Add(At(1, 0, 0, 1), std::vector<ViewpointId>{0});
  const ViewpointId b = graph.Add(At(2, 0, 0, 5), std::vector<ViewpointId>{a});
  const ViewpointId c = graph.Add(At(0, 1, 0, 2), std::vector<ViewpointId>{0});
  const RewiringStats stats = graph.Optimize(100);
  EXPECT_TRUE(stats.converged);
  EXPECT_EQ(stats.switches, 0);
  const std::vector<double> values = graph.Values();
  EXPECT_DOUBLE_EQ(values[a], 3.0);
  EXPECT_DOUBLE_EQ(values[b], 3.0);
  EXPECT_DOUBLE_EQ(values[c], 2.0);
  EXPECT_DOUBLE_EQ(values[graph.root()], 3.0);
  EXPECT_EQ(graph.BestRootChild(values), a);
}

TEST(ViewpointGraphTest, RewiringSwitchesActiveEdgesAndTheTarget) {
  // A unit square root, c (gain 1), b (gain 20), a (gain 3); b starts on c's branch, where the
  // best tour is root-c-b (21 / 2 m = 10.5) and c is the target. Through a it collects 23 / 2 m
  // = 11.5: rewiring moves b under a, then c under b (24 / 3 m = 8 beats c alone, 1), and a
  // becomes the target.
  ViewpointGraph graph(At(0, 0, 0, 0));
  const ViewpointId c = graph.Add(At(0, 1, 0, 1), std::vector<ViewpointId>{0});
  const ViewpointId b = graph.Add(At(1, 1, 0, 20), std::vector<ViewpointId>{c});
  const ViewpointId a = graph.Add(At(1, 0, 0, 3), std::vector<ViewpointId>{0, b});

  ViewpointGraph unchanged = graph;
  const RewiringStats none = unchanged.Optimize(0);
  EXPECT_EQ(none.sweeps, 0);
  EXPECT_FALSE(none.converged);
  const std::vector<double> before = unchanged.Values();
  EXPECT_DOUBLE_EQ(before[c], 10.5);
  EXPECT_DOUBLE_EQ(before[a], 3.0);
  EXPECT_EQ(unchanged.BestRootChild(before), c);

  const RewiringStats stats = graph.Optimize(100);
  EXPECT_TRUE(stats.converged);
  EXPECT_EQ(stats.switches, 2);
  EXPECT_EQ(stats.sweeps, 3);  // b switches, then c, then nothing
  EXPECT_EQ(graph.parent(a), graph.root());
  EXPECT_EQ(graph.parent(b), a);
  EXPECT_EQ(graph.parent(c), b);
  ExpectSpanningTree(graph);
  const std::vector<double> after = graph.Values();
  EXPECT_DOUBLE_EQ(after[a], 11.5);
  EXPECT_DOUBLE_EQ(after[c], 8.0);
  EXPECT_EQ(graph.BestRootChild(after), a);
}

TEST(ViewpointGraphTest, RewiringReachesALoopFreeLocalOptimumOnRandomGraphs) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE(seed);
    Rng rng(seed, "graph");
    ViewpointGraph graph(At(0, 0, 0, 0));
    for (int i = 0; i < 60; ++i) {
      const Vector3d p(rng.Uniform(-5, 5), rng.Uniform(-5, 5), rng.Uniform(-1, 1));
      std::vector<ViewpointId> neighbours;
      const int wanted = 1 + static_cast<int>(rng.UniformIndex(4));
      for (int k = 0; k < wanted; ++k) {
        const auto n = static_cast<ViewpointId>(rng.UniformIndex(graph.size()));
        if (std::find(neighbours.begin(), neighbours.end(), n) == neighbours.end()) {
          neighbours.push_back(n);
        }
      }
      graph.Add({p, 0.0, std::floor(rng.Uniform(0, 100))}, neighbours);
    }
    const std::vector<double> before = graph.Values();
    const RewiringStats stats = graph.Optimize(1000);
    ASSERT_TRUE(stats.converged);
    EXPECT_GT(stats.switches, 0);
    ExpectSpanningTree(graph);

    const std::vector<ViewpointId> parents = Parents(graph);
    const std::vector<double> values = graph.Values();
    const std::vector<double> reference = ReferenceValues(graph, parents);
    for (ViewpointId v = 0; v < graph.size(); ++v) {
      EXPECT_NEAR(values[v], reference[v], 1e-9 * reference[v]) << v;
    }
    // A switch only ever raises the best ratio of the switched subtree: the best tour overall
    // never gets worse.
    EXPECT_GE(values[graph.root()], before[graph.root()]);
    // Fixed point: no viewpoint gains by another active edge that closes no loop.
    for (ViewpointId v = 0; v < graph.size(); ++v) {
      if (v == graph.root()) continue;
      for (const Neighbor& n : graph.neighbors(v)) {
        if (InSubtree(parents, n.id, v)) continue;
        std::vector<ViewpointId> alternative = parents;
        alternative[v] = n.id;
        EXPECT_LE(ReferenceValues(graph, alternative)[v], values[v] * (1.0 + 1e-6))
            << "viewpoint " << v << " via " << n.id;
      }
    }
  }
}

TEST(ViewpointGraphTest, RerootReversesThePathToTheOldRoot) {
  ViewpointGraph graph(At(0, 0, 0, 0));
  const ViewpointId a = graph.Add(At(1, 0, 0, 1), std::vector<ViewpointId>{0});
  const ViewpointId b = graph.Add(At(2, 0, 0, 1), std::vector<ViewpointId>{a});
  const ViewpointId c = graph.Add(At(1, 1, 0, 1), std::vector<ViewpointId>{a});
  graph.Reroot(b);
  EXPECT_EQ(graph.root(), b);
  EXPECT_EQ(graph.parent(b), kNoViewpoint);
  EXPECT_EQ(graph.parent(a), b);
  EXPECT_EQ(graph.parent(0), a);
  EXPECT_EQ(graph.parent(c), a);
  ExpectSpanningTree(graph);
  // The old root counts now: the tour b-a-root collects 1 + 0 in 2 m.
  EXPECT_DOUBLE_EQ(graph.Values()[0], 0.5);
}

TEST(ViewpointGraphTest, RemoveEdgesKeepsSurvivingBranchesAndReattachesOrphans) {
  // root(0) - a(1) - b(2); a - c(3) - d(4); root - e(5) - c (not active).
  ViewpointGraph graph(At(0, 0, 0, 0));
  const ViewpointId a = graph.Add(At(1, 0, 0, 1), std::vector<ViewpointId>{0});
  const ViewpointId b = graph.Add(At(2, 0, 0, 1), std::vector<ViewpointId>{a});
  const ViewpointId c = graph.Add(At(1, 1, 0, 1), std::vector<ViewpointId>{a});
  const ViewpointId d = graph.Add(At(1, 2, 0, 1), std::vector<ViewpointId>{c});
  const ViewpointId e = graph.Add(At(0, 1, 0, 1), std::vector<ViewpointId>{0, c});
  std::vector<std::pair<ViewpointId, ViewpointId>> asked;
  const std::vector<ViewpointId> new_id = graph.RemoveEdges([&](ViewpointId x, ViewpointId y) {
    asked.emplace_back(x, y);
    return (x == a && y == b) || (x == a && y == c);
  });
  EXPECT_EQ(asked.size(), 6u);  // every edge once
  ASSERT_EQ(graph.size(), 5u);  // b lost its only edge
  EXPECT_EQ(new_id[b], kNoViewpoint);
  EXPECT_EQ(new_id[0], 0u);
  EXPECT_EQ(new_id[a], 1u);
  EXPECT_EQ(new_id[c], 2u);
  EXPECT_EQ(new_id[d], 3u);
  EXPECT_EQ(new_id[e], 4u);
  EXPECT_EQ(graph.parent(new_id[a]), 0u);         // path survived
  EXPECT_EQ(graph.parent(new_id[e]), 0u);         // path survived
  EXPECT_EQ(graph.parent(new_id[c]), new_id[e]);  // re-attached over the surviving edge
  EXPECT_EQ(graph.parent(new_id[d]), new_id[c]);
  EXPECT_FALSE(graph.HasEdge(new_id[a], new_id[c]));
  EXPECT_EQ(graph.Edges().size(), 4u);
  EXPECT_EQ(graph.viewpoint(new_id[d]).position_O, Vector3d(1, 2, 0));
  ExpectSpanningTree(graph);
}

// A box room (floor at z = -2, ceiling at z = 2), all of it observed, with a pillar.
test::FakeMap Room() {
  test::FakeMap map;
  map.AddObserved({-12, -12, -3}, {12, 12, 3});
  map.AddObstacle({-12, -12, -3}, {12, 12, -2});
  map.AddObstacle({-12, -12, 2}, {12, 12, 3});
  map.AddObstacle({2, -1, -2}, {3, 1, 2});
  return map;
}

ViewpointGain GainRisingWithX(const Vector3d& p, double yaw) {
  return {std::max(0.0, 50.0 + 10.0 * p.x()), yaw + 0.25};
}

LocalPlanner Expanded(const test::FakeMap& map, uint64_t seed, int steps) {
  LocalPlanner planner(LocalPlannerConfig{}, seed);
  planner.Reset(Vector3d::Zero(), 0.0);
  for (int i = 0; i < steps; ++i) planner.Expand(map, GainRisingWithX);
  return planner;
}

// Edges clear the robot in the map (checked independently of FakeMap's segment query too).
void ExpectEdgesTraversable(const test::FakeMap& map, const ViewpointGraph& graph,
                            double radius_m) {
  for (const GraphEdge& e : graph.Edges()) {
    const Vector3d a = graph.viewpoint(e.a).position_O;
    const Vector3d b = graph.viewpoint(e.b).position_O;
    EXPECT_TRUE(map.SegmentTraversable(a, b, radius_m)) << e.a << "-" << e.b;
    for (int i = 0; i <= 50; ++i) {
      EXPECT_GE(map.DistanceToObstacles(a + (b - a) * (i / 50.0)), radius_m) << e.a << "-" << e.b;
    }
  }
}

TEST(LocalPlannerTest, SampledGraphRespectsTheConfig) {
  const test::FakeMap map = Room();
  const LocalPlanner planner = Expanded(map, 7, 60);
  const LocalPlannerConfig& config = planner.config();
  const ViewpointGraph& graph = planner.graph();
  ASSERT_GT(graph.size(), 30u);
  EXPECT_EQ(planner.stats().samples_drawn, 600u);
  EXPECT_EQ(planner.stats().samples_accepted, graph.size() - 1);
  ExpectSpanningTree(graph);
  ExpectEdgesTraversable(map, graph, config.robot_radius_m);
  const double max_climb = std::sin(config.max_edge_elevation_deg * std::numbers::pi / 180.0);
  for (const GraphEdge& e : graph.Edges()) {
    EXPECT_GE(e.cost_m, config.min_edge_length_m);
    EXPECT_LE(e.cost_m, config.max_edge_length_m);
    // Every edge, not only the steering rays: a steep link between stacked viewpoints flew the
    // robot into an unseen ceiling.
    EXPECT_LE(std::abs(graph.viewpoint(e.a).position_O.z() - graph.viewpoint(e.b).position_O.z()),
              max_climb * e.cost_m + 1e-9)
        << e.a << "-" << e.b;
    EXPECT_DOUBLE_EQ(e.cost_m,
                     (graph.viewpoint(e.a).position_O - graph.viewpoint(e.b).position_O).norm());
  }
  const Vector3d root = graph.viewpoint(graph.root()).position_O;
  for (ViewpointId v = 0; v < graph.size(); ++v) {
    const Viewpoint& p = graph.viewpoint(v);
    EXPECT_LE((p.position_O - root).norm(), config.sampling_range_m);
    EXPECT_LE(graph.neighbors(v).size(), static_cast<size_t>(config.max_neighbors));
    if (v != graph.root()) {
      const ViewpointGain g = GainRisingWithX(p.position_O, 0.0);
      EXPECT_EQ(p.gain_voxels, g.voxels);
      EXPECT_EQ(p.yaw, g.yaw);
    }
    for (ViewpointId w = v + 1; w < graph.size(); ++w) {
      EXPECT_GE((p.position_O - graph.viewpoint(w).position_O).norm(),
                config.min_viewpoint_distance_m);
    }
  }
}

TEST(LocalPlannerTest, SteeringRaysClimbNoSteeperThanTheLimit) {
  const test::FakeMap map = Room();
  // The room leaves 2.2 m of height to the robot's ball: without a limit the graph spreads over
  // it; with an (almost) flat limit every viewpoint stays at the root's height.
  const auto highest = [&map](double max_elevation_deg) {
    LocalPlannerConfig config;
    config.max_edge_elevation_deg = max_elevation_deg;
    LocalPlanner planner(config, 7);
    planner.Reset(Vector3d::Zero(), 0.0);
    for (int i = 0; i < 60; ++i) planner.Expand(map, GainRisingWithX);
    EXPECT_GT(planner.graph().size(), 20u);
    double z = 0.0;
    for (ViewpointId v = 0; v < planner.graph().size(); ++v) {
      z = std::max(z, std::abs(planner.graph().viewpoint(v).position_O.z()));
    }
    return z;
  };
  EXPECT_GT(highest(90.0), 0.5);
  EXPECT_LT(highest(1e-6), 1e-3);
}

TEST(LocalPlannerTest, SameSeedSameGraphOtherSeedOtherGraph) {
  const test::FakeMap map = Room();
  LocalPlanner first = Expanded(map, 7, 20);
  LocalPlanner second = Expanded(map, 7, 20);
  const LocalPlanner other = Expanded(map, 8, 20);
  ASSERT_EQ(first.graph().size(), second.graph().size());
  for (ViewpointId v = 0; v < first.graph().size(); ++v) {
    EXPECT_EQ(first.graph().viewpoint(v).position_O, second.graph().viewpoint(v).position_O);
  }
  const std::vector<GraphEdge> edges = first.graph().Edges();
  const std::vector<GraphEdge> same = second.graph().Edges();
  ASSERT_EQ(edges.size(), same.size());
  for (size_t i = 0; i < edges.size(); ++i) {
    EXPECT_EQ(edges[i].a, same[i].a);
    EXPECT_EQ(edges[i].b, same[i].b);
  }
  bool differs = other.graph().size() != first.graph().size();
  for (ViewpointId v = 1; !differs && v < first.graph().size(); ++v) {
    differs = other.graph().viewpoint(v).position_O != first.graph().viewpoint(v).position_O;
  }
  EXPECT_TRUE(differs);

  // Decisions, pruning and further sampling stay in step too.
  const auto fly = [&map](LocalPlanner& planner) {
    std::vector<Vector3d> targets;
    for (int i = 0; i < 5; ++i) {
      const std::optional<LocalTarget> t = planner.NextTarget();
      if (!t) break;
      targets.push_back(t->position_O);
      planner.Advance(t->id);
      planner.UpdateCollisions(map);
      planner.Expand(map, GainRisingWithX);
    }
    return targets;
  };
  const std::vector<Vector3d> flown = fly(first);
  EXPECT_EQ(flown.size(), 5u);
  EXPECT_EQ(flown, fly(second));
}

TEST(LocalPlannerTest, UpdateCollisionsDropsBlockedEdgesAndKeepsTheRestConnected) {
  test::FakeMap map = Room();
  LocalPlanner planner = Expanded(map, 3, 60);
  const size_t edges_before = planner.graph().Edges().size();
  // A wall across half of the room, through the middle of the graph.
  map.AddObstacle({-3.0, -12, -2}, {-2.6, 1.0, 2});
  size_t blocked = 0;
  for (const GraphEdge& e : planner.graph().Edges()) {
    blocked += !map.SegmentTraversable(planner.graph().viewpoint(e.a).position_O,
                                       planner.graph().viewpoint(e.b).position_O,
                                       planner.config().robot_radius_m);
  }
  ASSERT_GT(blocked, 0u);

  planner.UpdateCollisions(map);
  const ViewpointGraph& graph = planner.graph();
  EXPECT_LE(graph.Edges().size(), edges_before - blocked);
  ExpectEdgesTraversable(map, graph, planner.config().robot_radius_m);
  ExpectSpanningTree(graph);
  // Viewpoints behind the wall are still reached around its end.
  bool behind_wall = false;
  for (ViewpointId v = 0; v < graph.size(); ++v) {
    behind_wall = behind_wall || graph.viewpoint(v).position_O.x() < -3.5;
  }
  EXPECT_TRUE(behind_wall);
  EXPECT_TRUE(planner.NextTarget().has_value());
}

TEST(LocalPlannerTest, UpdateCollisionsDropsWhatTheRootLeftBehind) {
  const test::FakeMap map = Room();
  LocalPlanner planner = Expanded(map, 5, 60);
  for (int i = 0; i < 4; ++i) {
    const std::optional<LocalTarget> target = planner.NextTarget();
    ASSERT_TRUE(target);
    planner.Advance(target->id);
    EXPECT_EQ(planner.graph().root(), target->id);
    EXPECT_EQ(planner.graph().viewpoint(target->id).gain_voxels, 0.0);
  }
  const auto beyond_range = [&planner] {
    const ViewpointGraph& g = planner.graph();
    size_t n = 0;
    for (ViewpointId v = 0; v < g.size(); ++v) {
      n += (g.viewpoint(v).position_O - g.viewpoint(g.root()).position_O).norm() >
           planner.config().sampling_range_m;
    }
    return n;
  };
  ASSERT_GT(beyond_range(), 0u);  // the gain pulled the root towards +x
  planner.UpdateCollisions(map);
  EXPECT_EQ(beyond_range(), 0u);
  ExpectSpanningTree(planner.graph());
}

TEST(LocalPlannerTest, NextTargetIsTheBestRootChildAndFlagsBacktracking) {
  const test::FakeMap map = Room();
  LocalPlanner planner = Expanded(map, 11, 30);
  const std::optional<LocalTarget> target = planner.NextTarget();
  ASSERT_TRUE(target);
  const ViewpointGraph& graph = planner.graph();
  const std::vector<double> values = graph.Values();
  EXPECT_EQ(graph.parent(target->id), graph.root());
  for (ViewpointId v = 0; v < graph.size(); ++v) {
    if (graph.parent(v) == graph.root()) {
      EXPECT_LE(values[v], target->value);
    }
  }
  EXPECT_EQ(target->value, values[target->id]);
  EXPECT_FALSE(target->backtracks);
  const ViewpointId old_root = graph.root();
  planner.Advance(target->id);
  EXPECT_EQ(graph.root(), target->id);
  EXPECT_EQ(graph.parent(old_root), target->id);
  EXPECT_EQ(graph.viewpoint(old_root).gain_voxels, 0.0);  // until UpdateGains
  // Everything worth seeing is back where the robot came from: the target reverses the move.
  planner.UpdateGains([](const Vector3d& p, double yaw) {
    return ViewpointGain{p.norm() < 0.5 ? 1000.0 : 0.0, yaw};
  });
  EXPECT_EQ(graph.viewpoint(old_root).gain_voxels, 1000.0);
  const std::optional<LocalTarget> back = planner.NextTarget();
  ASSERT_TRUE(back);
  EXPECT_EQ(back->id, old_root);
  EXPECT_TRUE(back->backtracks);
  EXPECT_DEATH(planner.Advance(planner.graph().root()), "not a neighbour of the root");
}

TEST(LocalPlannerTest, UpdateGainsDoesNotDependOnTheThreadCount) {
  const test::FakeMap map = Room();
  LocalPlannerConfig one;
  one.gain_threads = 1;
  LocalPlannerConfig three = one;
  three.gain_threads = 3;
  LocalPlanner a(one, 5), b(three, 5);
  a.Reset(Vector3d::Zero(), 0.0);
  b.Reset(Vector3d::Zero(), 0.0);
  for (int i = 0; i < 20; ++i) {
    a.Expand(map, GainRisingWithX);
    b.Expand(map, GainRisingWithX);
  }
  ASSERT_GT(a.graph().size(), 10u);
  ASSERT_EQ(a.graph().size(), b.graph().size());
  std::atomic<int> calls{0};
  const GainFunction rated = [&calls](const Vector3d& p, double yaw) {
    calls.fetch_add(1);
    return ViewpointGain{p.squaredNorm() + 3.0 * std::abs(p.y()), yaw + p.x()};
  };
  a.UpdateGains(rated);
  EXPECT_EQ(calls.load(), static_cast<int>(a.graph().size()) - 1);  // every viewpoint but the root
  b.UpdateGains(rated);
  for (ViewpointId v = 0; v < a.graph().size(); ++v) {
    EXPECT_EQ(a.graph().viewpoint(v).gain_voxels, b.graph().viewpoint(v).gain_voxels) << v;
    EXPECT_EQ(a.graph().viewpoint(v).yaw, b.graph().viewpoint(v).yaw) << v;
  }
  EXPECT_NE(a.graph().viewpoint(1).gain_voxels, a.graph().viewpoint(2).gain_voxels);
}

TEST(LocalPlannerTest, ExhaustedComparesGainVolumeWithTheThreshold) {
  const test::FakeMap map = Room();
  const auto constant = [](double voxels) {
    return [voxels](const Vector3d&, double yaw) { return ViewpointGain{voxels, yaw}; };
  };
  LocalPlanner planner(LocalPlannerConfig{}, 2);
  planner.Reset(Vector3d::Zero(), 0.0);
  EXPECT_TRUE(planner.Exhausted(0.2));  // the root alone
  for (int i = 0; i < 20; ++i) planner.Expand(map, constant(100));
  ASSERT_GT(planner.graph().size(), 5u);
  EXPECT_TRUE(planner.Exhausted(0.2));   // 100 voxels of 0.2 m: 0.8 m^3 <= 2.4 m^3
  EXPECT_FALSE(planner.Exhausted(0.4));  // 100 voxels of 0.4 m: 6.4 m^3
  planner.UpdateGains(constant(300));
  EXPECT_TRUE(planner.Exhausted(0.2));  // exactly the original's 300 voxels: not above
  planner.UpdateGains(constant(301));
  EXPECT_FALSE(planner.Exhausted(0.2));

  // One region above the threshold.
  const auto one_spot = [](const Vector3d& p, double yaw) {
    return ViewpointGain{p.x() > 2.5 ? 400.0 : 100.0, yaw};
  };
  planner.UpdateGains(one_spot);
  size_t above = 0;
  for (ViewpointId v = 0; v < planner.graph().size(); ++v) {
    above += planner.graph().viewpoint(v).gain_voxels > 300.0;
  }
  ASSERT_GT(above, 0u);
  EXPECT_FALSE(planner.Exhausted(0.2));  // 400 voxels: 3.2 m^3
  EXPECT_TRUE(planner.Exhausted(0.1));   // 400 voxels of 0.1 m: 0.4 m^3

  LocalPlannerConfig coarse;
  coarse.termination_gain_m3 = 5.0;
  LocalPlanner other(coarse, 2);
  other.Reset(Vector3d::Zero(), 0.0);
  for (int i = 0; i < 20; ++i) other.Expand(map, one_spot);
  EXPECT_TRUE(other.Exhausted(0.2));  // 3.2 m^3 <= 5 m^3
}

TEST(LocalPlannerConfigTest, ValidationNamesTheField) {
  EXPECT_TRUE(ValidateConfig(LocalPlannerConfig{}).ok());
  LocalPlannerConfig config;
  config.max_edge_length_m = 0.5;
  config.samples_per_step = 0;
  config.termination_gain_m3 = -1.0;
  const ConfigErrors errors = ValidateConfig(config, "local");
  ASSERT_EQ(errors.errors().size(), 3u);
  EXPECT_EQ(errors.errors()[0].path, "local.max_edge_length_m");
  EXPECT_NE(errors.errors()[0].message.find("min_edge_length_m (1)"), std::string::npos);
  EXPECT_EQ(errors.errors()[1].path, "local.termination_gain_m3");
  EXPECT_EQ(errors.errors()[2].path, "local.samples_per_step");
  EXPECT_DEATH(LocalPlanner(config, 1), "invalid LocalPlannerConfig:(.|\n)*samples_per_step");
}

// A closed loop without a simulator: a 12 x 8 x 3 m room split by a wall with a 3 m gap. The
// gain counts the room's unobserved 0.5 m cells within 3 m of a viewpoint; reaching a target
// observes those cells and the map box around it.
class ClosedLoop {
 public:
  static constexpr double kCell = 0.5;
  static constexpr double kSensorRange = 3.0;

  ClosedLoop() {
    map.AddObstacle({-1, -1, -1}, {13, 9, 0});  // floor
    map.AddObstacle({-1, -1, 3}, {13, 9, 4});   // ceiling
    map.AddObstacle({-1, -1, -1}, {0, 9, 4});   // walls
    map.AddObstacle({12, -1, -1}, {13, 9, 4});
    map.AddObstacle({-1, -1, -1}, {13, 0, 4});
    map.AddObstacle({-1, 8, -1}, {13, 9, 4});
    map.AddObstacle({6, 0, 0}, {6.4, 5, 3});  // the dividing wall, gap at y in [5, 8]
    for (int i = 0; i < 24; ++i) {
      for (int j = 0; j < 16; ++j) {
        for (int k = 0; k < 6; ++k) {
          const Vector3d c((i + 0.5) * kCell, (j + 0.5) * kCell, (k + 0.5) * kCell);
          if (map.DistanceToObstacles(c) > 0.0) cells.push_back({c, false});
        }
      }
    }
  }

  ViewpointGain Gain(const Vector3d& p, double yaw) const {
    double unobserved = 0.0;
    for (const Cell& c : cells) unobserved += !c.observed && (c.centre - p).norm() <= kSensorRange;
    return {unobserved, yaw};
  }

  void Observe(const Vector3d& p) {
    for (Cell& c : cells) c.observed = c.observed || (c.centre - p).norm() <= kSensorRange;
    map.AddObserved(p - Vector3d::Constant(kSensorRange), p + Vector3d::Constant(kSensorRange));
    map.SetClearingSphere(p, 1.1);
  }

  double ObservedFraction() const {
    const auto n =
        std::count_if(cells.begin(), cells.end(), [](const Cell& c) { return c.observed; });
    return static_cast<double>(n) / static_cast<double>(cells.size());
  }

  struct Cell {
    Vector3d centre;
    bool observed;
  };
  test::FakeMap map;
  std::vector<Cell> cells;
};

// Each step: prune, expand for what ~2 s of flight gives at 10 Hz (20 calls), re-rate, stop if
// exhausted, else fly the chosen edge (checked against the obstacles) and observe at its end.
TEST(LocalPlannerTest, ClosedLoopExploresARoomUntilExhausted) {
  for (const uint64_t seed : {1, 2, 3, 42}) {
    SCOPED_TRACE(seed);
    ClosedLoop world;
    LocalPlannerConfig config;
    config.robot_radius_m = 0.5;
    LocalPlanner planner(config, seed);
    const GainFunction gain = [&world](const Vector3d& p, double yaw) {
      return world.Gain(p, yaw);
    };
    const Vector3d start(2, 2, 1.5);
    planner.Reset(start, 0.0);
    world.Observe(start);
    const double observed_at_start = world.ObservedFraction();

    int steps = 0;
    bool exhausted = false;
    for (; steps < 100; ++steps) {
      planner.UpdateCollisions(world.map);
      for (int i = 0; i < 20; ++i) planner.Expand(world.map, gain);
      planner.UpdateGains(gain);
      if (planner.Exhausted(ClosedLoop::kCell)) {
        exhausted = true;
        break;
      }
      const std::optional<LocalTarget> target = planner.NextTarget();
      ASSERT_TRUE(target) << "step " << steps;
      const Vector3d from = planner.graph().viewpoint(planner.graph().root()).position_O;
      ASSERT_TRUE(world.map.SegmentTraversable(from, target->position_O, config.robot_radius_m))
          << "step " << steps;
      for (int i = 0; i <= 50; ++i) {
        ASSERT_GE(world.map.DistanceToObstacles(from + (target->position_O - from) * (i / 50.0)),
                  config.robot_radius_m)
            << "step " << steps;
      }
      planner.Advance(target->id);
      world.Observe(target->position_O);
    }
    ASSERT_TRUE(exhausted) << "observed " << world.ObservedFraction() << " after " << steps;
    EXPECT_LT(observed_at_start, 0.25);
    // Seeds 1..20 end between 89 % and 99.8 %: what is left lies beyond the local horizon
    // (more than sampling_range_m away along the graph), for the global planner.
    EXPECT_GE(world.ObservedFraction(), 0.85) << steps << " steps";
    const ViewpointGraph& graph = planner.graph();
    for (ViewpointId v = 0; v < graph.size(); ++v) {
      EXPECT_LE(graph.viewpoint(v).gain_voxels * std::pow(ClosedLoop::kCell, 3),
                config.termination_gain_m3 * (1 + 1e-9));
    }
    // It went through the gap to the far side of the dividing wall.
    EXPECT_TRUE(std::any_of(world.cells.begin(), world.cells.end(), [](const ClosedLoop::Cell& c) {
      return c.observed && c.centre.x() > 10.0;
    }));
  }
}

}  // namespace
}  // namespace glocal::planning
