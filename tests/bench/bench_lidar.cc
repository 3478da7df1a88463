// Lidar ray-casting cost per scan (32 x 200 = 6400 rays, 10.5 m), side by side:
//   cast_many    world::MeshIndex::CastMany (Embree packets of 16 coherent rays)
//   single_rays  a loop of world::MeshIndex::Raycast (one rtcIntersect1 per ray)
//   capture      Lidar::Capture: rotation of the directions, CastMany, range filter, points
// in two worlds: a closed 10 x 8 x 4 m box room (12 triangles) and the generated maze
// (world::BuildWorld, generator.type maze, seed 1). Each iteration casts one scan from the next
// of 64 poses along the maze's route (box: a fixed set of poses inside the room).
//
// Run: bench_lidar --benchmark_repetitions=5 (the median is the figure to quote).

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "glocal/common/random.h"
#include "glocal/sensing/lidar.h"
#include "glocal/world/mesh_index.h"
#include "glocal/world/world.h"

namespace glocal::sensing {
namespace {

struct Scene {
  std::unique_ptr<world::MeshIndex> index;
  std::vector<Transform> sensor_poses_W;
};

world::TriangleMesh BoxRoom() {
  world::TriangleMesh mesh;
  const Eigen::AlignedBox3f box(Eigen::Vector3f(-5, -4, -2), Eigen::Vector3f(5, 4, 2));
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.push_back(box.corner(static_cast<Eigen::AlignedBox3f::CornerType>(i)));
  }
  // Corner index bits: x = 1, y = 2, z = 4.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.triangles.emplace_back(q[0], q[1], q[2]);
    mesh.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

Scene MakeScene(bool maze) {
  Scene scene;
  const Lidar lidar(LidarConfig{});
  Rng rng(1, "bench/lidar");
  world::TriangleMesh mesh;
  std::vector<Vector3> positions;
  if (maze) {
    world::WorldConfig config;
    config.generator.type = "maze";
    auto built = world::BuildWorld(config);
    if (!built.ok()) {
      std::fprintf(stderr, "bench_lidar: maze: %s\n", built.reason().c_str());
      std::exit(1);
    }
    mesh = built->mesh;
    const auto& route = built->route;
    for (size_t i = 0; i < 64 && !route.empty(); ++i) {
      positions.push_back(route[(i * route.size()) / 64]);
    }
  } else {
    mesh = BoxRoom();
    for (int i = 0; i < 64; ++i) {
      positions.emplace_back(rng.Uniform(-4, 4), rng.Uniform(-3, 3), rng.Uniform(-1, 1));
    }
  }
  auto index = world::MeshIndex::Create(mesh);
  if (!index.ok()) {
    std::fprintf(stderr, "bench_lidar: %s\n", index.reason().c_str());
    std::exit(1);
  }
  scene.index = std::make_unique<world::MeshIndex>(std::move(index).value());
  for (const Vector3& p : positions) {
    scene.sensor_poses_W.push_back(MakeTransform(p, YawRotation(rng.Uniform(-3.1, 3.1))) *
                                   lidar.T_B_S());
  }
  return scene;
}

const Scene& GetScene(bool maze) {
  static const Scene box = MakeScene(false);
  static const Scene maze_scene = MakeScene(true);
  return maze ? maze_scene : box;
}

enum Method { kCastMany = 0, kSingleRays = 1, kCapture = 2 };

void BM_Scan(benchmark::State& state) {
  const bool maze = state.range(0) != 0;
  const auto method = static_cast<Method>(state.range(1));
  const Scene& scene = GetScene(maze);
  const Lidar lidar(LidarConfig{});
  const double max_range = lidar.config().max_range_m;
  std::vector<Eigen::Vector3f> directions_W(lidar.rays());
  std::vector<float> ranges(lidar.rays());
  std::vector<Eigen::Vector3f> points;
  Rng rng(2, "bench/lidar");
  size_t pose = 0;
  size_t returns = 0;
  for (auto _ : state) {
    const Transform& T_W_S = scene.sensor_poses_W[pose++ % scene.sensor_poses_W.size()];
    if (method == kCapture) {
      lidar.Capture(*scene.index, T_W_S, rng, points);
      returns += points.size();
      benchmark::DoNotOptimize(points.data());
      continue;
    }
    const Eigen::Matrix3f R = T_W_S.linear().cast<float>();
    for (size_t i = 0; i < directions_W.size(); ++i) directions_W[i] = R * lidar.directions_S()[i];
    if (method == kCastMany) {
      scene.index->CastMany(T_W_S.translation(), directions_W, max_range, ranges);
    } else {
      for (size_t i = 0; i < directions_W.size(); ++i) {
        const auto hit =
            scene.index->Raycast(T_W_S.translation(), directions_W[i].cast<double>(), max_range);
        ranges[i] =
            hit ? static_cast<float>(hit->distance_m) : std::numeric_limits<float>::infinity();
      }
    }
    for (const float r : ranges) returns += r <= max_range;
    benchmark::DoNotOptimize(ranges.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(lidar.rays()));
  state.counters["returns_per_scan"] =
      static_cast<double>(returns) / static_cast<double>(state.iterations());
  state.counters["triangles"] = static_cast<double>(scene.index->num_triangles());
  state.SetLabel(std::string(maze ? "maze" : "box") + "/" +
                 (method == kCastMany     ? "cast_many"
                  : method == kSingleRays ? "single_rays"
                                          : "capture"));
}
BENCHMARK(BM_Scan)
    ->ArgsProduct({{0, 1}, {kCastMany, kSingleRays, kCapture}})
    ->ArgNames({"maze", "method"})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace glocal::sensing

BENCHMARK_MAIN();
