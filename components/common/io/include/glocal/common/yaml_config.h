#pragma once

// Strict YAML loading of config structs (see glocal/common/config.h). Lives outside the cores:
// apps and tests link glocal_common_io, cores only ever see the structs.
//
//   Result<YAML::Node> root = LoadYamlFile("config/sim.yaml");
//   Status s = ApplyOverride(*root, "clock.step_period_s=0.05");
//   Result<ClockConfig> clock = ConfigFromYaml<ClockConfig>((*root)["clock"], "clock");
//
// Loading collects every error, each with its full key path, so an operator fixes a file in
// one pass instead of one error per run.

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "glocal/common/config.h"
#include "glocal/common/result.h"

namespace glocal {

// Reads a YAML file; a missing file or a parse error gives a reason naming the file (and
// line/column for parse errors). An empty file gives a null node.
Result<YAML::Node> LoadYamlFile(const std::filesystem::path& path);

// Parses `value` as YAML and stores it at the dotted key path "a.b.c" of `root`, creating maps
// as needed; sequence elements are addressed as "a.list[2].b" (index == size appends). Used by
// `--set key=value`.
Status ApplyOverride(YAML::Node& root, std::string_view assignment);

// Formats errors for the operator: "<what>: N error(s)" then one indented line per error.
std::string FormatConfigErrors(std::string_view what, const ConfigErrors& errors);

namespace yaml_detail {

// Scalar conversions; each failure reason is the message shown after the key path.
Result<bool> ParseBool(const YAML::Node& node);
Result<int64_t> ParseSigned(const YAML::Node& node, int64_t min, int64_t max);
Result<uint64_t> ParseUnsigned(const YAML::Node& node, uint64_t max);
Result<double> ParseFloating(const YAML::Node& node, double max_magnitude);
Result<std::string> ParseString(const YAML::Node& node);

// "'abc'", "a list", "a map", "an empty value (null)".
std::string DescribeNode(const YAML::Node& node);

// Reports keys of `map` that are not in `valid_keys`, duplicates and non-scalar keys.
void CheckKeys(const YAML::Node& map, const std::vector<std::string>& valid_keys,
               ConfigErrors& errors);

// Shortest text that reads back as the same value; YAML spellings for inf and nan.
YAML::Node FloatingNode(double value);
YAML::Node FloatingNode(float value);

template <class T>
inline constexpr bool kAlwaysFalse = false;

template <ConfigStruct T>
void LoadStruct(const YAML::Node& node, T& config, ConfigErrors& errors);

template <class T>
void LoadValue(const YAML::Node& node, T& value, std::string_view field, ConfigErrors& errors) {
  if constexpr (ConfigStruct<T>) {
    ConfigErrors nested = errors.Nested(field);
    LoadStruct(node, value, nested);
    errors.Merge(nested);
  } else if constexpr (IsStdVector<T>::value) {
    if (!node.IsSequence()) {
      errors.Add(field, "expected a list, got " + DescribeNode(node));
      return;
    }
    using Element = typename IsStdVector<T>::Element;
    T loaded;
    loaded.reserve(node.size());
    for (size_t i = 0; i < node.size(); ++i) {
      // Elements start from their defaults, so a struct element may omit keys.
      Element element{};
      LoadValue(node[i], element, std::string(field) + "[" + std::to_string(i) + "]", errors);
      loaded.push_back(std::move(element));
    }
    value = std::move(loaded);
  } else if constexpr (std::is_same_v<T, bool>) {
    Result<bool> parsed = ParseBool(node);
    if (parsed.ok()) {
      value = *parsed;
    } else {
      errors.Add(field, parsed.reason());
    }
  } else if constexpr (std::is_integral_v<T> && std::is_signed_v<T>) {
    Result<int64_t> parsed =
        ParseSigned(node, std::numeric_limits<T>::min(), std::numeric_limits<T>::max());
    if (parsed.ok()) {
      value = static_cast<T>(*parsed);
    } else {
      errors.Add(field, parsed.reason());
    }
  } else if constexpr (std::is_integral_v<T>) {
    Result<uint64_t> parsed = ParseUnsigned(node, std::numeric_limits<T>::max());
    if (parsed.ok()) {
      value = static_cast<T>(*parsed);
    } else {
      errors.Add(field, parsed.reason());
    }
  } else if constexpr (std::is_floating_point_v<T>) {
    const double max_magnitude = std::numeric_limits<T>::max() < std::numeric_limits<double>::max()
                                     ? static_cast<double>(std::numeric_limits<T>::max())
                                     : std::numeric_limits<double>::max();
    Result<double> parsed = ParseFloating(node, max_magnitude);
    if (parsed.ok()) {
      value = static_cast<T>(*parsed);
    } else {
      errors.Add(field, parsed.reason());
    }
  } else if constexpr (std::is_same_v<T, std::string>) {
    Result<std::string> parsed = ParseString(node);
    if (parsed.ok()) {
      value = std::move(*parsed);
    } else {
      errors.Add(field, parsed.reason());
    }
  } else {
    static_assert(kAlwaysFalse<T>, "unsupported config field type");
  }
}

struct KeyNameVisitor {
  std::vector<std::string>* names;
  template <class T>
  void operator()(std::string_view key, T&, std::string_view) {
    names->emplace_back(key);
  }
};

struct LoadVisitor {
  const YAML::Node* map;
  ConfigErrors* errors;
  template <class T>
  void operator()(std::string_view key, T& value, std::string_view) {
    const YAML::Node child = (*map)[std::string(key)];
    if (!child.IsDefined()) return;  // absent: keep the default
    LoadValue(child, value, key, *errors);
  }
};

template <ConfigStruct T>
void LoadStruct(const YAML::Node& node, T& config, ConfigErrors& errors) {
  if (!node.IsDefined() || node.IsNull()) return;  // "section:" with nothing under it
  if (!node.IsMap()) {
    errors.Add("", "expected a map, got " + DescribeNode(node));
    return;
  }
  std::vector<std::string> keys;
  KeyNameVisitor names{&keys};
  config.VisitFields(names);
  CheckKeys(node, keys, errors);
  LoadVisitor loader{&node, &errors};
  config.VisitFields(loader);
}

template <class T>
YAML::Node ValueToYaml(const T& value);

template <ConfigStruct T>
YAML::Node StructToYaml(const T& config);

struct ToYamlVisitor {
  YAML::Node* map;
  template <class T>
  void operator()(std::string_view key, T& value, std::string_view) {
    (*map)[std::string(key)] = ValueToYaml(value);
  }
};

template <ConfigStruct T>
YAML::Node StructToYaml(const T& config) {
  YAML::Node map(YAML::NodeType::Map);
  ToYamlVisitor visitor{&map};
  // VisitFields is non-const so one declaration serves readers and writers; this one reads.
  const_cast<T&>(config).VisitFields(visitor);
  return map;
}

template <class T>
YAML::Node ValueToYaml(const T& value) {
  if constexpr (ConfigStruct<T>) {
    return StructToYaml(value);
  } else if constexpr (IsStdVector<T>::value) {
    YAML::Node sequence(YAML::NodeType::Sequence);
    for (const auto& element : value) {
      sequence.push_back(ValueToYaml<typename IsStdVector<T>::Element>(element));
    }
    return sequence;
  } else if constexpr (std::is_same_v<T, bool>) {
    return YAML::Node(value ? "true" : "false");
  } else if constexpr (std::is_integral_v<T> && std::is_signed_v<T>) {
    return YAML::Node(std::to_string(static_cast<int64_t>(value)));
  } else if constexpr (std::is_integral_v<T>) {
    return YAML::Node(std::to_string(static_cast<uint64_t>(value)));
  } else if constexpr (std::is_same_v<T, float>) {
    return FloatingNode(value);  // float precision: 0.1f is written as 0.1
  } else if constexpr (std::is_floating_point_v<T>) {
    return FloatingNode(static_cast<double>(value));
  } else if constexpr (std::is_same_v<T, std::string>) {
    return YAML::Node(value);
  } else {
    static_assert(kAlwaysFalse<T>, "unsupported config field type");
  }
}

}  // namespace yaml_detail

// Strict load into `config`, which keeps its current values for absent keys. Returns every
// error: unknown keys, wrong types, values out of range for the field's type, then the
// Validate() errors of the struct and all nested structs. Paths start with `path_prefix`.
// A null or absent node means "all defaults" (still validated).
template <ConfigStruct T>
ConfigErrors LoadConfigInto(const YAML::Node& node, T& config, std::string_view path_prefix = {}) {
  ConfigErrors errors{std::string(path_prefix)};
  yaml_detail::LoadStruct(node, config, errors);
  errors.Merge(ValidateConfig(config, std::string(path_prefix)));
  return errors;
}

// Strict load starting from the struct's defaults; the reason lists every error.
template <ConfigStruct T>
Result<T> ConfigFromYaml(const YAML::Node& node, std::string_view path_prefix = {}) {
  T config{};
  ConfigErrors errors = LoadConfigInto(node, config, path_prefix);
  if (!errors.ok()) return Error{FormatConfigErrors("invalid config", errors)};
  return config;
}

// Every field as YAML (nested structs as maps, vectors as sequences), e.g. to write the
// effective config of a run.
template <ConfigStruct T>
YAML::Node ConfigToYaml(const T& config) {
  return yaml_detail::StructToYaml(config);
}

}  // namespace glocal
