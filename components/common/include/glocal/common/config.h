#pragma once

// Config structs are declared once: defaults in the struct, units in the field names, one
// VisitFields() that lists the fields, one Validate() that names field, value and bound.
//
//   struct ClockConfig {
//     double step_period_s = 0.1;
//     std::string mode = "lockstep";
//     template <class V> void VisitFields(V& v) {
//       v("step_period_s", step_period_s, "sim time per lockstep tick");
//       v("mode", mode, "lockstep | realtime");
//     }
//     void Validate(ConfigErrors& e) const {
//       e.Check(step_period_s > 0, "step_period_s", step_period_s, "must be > 0");
//       e.CheckOneOf("mode", mode, {"lockstep", "realtime"});
//     }
//   };
//
// Field types: bool, integers, floating point, std::string, std::vector of those, nested
// config structs and std::vector of config structs. Loading from YAML lives outside the cores
// (glocal/common/yaml_config.h); cores only see the structs.

#include <charconv>
#include <concepts>
#include <cstdint>
#include <initializer_list>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "glocal/common/result.h"

namespace glocal {

namespace config_detail {
struct ProbeVisitor {
  template <class T>
  void operator()(std::string_view, T&, std::string_view) {}
};
}  // namespace config_detail

template <class T>
concept ConfigStruct = requires(T& t, config_detail::ProbeVisitor& v) {
  t.VisitFields(v);
};

template <class T>
struct IsStdVector : std::false_type {};
template <class T, class A>
struct IsStdVector<std::vector<T, A>> : std::true_type {
  using Element = T;
};

struct ConfigError {
  std::string path;     // "clock.step_period_s", "processes[2].component"
  std::string message;  // "-1: must be > 0"
};

// Collects every error of a config (never stops at the first) with full key paths.
class ConfigErrors {
 public:
  explicit ConfigErrors(std::string prefix = {}) : prefix_(std::move(prefix)) {}

  void Add(std::string_view field, std::string message) {
    errors_.push_back({Join(prefix_, field), std::move(message)});
  }

  template <class T>
  void Check(bool ok, std::string_view field, const T& value, std::string_view requirement) {
    if (!ok) Add(field, Describe(value) + ": " + std::string(requirement));
  }

  void CheckOneOf(std::string_view field, const std::string& value,
                  std::initializer_list<std::string_view> allowed) {
    for (std::string_view a : allowed) {
      if (value == a) return;
    }
    std::string list;
    for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
    Add(field, Describe(value) + ": must be one of " + list);
  }

  // Errors of a nested struct are reported under "<prefix>.<field>".
  ConfigErrors Nested(std::string_view field) const { return ConfigErrors(Join(prefix_, field)); }
  void Merge(const ConfigErrors& other) {
    errors_.insert(errors_.end(), other.errors_.begin(), other.errors_.end());
  }

  bool ok() const { return errors_.empty(); }
  const std::vector<ConfigError>& errors() const { return errors_; }
  const std::string& prefix() const { return prefix_; }

  // One error per line: "  clock.step_period_s: -1: must be > 0".
  std::string ToString() const {
    std::string out;
    for (const auto& e : errors_) out += "  " + e.path + ": " + e.message + "\n";
    return out;
  }

  static std::string Join(std::string_view prefix, std::string_view field) {
    if (prefix.empty()) return std::string(field);
    if (field.empty()) return std::string(prefix);
    if (!field.empty() && field.front() == '[') return std::string(prefix) + std::string(field);
    return std::string(prefix) + "." + std::string(field);
  }

  template <class T>
  static std::string Describe(const T& value) {
    if constexpr (std::is_same_v<T, std::string> || std::is_convertible_v<T, std::string_view>) {
      // Appended rather than "'" + value + "'": GCC 12 -O3 flags the latter (-Wrestrict, a
      // false positive in char_traits).
      const std::string_view text(value);
      std::string quoted;
      quoted.reserve(text.size() + 2);
      quoted.push_back('\'');
      quoted.append(text);
      quoted.push_back('\'');
      return quoted;
    } else if constexpr (std::is_same_v<T, bool>) {
      return value ? "true" : "false";
    } else if constexpr (IsStdVector<T>::value) {
      return "list of " + std::to_string(value.size());
    } else if constexpr (std::is_floating_point_v<T>) {
      char buffer[64];
      const auto end = std::to_chars(buffer, buffer + sizeof(buffer), value).ptr;
      return std::string(buffer, end);
    } else {
      std::ostringstream s;
      s << +value;
      return s.str();
    }
  }

 private:
  std::string prefix_;
  std::vector<ConfigError> errors_;
};

namespace config_detail {

template <ConfigStruct T>
void ValidateInto(const T& config, ConfigErrors& errors);

struct ValidateVisitor {
  ConfigErrors* errors;
  template <class T>
  void operator()(std::string_view key, T& value, std::string_view) {
    if constexpr (ConfigStruct<T>) {
      ConfigErrors nested = errors->Nested(key);
      ValidateInto(value, nested);
      errors->Merge(nested);
    } else if constexpr (IsStdVector<T>::value) {
      if constexpr (ConfigStruct<typename IsStdVector<T>::Element>) {
        for (size_t i = 0; i < value.size(); ++i) {
          ConfigErrors nested = errors->Nested(std::string(key) + "[" + std::to_string(i) + "]");
          ValidateInto(value[i], nested);
          errors->Merge(nested);
        }
      }
    }
  }
};

template <ConfigStruct T>
void ValidateInto(const T& config, ConfigErrors& errors) {
  if constexpr (requires(const T& c, ConfigErrors& e) { c.Validate(e); }) config.Validate(errors);
  // VisitFields is declared non-const so one declaration serves readers and writers; this
  // visitor only reads.
  ValidateVisitor visitor{&errors};
  const_cast<T&>(config).VisitFields(visitor);
}

}  // namespace config_detail

// Validates a config and all nested config structs; errors carry paths under `prefix`.
template <ConfigStruct T>
ConfigErrors ValidateConfig(const T& config, std::string prefix = {}) {
  ConfigErrors errors(std::move(prefix));
  config_detail::ValidateInto(config, errors);
  return errors;
}

}  // namespace glocal
