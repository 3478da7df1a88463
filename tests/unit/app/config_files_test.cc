// Every shipped config file loads, and mission validation names every problem.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "experiment.h"
#include "glocal/app/component.h"
#include "glocal/common/drift.h"
#include "glocal/common/yaml_config.h"
#include "glocal/sensing/drift.h"
#include "glocal/world/world.h"

namespace glocal::app {
namespace {

const std::filesystem::path kConfig = std::filesystem::path(GLOCAL_SOURCE_DIR) / "config";

std::vector<std::filesystem::path> FilesIn(const std::filesystem::path& dir,
                                           const std::string& ext) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ext) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(ShippedConfig, EveryFileIsKnownAndLoads) {
  int loaded = 0;
  for (const auto& file : FilesIn(kConfig, ".yaml")) {
    const std::string kind = file.parent_path().filename().string();
    SCOPED_TRACE(file.string());
    if (kind == "missions") {
      Result<Mission> mission = LoadMission(file, {});
      EXPECT_TRUE(mission.ok()) << mission.reason();
    } else if (kind == "experiments") {
      Result<YAML::Node> root = LoadYamlFile(file);
      ASSERT_TRUE(root.ok()) << root.reason();
      Result<launcher::ExperimentConfig> experiment =
          ConfigFromYaml<launcher::ExperimentConfig>(*root);
      ASSERT_TRUE(experiment.ok()) << experiment.reason();
      std::vector<std::optional<std::string>> drifts(experiment->drifts.begin(),
                                                     experiment->drifts.end());
      if (drifts.empty()) drifts.push_back(std::nullopt);
      for (const auto& m : experiment->missions) {
        for (const auto& drift : drifts) {
          Result<Mission> mission =
              LoadMission(file.parent_path() / m, {.set = experiment->set, .drift = drift});
          EXPECT_TRUE(mission.ok()) << mission.reason();
        }
      }
    } else if (kind == "drift") {
      Result<YAML::Node> root = LoadYamlFile(file);
      ASSERT_TRUE(root.ok()) << root.reason();
      Result<DriftConfig> drift = ConfigFromYaml<DriftConfig>((*root)["drift"]);
      ASSERT_TRUE(drift.ok()) << drift.reason();
      EXPECT_EQ(drift->level, file.stem().string());
    } else if (kind == "worlds") {
      Result<YAML::Node> root = LoadYamlFile(file);
      ASSERT_TRUE(root.ok()) << root.reason();
      Result<world::WorldConfig> config = ConfigFromYaml<world::WorldConfig>((*root)["world"]);
      ASSERT_TRUE(config.ok()) << config.reason();
      Result<world::World> built = world::BuildWorld(*config);
      EXPECT_TRUE(built.ok()) << built.reason();
    } else {
      ADD_FAILURE() << "no test loads config files of kind '" << kind << "'";
    }
    ++loaded;
  }
  EXPECT_GT(loaded, 0);
  for (const auto& file : FilesIn(kConfig / "qos", ".xml")) {
    SCOPED_TRACE(file.string());
    EXPECT_EQ(
        eprosima::fastdds::dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(
            file.string()),
        ReturnCode_t::RETCODE_OK);
  }
}

std::filesystem::path WriteMission(const std::string& name, const std::string& text) {
  const auto file = std::filesystem::path(testing::TempDir()) / name;
  std::ofstream(file) << text;
  return file;
}

TEST(Mission, ListsEveryProblemWithItsPath) {
  const auto file = WriteMission("bad_mission.yaml", R"(
name: bad
seed: -3
colck: {mode: lockstep}
clock: {mode: sometimes, step_period_s: 0}
processes:
  - component: relay_source
    on_exit: restart
  - component: relay_source
  - component: teleporter
components:
  relay_sink: {}
  relay_source: {blocks_per_step: 1000, color: red}
)");
  Result<Mission> mission = LoadMission(file, {});
  ASSERT_FALSE(mission.ok());
  const std::string& r = mission.reason();
  for (const char* expected :
       {"seed", "colck", "clock.mode", "clock.step_period_s", "processes[0].on_exit",
        "processes[1].component", "processes[2].component", "teleporter", "components.relay_sink",
        "components.relay_source.blocks_per_step", "components.relay_source.color"}) {
    EXPECT_NE(r.find(expected), std::string::npos) << "missing " << expected << " in:\n" << r;
  }
}

TEST(Mission, FrontierServiceRadiiMustFitItsSkeletonsAndEsdf) {
  const auto file = WriteMission("frontiers_radii.yaml", R"(
name: radii
processes:
  - component: frontiers
components:
  frontiers:
    skeleton: {robot_radius_m: 1.1}
    path: {robot_radius_m: 1.4}
    esdf: {max_distance_m: 1.5}
)");
  Result<Mission> mission = LoadMission(file, {});
  ASSERT_FALSE(mission.ok());
  const std::string& r = mission.reason();
  for (const char* expected :
       {"components.frontiers.path.robot_radius_m", "components.frontiers.esdf.max_distance_m"}) {
    EXPECT_NE(r.find(expected), std::string::npos) << "missing " << expected << " in:\n" << r;
  }
  // With skeletons of the path's radius (the tunnels: 1.4 m) and the default 3 m clamp it loads.
  const auto good = WriteMission("frontiers_tunnels.yaml", R"(
name: radii
processes:
  - component: frontiers
components:
  frontiers:
    skeleton: {robot_radius_m: 1.4}
    path: {robot_radius_m: 1.4}
)");
  Result<Mission> loaded = LoadMission(good, {});
  EXPECT_TRUE(loaded.ok()) << loaded.reason();
}

TEST(Mission, OverridesApplyAndDefaultsFill) {
  const auto file = kConfig / "missions" / "relay_chain.yaml";
  Result<Mission> mission = LoadMission(
      file, {.set = {"clock.duration_s=2.5", "components.relay_stage.gain=0.25"}, .seed = 9});
  ASSERT_TRUE(mission.ok()) << mission.reason();
  EXPECT_EQ(mission->config.seed, 9u);
  EXPECT_EQ(mission->config.clock.duration_s, 2.5);
  EXPECT_EQ(mission->config.Steps(), 25u);
  EXPECT_EQ(mission->Section("relay_stage")["gain"].as<double>(), 0.25);
  // The sink's section is absent in the file; the effective config still lists it.
  EXPECT_TRUE(mission->Effective()["components"]["relay_sink"].IsDefined());
  Result<Mission> bad =
      LoadMission(file, {.set = {"clock.step_period_s=-1"}, .drift = "hurricane"});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.reason().find("clock.step_period_s"), std::string::npos) << bad.reason();
  EXPECT_NE(bad.reason().find("hurricane"), std::string::npos) << bad.reason();
}

TEST(Mission, SharesTheWorldAndDriftWithTheComponentsThatTakeThem) {
  const auto world = WriteMission("shared_world.yaml", "world:\n  generator: {type: room}\n");
  const auto file =
      WriteMission("shared.yaml", "name: shared\nworld: " + world.filename().string() + R"(
drift: strong
processes:
  - component: sensing
  - component: evaluation
  - component: planning
components:
  evaluation:
    world: {scale: 2.0}
)");
  Result<Mission> mission = LoadMission(file, {});
  ASSERT_TRUE(mission.ok()) << mission.reason();
  EXPECT_EQ(mission->config.world, std::filesystem::absolute(world).lexically_normal().string());
  EXPECT_FALSE(mission->Section("planning")["world"]) << "planning does not take the world";
  EXPECT_FALSE(mission->Section("planning")["drift"]) << "planning does not take the drift";
  const YAML::Node sensing = mission->Section("sensing");
  EXPECT_EQ(sensing["world"]["generator"]["type"].as<std::string>(), "room");
  EXPECT_EQ(sensing["drift"]["level"].as<std::string>(), "strong");
  const auto strong = LoadYamlFile(DriftFile("strong"));
  ASSERT_TRUE(strong.ok()) << strong.reason();
  EXPECT_DOUBLE_EQ(sensing["drift"]["sigma_xy_mps"].as<double>(),
                   (*strong)["drift"]["sigma_xy_mps"].as<double>());
  EXPECT_GT(sensing["drift"]["sigma_xy_mps"].as<double>(), 0.0);
  EXPECT_DOUBLE_EQ(sensing["world"]["scale"].as<double>(), 1.0);
  // A key set in a component's own section wins over the shared file; the rest is shared.
  const YAML::Node evaluation = mission->Section("evaluation");
  EXPECT_DOUBLE_EQ(evaluation["world"]["scale"].as<double>(), 2.0);
  EXPECT_EQ(evaluation["world"]["generator"]["type"].as<std::string>(), "room");
  // --drift changes what every component gets.
  Result<Mission> calm = LoadMission(file, {.drift = "none"});
  ASSERT_TRUE(calm.ok()) << calm.reason();
  EXPECT_DOUBLE_EQ(calm->Section("sensing")["drift"]["sigma_xy_mps"].as<double>(), 0.0);
}

// The drift levels' calibration (config/drift/README.md): over many seeds, the expected yaw
// error when a 1 m/s maze route first reaches 100 m (after 103.5 s) is within 20 % of the
// paper's table, and the levels double. Yaw drift does not depend on the path, so a hovering
// body measures it; position drift does, and is checked by the drift calibration experiment.
TEST(ShippedConfig, DriftLevelsMatchThePapersYawDriftInExpectation) {
  const std::map<std::string, double> paper_yaw_deg = {
      {"light", 0.95}, {"moderate", 2.10}, {"strong", 4.59}, {"severe", 8.85}};
  double previous_sigma = 0.0;
  for (const auto& level : {"light", "moderate", "strong", "severe"}) {
    SCOPED_TRACE(level);
    Result<YAML::Node> root = LoadYamlFile(DriftFile(level));
    ASSERT_TRUE(root.ok()) << root.reason();
    Result<DriftConfig> drift = ConfigFromYaml<DriftConfig>((*root)["drift"]);
    ASSERT_TRUE(drift.ok()) << drift.reason();
    if (previous_sigma > 0.0) {
      EXPECT_NEAR(drift->sigma_yaw_radps, 2.0 * previous_sigma, 1e-12);
    }
    previous_sigma = drift->sigma_yaw_radps;
    constexpr int kSeeds = 1000;
    constexpr double kDt = 0.01;
    const Pose4Dof hover(Vector3(3.0, -2.0, 0.5), 0.7);
    double sum_deg = 0.0;
    for (int seed = 1; seed <= kSeeds; ++seed) {
      sensing::OdometryDrift d(*drift, static_cast<uint64_t>(seed));
      for (int i = 0; i < 10350; ++i) d.Step(i * kDt, kDt, hover, hover);
      sum_deg += std::abs(d.T_O_W().yaw()) * 180.0 / M_PI;
    }
    EXPECT_NEAR(sum_deg / kSeeds, paper_yaw_deg.at(level), 0.2 * paper_yaw_deg.at(level));
  }
}

TEST(Mission, MissingWorldFileIsNamed) {
  const auto file = WriteMission("no_world.yaml", R"(
name: no_world
world: worlds/absent.yaml
processes:
  - component: planning
)");
  Result<Mission> mission = LoadMission(file, {});
  ASSERT_FALSE(mission.ok());
  EXPECT_NE(mission.reason().find("world: 'worlds/absent.yaml': no such file"), std::string::npos)
      << mission.reason();
}

}  // namespace
}  // namespace glocal::app
