#pragma once

#include <functional>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "glocal/app/mission.h"
#include "glocal/common/yaml_config.h"
#include "glocal/transport/node.h"

namespace glocal::app {

// How a component is configured and built; one per component, listed in Components().
struct ComponentSpec {
  std::string name;
  // Strictly loads the section; on success `effective` is the section with defaults filled.
  std::function<ConfigErrors(const YAML::Node& section, const std::string& path,
                             YAML::Node& effective)>
      load;
  std::function<Result<std::unique_ptr<transport::Node>>(const YAML::Node& section,
                                                         transport::NodeContext& context)>
      make;
  YAML::Node defaults;  // the config's defaults (which shared sections it takes, for one)
};

template <ConfigStruct Config>
ComponentSpec DefineComponent(std::string name, Result<std::unique_ptr<transport::Node>> (*make)(
                                                    const Config&, transport::NodeContext&)) {
  ComponentSpec spec;
  spec.name = std::move(name);
  spec.defaults = ConfigToYaml(Config{});
  spec.load = [](const YAML::Node& section, const std::string& path, YAML::Node& effective) {
    Config config;
    ConfigErrors errors = LoadConfigInto(section, config, path);
    // Checks that need files or computation (a mesh to load, a start pose to test), so that a
    // bad world stops the launcher before any process starts.
    if constexpr (requires(const Config& c) {
                    { c.Preflight() } -> std::same_as<Status>;
                  }) {
      if (errors.ok()) {
        if (Status s = config.Preflight(); !s.ok()) errors.Add(path, s.reason());
      }
    }
    if (errors.ok()) effective = ConfigToYaml(config);
    return errors;
  };
  spec.make = [make](const YAML::Node& section,
                     transport::NodeContext& context) -> Result<std::unique_ptr<transport::Node>> {
    Result<Config> config = ConfigFromYaml<Config>(section);
    if (!config.ok()) return Error{config.reason()};
    return make(*config, context);
  };
  return spec;
}

// Every component this build knows, in a fixed order.
const std::vector<ComponentSpec>& Components();
const ComponentSpec* FindComponent(const std::string& name);

// Where a component's process keeps its files and how it reports.
struct RunOptions {
  std::filesystem::path run_dir;  // empty: write nothing
  // The component has the process to itself: its CPU time and peak memory are the process's
  // (DDS threads included). Otherwise only its own thread's CPU time is known.
  bool own_process = false;
};

// Runs one component of the mission in the calling thread until the clock stops, `stop` is
// requested or something fails: builds its participant and node, joins the lockstep barrier
// (running the clock too if it owns it), steps, and writes components/<name>.json into the run
// folder. Entities are destroyed in order, leaving nothing in /dev/shm.
Status RunComponent(const Mission& mission, const std::string& component, const RunOptions& options,
                    std::stop_token stop);

// Exit codes shared by every glocal process.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitBadConfig = 2;
inline constexpr int kExitInterrupted = 130;

// Writes an error for the operator to stderr, ending in exactly one newline.
void PrintError(std::string_view reason);

// main() of every glocal_<component> process: parse the command line, load and validate the
// config, build the node, run until stopped, return the exit code.
int ComponentMain(const std::string& component, int argc, char** argv);

}  // namespace glocal::app
