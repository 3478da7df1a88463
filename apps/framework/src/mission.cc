#include "glocal/app/mission.h"

#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include "glocal/app/component.h"
#include "glocal/common/yaml_config.h"
#include "glocal/transport/participant.h"

namespace glocal::app {

void MissionConfig::Validate(ConfigErrors& e) const {
  e.Check(!name.empty(), "name", name, "must not be empty");
  e.Check(!processes.empty(), "processes", processes, "must list at least one process");
  std::set<std::string> seen;
  for (size_t i = 0; i < processes.size(); ++i) {
    if (!seen.insert(processes[i].component).second) {
      e.Add("processes[" + std::to_string(i) + "].component",
            ConfigErrors::Describe(processes[i].component) +
                ": runs twice (one process per component)");
    }
  }
  for (size_t i = 0; i < processes.size(); ++i) {
    if (processes[i].on_exit == "restart" && !processes.empty() &&
        processes[i].component == ClockOwner()) {
      e.Add("processes[" + std::to_string(i) + "].on_exit",
            "'restart': the clock owner cannot restart (the run is its clock)");
    }
  }
  if (!clock.owner.empty() && !seen.contains(clock.owner)) {
    e.Add("clock.owner", ConfigErrors::Describe(clock.owner) + ": no process runs this component");
  }
}

const std::string& MissionConfig::ClockOwner() const {
  return clock.owner.empty() ? processes.front().component : clock.owner;
}

std::vector<std::string> MissionConfig::Components() const {
  std::vector<std::string> out;
  for (const auto& p : processes) out.push_back(p.component);
  return out;
}

uint64_t MissionConfig::Steps() const {
  return static_cast<uint64_t>(std::llround(clock.duration_s / clock.step_period_s));
}

YAML::Node Mission::Effective() const {
  YAML::Node root = ConfigToYaml(config);
  root["components"] = YAML::Clone(components);
  return root;
}

YAML::Node Mission::Section(const std::string& component) const {
  return YAML::Clone(components[component]);
}

namespace {

std::string KnownComponents() {
  std::string out;
  for (const auto& spec : Components()) out += (out.empty() ? "" : ", ") + spec.name;
  return out;
}

std::string KnownDriftLevels() {
  std::string out;
  const auto dir = transport::ConfigDir() / "drift";
  if (std::filesystem::is_directory(dir)) {
    std::set<std::string> levels;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      if (entry.path().extension() == ".yaml") levels.insert(entry.path().stem().string());
    }
    for (const auto& l : levels) out += (out.empty() ? "" : ", ") + l;
  }
  return out.empty() ? "none found in " + dir.string() : out;
}

// `base` with `over` merged on top, maps recursively; `over` wins everywhere else.
YAML::Node MergedUnder(const YAML::Node& base, const YAML::Node& over) {
  if (!over.IsDefined() || over.IsNull()) return YAML::Clone(base);
  if (!base.IsDefined() || !base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& entry : over) {
    const std::string key = entry.first.as<std::string>();
    out[key] = MergedUnder(base[key], entry.second);
  }
  return out;
}

// The `key:` map of a shared file (a world file holds `world:`, a drift file `drift:`).
// Relative paths inside a world file are relative to that file.
Result<YAML::Node> LoadSharedSection(const std::filesystem::path& file, const std::string& key) {
  Result<YAML::Node> loaded = LoadYamlFile(file);
  if (!loaded.ok()) return Error{loaded.reason()};
  if (!loaded->IsMap() || !(*loaded)[key] || !(*loaded)[key].IsMap()) {
    return Error{file.string() + ": expected a map under '" + key + "'"};
  }
  YAML::Node section = YAML::Clone((*loaded)[key]);
  if (key == "world" && section["mesh"] && section["mesh"].IsScalar()) {
    const std::filesystem::path mesh = section["mesh"].as<std::string>();
    if (!mesh.empty() && mesh.is_relative()) {
      section["mesh"] =
          std::filesystem::absolute(file.parent_path() / mesh).lexically_normal().string();
    }
  }
  return section;
}

}  // namespace

std::filesystem::path DriftFile(const std::string& level) {
  return transport::ConfigDir() / "drift" / (level + ".yaml");
}

namespace {}  // namespace

Result<Mission> LoadMission(const std::filesystem::path& file, const MissionOverrides& overrides,
                            const std::string& only) {
  Result<YAML::Node> loaded = LoadYamlFile(file);
  if (!loaded.ok()) return Error{loaded.reason()};
  YAML::Node root = *loaded;
  if (!root.IsMap()) return Error{"mission " + file.string() + ": expected a map at the top level"};

  ConfigErrors errors;
  if (overrides.seed) root["seed"] = *overrides.seed;
  if (overrides.drift) root["drift"] = *overrides.drift;
  for (const auto& assignment : overrides.set) {
    if (Status s = ApplyOverride(root, assignment); !s.ok())
      errors.Add("--set " + assignment, s.reason());
  }

  // `components` holds each component's own section; the mission struct does not know them.
  YAML::Node sections = root["components"] ? YAML::Clone(root["components"]) : YAML::Node();
  root.remove("components");

  Mission mission;
  mission.source = file;
  errors.Merge(LoadConfigInto(root, mission.config));

  if (sections && !sections.IsNull() && !sections.IsMap()) {
    errors.Add("components", "expected a map of component name -> config");
    sections = YAML::Node();
  }
  // Shared sections, loaded once for every component that takes them.
  std::map<std::string, YAML::Node> shared;
  const std::string& drift = mission.config.drift;
  if (!std::filesystem::exists(DriftFile(drift))) {
    errors.Add("drift", "'" + drift + "': unknown drift level (known: " + KnownDriftLevels() + ")");
  } else if (Result<YAML::Node> d = LoadSharedSection(DriftFile(drift), "drift"); d.ok()) {
    shared["drift"] = *d;
  } else {
    errors.Add("drift", d.reason());
  }
  if (!mission.config.world.empty()) {
    const std::string given = mission.config.world;
    std::filesystem::path world = given;
    if (world.is_relative())
      world = std::filesystem::absolute(file.parent_path() / world).lexically_normal();
    // Absolute from here on: the run folder's config.yaml is read from elsewhere.
    mission.config.world = world.string();
    if (!std::filesystem::exists(world)) {
      errors.Add("world", "'" + given + "': no such file (" + world.string() + ")");
    } else if (Result<YAML::Node> w = LoadSharedSection(world, "world"); w.ok()) {
      shared["world"] = *w;
    } else {
      errors.Add("world", w.reason());
    }
  }

  std::set<std::string> running;
  for (size_t i = 0; i < mission.config.processes.size(); ++i) {
    const std::string& name = mission.config.processes[i].component;
    if (name.empty()) continue;
    running.insert(name);
    const ComponentSpec* spec = FindComponent(name);
    if (spec == nullptr) {
      errors.Add("processes[" + std::to_string(i) + "].component",
                 "'" + name + "': unknown component (known: " + KnownComponents() + ")");
      continue;
    }
    if (!only.empty() && name != only) continue;
    YAML::Node effective;
    YAML::Node section = sections && sections.IsMap() ? YAML::Clone(sections[name]) : YAML::Node();
    for (const auto& [key, value] : shared) {
      if (!spec->defaults[key]) continue;
      if (!section || section.IsNull()) section = YAML::Node(YAML::NodeType::Map);
      if (section.IsMap()) section[key] = MergedUnder(value, section[key]);
    }
    errors.Merge(spec->load(section, "components." + name, effective));
    mission.components[name] = effective;
  }
  if (sections && sections.IsMap()) {
    for (const auto& entry : sections) {
      const std::string name = entry.first.as<std::string>();
      if (!running.contains(name)) {
        errors.Add("components." + name, "no process runs component '" + name + "'");
      }
    }
  }
  if (!errors.ok()) return Error{FormatConfigErrors("invalid mission " + file.string(), errors)};
  return mission;
}

}  // namespace glocal::app
