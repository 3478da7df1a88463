// Config validation of the sliding window: every error names its full field path, the value
// and the bound; the shipped drift levels make the uncertainty policy valid; an invalid config
// stops the constructor.

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "glocal/common/yaml_config.h"
#include "glocal/sliding_window/sliding_window.h"

namespace glocal::sliding_window {
namespace {

const std::filesystem::path kDriftDir = std::filesystem::path(GLOCAL_SOURCE_DIR) / "config/drift";

ConfigErrors Validate(const SlidingWindowConfig& config) {
  return ValidateConfig(config, "sliding_window");
}

std::set<std::string> Paths(const ConfigErrors& errors) {
  std::set<std::string> paths;
  for (const ConfigError& e : errors.errors()) paths.insert(e.path);
  return paths;
}

// The one error of `errors`, which must be at `path` and mention every word of `mentions`.
void ExpectOnlyError(const ConfigErrors& errors, const std::string& path,
                     const std::vector<std::string>& mentions) {
  ASSERT_EQ(errors.errors().size(), 1u) << errors.ToString();
  EXPECT_EQ(errors.errors()[0].path, path);
  for (const std::string& m : mentions) {
    EXPECT_NE(errors.errors()[0].message.find(m), std::string::npos)
        << "'" << m << "' not in: " << errors.errors()[0].message;
  }
}

DriftConfig LoadDriftLevel(const std::string& level) {
  auto root = LoadYamlFile(kDriftDir / (level + ".yaml"));
  EXPECT_TRUE(root.ok()) << root.reason();
  if (!root.ok()) return {};
  auto drift = ConfigFromYaml<DriftConfig>((*root)["drift"], "drift");
  EXPECT_TRUE(drift.ok()) << drift.reason();
  return drift.ok() ? *drift : DriftConfig{};
}

TEST(SlidingWindowConfig, DefaultsAreValid) {
  const ConfigErrors errors = Validate(SlidingWindowConfig{});
  EXPECT_TRUE(errors.ok()) << errors.ToString();
  for (const char* policy : {"time", "count", "distance"}) {
    SlidingWindowConfig config;
    config.expiry.policy = policy;
    EXPECT_TRUE(Validate(config).ok()) << policy << ":\n" << Validate(config).ToString();
  }
}

TEST(SlidingWindowConfig, UnknownPolicyNamesTheFieldAndTheChoices) {
  SlidingWindowConfig config;
  config.expiry.policy = "fifo";
  ExpectOnlyError(Validate(config), "sliding_window.expiry.policy",
                  {"'fifo'", "time", "count", "distance", "uncertainty"});
}

TEST(SlidingWindowConfig, UncertaintyPolicyNeedsADriftModel) {
  SlidingWindowConfig config;
  config.expiry.policy = "uncertainty";
  ExpectOnlyError(Validate(config), "sliding_window.expiry.policy",
                  {"'uncertainty'", "drift", "'none'"});
  // The shipped level none is no better; every other level is.
  config.drift = LoadDriftLevel("none");
  ExpectOnlyError(Validate(config), "sliding_window.expiry.policy", {"drift"});
  for (const char* level : {"light", "moderate", "strong", "severe"}) {
    config.drift = LoadDriftLevel(level);
    EXPECT_TRUE(Validate(config).ok()) << level << ":\n" << Validate(config).ToString();
  }
}

TEST(SlidingWindowConfig, MaxScansRange) {
  for (const int32_t bad : {-1, 0, 1025, 100000}) {
    SlidingWindowConfig config;
    config.max_scans = bad;
    config.expiry.count = 1;
    ExpectOnlyError(Validate(config), "sliding_window.max_scans",
                    {std::to_string(bad), "[1, 1024]"});
  }
  for (const int32_t good : {1, 1024}) {
    SlidingWindowConfig config;
    config.max_scans = good;
    EXPECT_TRUE(Validate(config).ok()) << good << ":\n" << Validate(config).ToString();
  }
}

TEST(SlidingWindowConfig, CountPolicyMustFitUnderMaxScans) {
  SlidingWindowConfig config;
  config.expiry.policy = "count";
  config.max_scans = 50;
  config.expiry.count = 51;
  ExpectOnlyError(Validate(config), "sliding_window.expiry.count", {"51", "max_scans"});
  config.expiry.policy = "time";  // count is unused then
  EXPECT_TRUE(Validate(config).ok()) << Validate(config).ToString();
}

TEST(SlidingWindowConfig, EveryErrorNamesItsFieldPath) {
  SlidingWindowConfig config;
  config.expiry.time_s = 0.0;
  config.expiry.count = 0;
  config.expiry.distance_m = -1.0;
  config.expiry.uncertainty_m = 0.0;
  config.esdf_period_s = 0.0;
  config.submap_period_s = -6.0;
  config.layer.voxels_per_side = 12;
  config.integrator.rows = 1;
  config.esdf.max_distance_m = 1.0;
  config.drift.sigma_xy_mps = -0.1;
  config.publish.max_batches_per_step = 0;
  const ConfigErrors errors = Validate(config);
  EXPECT_EQ(Paths(errors),
            (std::set<std::string>{
                "sliding_window.expiry.time_s", "sliding_window.expiry.count",
                "sliding_window.expiry.distance_m", "sliding_window.expiry.uncertainty_m",
                "sliding_window.esdf_period_s", "sliding_window.submap_period_s",
                "sliding_window.layer.voxels_per_side", "sliding_window.integrator.rows",
                "sliding_window.esdf.max_distance_m", "sliding_window.drift.sigma_xy_mps",
                "sliding_window.publish.max_batches_per_step"}))
      << errors.ToString();
  // Each names the value it rejects and the bound.
  for (const ConfigError& e : errors.errors()) {
    EXPECT_NE(e.message.find(": must"), std::string::npos) << e.path << ": " << e.message;
  }
}

TEST(SlidingWindowConfig, YamlLoadingReportsEveryErrorWithItsPath) {
  const YAML::Node node = YAML::Load(
      "expiry: {policy: fifo, time_s: -1}\n"
      "max_scans: 0\n"
      "integrator: {rowz: 16}\n");
  const auto loaded = ConfigFromYaml<SlidingWindowConfig>(node, "sliding_window");
  ASSERT_FALSE(loaded.ok());
  for (const char* path : {"sliding_window.expiry.policy", "sliding_window.expiry.time_s",
                           "sliding_window.max_scans", "sliding_window.integrator.rowz"}) {
    EXPECT_NE(loaded.reason().find(path), std::string::npos) << path << " in:\n" << loaded.reason();
  }
}

TEST(SlidingWindowConfigDeathTest, InvalidConfigStopsTheConstructorWithItsErrors) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  SlidingWindowConfig config;
  config.expiry.policy = "uncertainty";
  EXPECT_DEATH(SlidingWindow{config}, "sliding_window.expiry.policy");
}

}  // namespace
}  // namespace glocal::sliding_window
