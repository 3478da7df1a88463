#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "glocal/common/config.h"
#include "glocal/common/result.h"

namespace glocal::app {

struct ClockConfig {
  std::string mode = "lockstep";
  double step_period_s = 0.1;
  double realtime_factor = 1.0;
  double duration_s = 10.0;
  std::string owner;  // the component whose process runs the clock; empty: the first process
  double start_timeout_s = 60.0;
  double step_timeout_s = 60.0;
  double ack_timeout_s = 30.0;

  template <class V>
  void VisitFields(V& v) {
    v("mode", mode, "lockstep (as fast as the machine allows, deterministic) | realtime");
    v("step_period_s", step_period_s, "sim time advanced per tick");
    v("realtime_factor", realtime_factor, "realtime mode: sim seconds per wall second");
    v("duration_s", duration_s, "sim time of the run");
    v("owner", owner, "component that runs the clock (default: the first process)");
    v("start_timeout_s", start_timeout_s, "wall time allowed for every member to appear");
    v("step_timeout_s", step_timeout_s, "wall time allowed for one lockstep step");
    v("ack_timeout_s", ack_timeout_s,
      "wall time a member waits for its outputs to be acknowledged");
  }
  void Validate(ConfigErrors& e) const {
    e.CheckOneOf("mode", mode, {"lockstep", "realtime"});
    e.Check(step_period_s > 0.0 && step_period_s <= 10.0, "step_period_s", step_period_s,
            "must be in (0, 10]");
    e.Check(realtime_factor > 0.0, "realtime_factor", realtime_factor, "must be > 0");
    e.Check(duration_s > 0.0, "duration_s", duration_s, "must be > 0");
    e.Check(duration_s / step_period_s < 1e9, "duration_s", duration_s,
            "must be below 1e9 ticks of step_period_s");
    e.Check(start_timeout_s > 0.0, "start_timeout_s", start_timeout_s, "must be > 0");
    e.Check(step_timeout_s > 0.0, "step_timeout_s", step_timeout_s, "must be > 0");
    e.Check(ack_timeout_s > 0.0, "ack_timeout_s", ack_timeout_s, "must be > 0");
  }
};

struct ProcessConfig {
  std::string component;
  std::string on_exit = "end_run";  // what a death of this process does
  int32_t max_restarts = 3;

  template <class V>
  void VisitFields(V& v) {
    v("component", component, "component to run (relay_source, ...)");
    v("on_exit", on_exit, "end_run | restart: what happens when the process dies early");
    v("max_restarts", max_restarts, "restarts allowed before the run ends (on_exit: restart)");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(!component.empty(), "component", component, "must name a component");
    e.CheckOneOf("on_exit", on_exit, {"end_run", "restart"});
    e.Check(max_restarts >= 0, "max_restarts", max_restarts, "must be >= 0");
  }
};

// A mission file: the graph to start and how to clock it. Each component's own config lives
// under `components.<name>` and is loaded strictly by that component's spec.
struct MissionConfig {
  std::string name = "unnamed";
  std::string description;
  uint64_t seed = 1;
  std::string drift = "none";
  std::string world;  // world file; empty: the mission has no simulated world
  ClockConfig clock;
  std::vector<ProcessConfig> processes;

  template <class V>
  void VisitFields(V& v) {
    v("name", name, "mission name (run folders and summaries)");
    v("description", description, "what the mission shows");
    v("seed", seed, "seed of every random stream in the run");
    v("drift", drift, "odometry drift level: a file config/drift/<level>.yaml (none, light, ...)");
    v("world", world, "world file (relative to the mission file); empty: no world");
    v("clock", clock, "simulation clock");
    v("processes", processes, "the processes of the graph, one per component");
  }
  void Validate(ConfigErrors& e) const;

  // The component that runs the clock.
  const std::string& ClockOwner() const;
  std::vector<std::string> Components() const;
  uint64_t Steps() const;
};

// A loaded, validated mission with every component section filled with its defaults.
//
// Shared sections: the mission's world file (`world:`) and drift level (`drift:`) are each
// loaded once and given to every component whose config has a `world` / `drift` field, merged
// under whatever that component's own section sets explicitly.
struct Mission {
  MissionConfig config;
  YAML::Node components;  // component name -> its effective config
  std::filesystem::path source;

  // The mission as one YAML document (what `config.yaml` in a run folder holds).
  YAML::Node Effective() const;
  YAML::Node Section(const std::string& component) const;
};

struct MissionOverrides {
  std::vector<std::string> set = {};  // "key.path=value", applied in order
  std::optional<uint64_t> seed = {};
  std::optional<std::string> drift = {};
};

// The file of a drift level: config/drift/<level>.yaml.
std::filesystem::path DriftFile(const std::string& level);

// Loads, overrides and strictly validates a mission and the config sections of the components
// it runs (`only`: check just that component's section, as a single component process does).
// The reason lists every error with its key path.
Result<Mission> LoadMission(const std::filesystem::path& file, const MissionOverrides& overrides,
                            const std::string& only = {});

}  // namespace glocal::app
