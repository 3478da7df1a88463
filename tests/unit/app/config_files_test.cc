// Every shipped config file loads, and mission validation names every problem.

#include <gtest/gtest.h>

#include <fstream>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "experiment.h"
#include "glocal/app/component.h"
#include "glocal/common/yaml_config.h"

namespace glocal::app {
namespace {

const std::filesystem::path kConfig = std::filesystem::path(GLOCAL_SOURCE_DIR) / "config";

std::vector<std::filesystem::path> FilesIn(const std::filesystem::path& dir, const std::string& ext) {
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
      Result<launcher::ExperimentConfig> experiment = ConfigFromYaml<launcher::ExperimentConfig>(*root);
      ASSERT_TRUE(experiment.ok()) << experiment.reason();
      for (const auto& m : experiment->missions) {
        Result<Mission> mission = LoadMission(file.parent_path() / m, {.set = experiment->set});
        EXPECT_TRUE(mission.ok()) << mission.reason();
      }
    } else {
      ADD_FAILURE() << "no test loads config files of kind '" << kind << "'";
    }
    ++loaded;
  }
  EXPECT_GT(loaded, 0);
  for (const auto& file : FilesIn(kConfig / "qos", ".xml")) {
    SCOPED_TRACE(file.string());
    EXPECT_EQ(eprosima::fastdds::dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file.string()),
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

TEST(Mission, OverridesApplyAndDefaultsFill) {
  const auto file = kConfig / "missions" / "relay_chain.yaml";
  Result<Mission> mission =
      LoadMission(file, {.set = {"clock.duration_s=2.5", "components.relay_stage.gain=0.25"}, .seed = 9});
  ASSERT_TRUE(mission.ok()) << mission.reason();
  EXPECT_EQ(mission->config.seed, 9u);
  EXPECT_EQ(mission->config.clock.duration_s, 2.5);
  EXPECT_EQ(mission->config.Steps(), 25u);
  EXPECT_EQ(mission->Section("relay_stage")["gain"].as<double>(), 0.25);
  // The sink's section is absent in the file; the effective config still lists it.
  EXPECT_TRUE(mission->Effective()["components"]["relay_sink"].IsDefined());
  Result<Mission> bad = LoadMission(file, {.set = {"clock.step_period_s=-1"}, .drift = "hurricane"});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.reason().find("clock.step_period_s"), std::string::npos) << bad.reason();
  EXPECT_NE(bad.reason().find("hurricane"), std::string::npos) << bad.reason();
}

}  // namespace
}  // namespace glocal::app
