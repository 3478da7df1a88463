#include "glocal/frontiers/frontier_service.h"

#include <gtest/gtest.h>

#include <string>

#include "synthetic_maps.h"

namespace glocal::frontiers {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;

// A closed box room of 3.2 m with an opening in its +x wall that nothing observed beyond.
voxel::Submap Room(uint32_t id) {
  const Vector3i lo(0, 0, 0), hi(15, 15, 15);
  return voxel::Submap{
      .id = id,
      .start = SimTime::Zero(),
      .end = SimTime::Zero(),
      .T_O_M = Pose4Dof(),
      .scan_stamps = {},
      .T_O_S = {},
      .tsdf = test::MakeTsdf(lo, hi, test::InBox(lo, hi), false,
                             [](const voxel::VoxelIndex& v) { return v.x() <= 15; })};
}

TEST(FrontierService, KeepsEachSubmapOnceAndAnswersWithTheNewestSet) {
  FrontierService service{FrontiersConfig{}};
  EXPECT_EQ(service.set(), nullptr);
  // Before any set: no frontier is known, which is not "explored".
  const PathAnswer early = service.Answer({.start_O = Vector3d(1.6, 1.6, 1.6)});
  EXPECT_NE(early.status, PathStatus::kFound);
  EXPECT_NE(early.status, PathStatus::kNoFrontierLeft);

  ASSERT_TRUE(service.AddSubmap(Room(7)).ok());
  const Status again = service.AddSubmap(Room(7));
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.reason().find("submap 7"), std::string::npos) << again.reason();
  EXPECT_EQ(service.skeletons().size(), 1u);
  EXPECT_EQ(service.clearances().size(), 1u);
  EXPECT_GT(service.stats().skeleton_vertices, 0u);

  const FrontierSet& set = service.Update(nullptr);
  ASSERT_EQ(set.clusters.size(), 1u);
  EXPECT_EQ(service.set(), &set);
  const PathAnswer answer = service.Answer({.start_O = Vector3d(1.6, 1.6, 1.6)});
  ASSERT_EQ(answer.status, PathStatus::kFound) << answer.reason;
  EXPECT_EQ(answer.frontier_id, 0u);
  const PathAnswer rejected = service.Answer({.start_O = Vector3d(NAN, 0.0, 0.0)});
  EXPECT_EQ(rejected.status, PathStatus::kRejected);
  EXPECT_EQ(service.stats().answers.at("found"), 1u);
  EXPECT_EQ(service.stats().answers.at("rejected"), 1u);
  EXPECT_EQ(service.stats().updates, 1u);
  const nlohmann::json json = service.stats().ToJson();
  EXPECT_EQ(json["paths"]["found"], 1);
  EXPECT_TRUE(json.contains("skeleton_ms"));
}

TEST(FrontierServiceDeathTest, AnInvalidConfigAbortsWithItsErrors) {
  FrontiersConfig config;
  config.update_period_s = 0.0;
  EXPECT_DEATH(FrontierService{config}, "update_period_s");
}

}  // namespace
}  // namespace glocal::frontiers
