#include "glocal/common/yaml_config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace glocal {
namespace {

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

struct PayloadConfig {
  uint32_t payload_bytes = 1024;
  double rate_hz = 10.0;
  std::string mode = "burst";
  bool enabled = true;
  template <class V>
  void VisitFields(V& v) {
    v("payload_bytes", payload_bytes, "bytes per message");
    v("rate_hz", rate_hz, "messages per second");
    v("mode", mode, "burst | steady");
    v("enabled", enabled, "publish at all");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(rate_hz > 0, "rate_hz", rate_hz, "must be > 0");
    e.CheckOneOf("mode", mode, {"burst", "steady"});
  }
  bool operator==(const PayloadConfig&) const = default;
};

struct SourceConfig {
  std::string name = "relay";
  PayloadConfig payload;
  std::vector<PayloadConfig> extras;
  std::vector<double> weights = {1.0, 2.0};
  std::vector<std::string> tags;
  std::vector<bool> flags;
  template <class V>
  void VisitFields(V& v) {
    v("name", name, "source name");
    v("payload", payload, "main payload");
    v("extras", extras, "additional payloads");
    v("weights", weights, "per-payload weights");
    v("tags", tags, "free-form tags");
    v("flags", flags, "feature flags");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(!name.empty(), "name", name, "must not be empty");
  }
  bool operator==(const SourceConfig&) const = default;
};

struct NumbersConfig {
  int8_t small = 0;
  uint8_t tiny = 0;
  int32_t medium = 0;
  uint16_t port = 7400;
  int64_t wide = 0;
  uint64_t huge = 0;
  float ratio = 0.5f;
  double value = 0.0;
  template <class V>
  void VisitFields(V& v) {
    v("small", small, "int8");
    v("tiny", tiny, "uint8");
    v("medium", medium, "int32");
    v("port", port, "uint16");
    v("wide", wide, "int64");
    v("huge", huge, "uint64");
    v("ratio", ratio, "float");
    v("value", value, "double");
  }
  bool operator==(const NumbersConfig&) const = default;
};

// Its defaults are invalid, so even an absent section must fail validation.
struct NeedsSettingConfig {
  std::string target;
  template <class V>
  void VisitFields(V& v) {
    v("target", target, "must be set");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(!target.empty(), "target", target, "must be set");
  }
};

struct EmptyConfig {
  template <class V>
  void VisitFields(V&) {}
};

template <ConfigStruct T>
ConfigErrors Load(const std::string& yaml, std::string_view prefix = {}) {
  T config{};
  return LoadConfigInto(YAML::Load(yaml), config, prefix);
}

// "path: message" per error, for compact comparisons.
std::vector<std::string> Lines(const ConfigErrors& errors) {
  std::vector<std::string> lines;
  for (const ConfigError& e : errors.errors()) lines.push_back(e.path + ": " + e.message);
  return lines;
}

// The single error of `yaml` loaded as T, as "path: message".
template <ConfigStruct T>
std::string OnlyError(const std::string& yaml, std::string_view prefix = {}) {
  const ConfigErrors errors = Load<T>(yaml, prefix);
  EXPECT_EQ(errors.errors().size(), 1u) << errors.ToString();
  return errors.errors().empty() ? "" : Lines(errors).front();
}

// ---------------------------------------------------------------------------------------------
// Defaults and successful loads

TEST(ConfigFromYamlTest, NullOrAbsentNodeGivesDefaults) {
  Result<SourceConfig> from_null = ConfigFromYaml<SourceConfig>(YAML::Node());
  ASSERT_TRUE(from_null.ok()) << from_null.reason();
  EXPECT_EQ(*from_null, SourceConfig{});

  const YAML::Node root = YAML::Load("other: 1");
  Result<SourceConfig> from_absent = ConfigFromYaml<SourceConfig>(root["source"], "source");
  ASSERT_TRUE(from_absent.ok()) << from_absent.reason();
  EXPECT_EQ(*from_absent, SourceConfig{});

  Result<SourceConfig> from_empty_section = ConfigFromYaml<SourceConfig>(YAML::Load("payload:"));
  ASSERT_TRUE(from_empty_section.ok()) << from_empty_section.reason();
  EXPECT_EQ(from_empty_section->payload, PayloadConfig{});
}

TEST(ConfigFromYamlTest, AbsentSectionIsStillValidated) {
  Result<NeedsSettingConfig> result = ConfigFromYaml<NeedsSettingConfig>(YAML::Node(), "sec");
  ASSERT_FALSE(result.ok());
  EXPECT_TRUE(Contains(result.reason(), "sec.target: '': must be set"));
}

TEST(ConfigFromYamlTest, PresentKeysOverwriteAndAbsentKeysKeepDefaults) {
  Result<SourceConfig> result = ConfigFromYaml<SourceConfig>(YAML::Load(R"(
name: north
payload: {rate_hz: 2.5, enabled: false}
tags: [a, b]
)"));
  ASSERT_TRUE(result.ok()) << result.reason();
  EXPECT_EQ(result->name, "north");
  EXPECT_DOUBLE_EQ(result->payload.rate_hz, 2.5);
  EXPECT_FALSE(result->payload.enabled);
  EXPECT_EQ(result->payload.payload_bytes, 1024u);
  EXPECT_EQ(result->payload.mode, "burst");
  EXPECT_EQ(result->weights, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(result->tags, (std::vector<std::string>{"a", "b"}));
}

TEST(ConfigFromYamlTest, ListOfStructsElementsStartFromDefaults) {
  Result<SourceConfig> result = ConfigFromYaml<SourceConfig>(YAML::Load(R"(
extras:
  - {rate_hz: 1}
  - {mode: steady, payload_bytes: 8}
)"));
  ASSERT_TRUE(result.ok()) << result.reason();
  ASSERT_EQ(result->extras.size(), 2u);
  EXPECT_DOUBLE_EQ(result->extras[0].rate_hz, 1.0);
  EXPECT_EQ(result->extras[0].payload_bytes, 1024u);
  EXPECT_EQ(result->extras[1].mode, "steady");
  EXPECT_EQ(result->extras[1].payload_bytes, 8u);
  EXPECT_DOUBLE_EQ(result->extras[1].rate_hz, 10.0);
}

TEST(ConfigFromYamlTest, ListReplacesDefaultList) {
  Result<SourceConfig> replaced = ConfigFromYaml<SourceConfig>(YAML::Load("weights: [3]"));
  ASSERT_TRUE(replaced.ok()) << replaced.reason();
  EXPECT_EQ(replaced->weights, std::vector<double>{3.0});
  Result<SourceConfig> emptied = ConfigFromYaml<SourceConfig>(YAML::Load("weights: []"));
  ASSERT_TRUE(emptied.ok()) << emptied.reason();
  EXPECT_TRUE(emptied->weights.empty());
}

TEST(ConfigFromYamlTest, NumberFormsAndLimits) {
  Result<NumbersConfig> result = ConfigFromYaml<NumbersConfig>(YAML::Load(R"(
small: -128
tiny: 255
medium: 0x10
port: 0o17
wide: -9223372036854775808
huge: 18446744073709551615
ratio: 3
value: -1.5e-3
)"));
  ASSERT_TRUE(result.ok()) << result.reason();
  EXPECT_EQ(result->small, -128);
  EXPECT_EQ(result->tiny, 255);
  EXPECT_EQ(result->medium, 16);
  EXPECT_EQ(result->port, 15);
  EXPECT_EQ(result->wide, std::numeric_limits<int64_t>::min());
  EXPECT_EQ(result->huge, std::numeric_limits<uint64_t>::max());
  EXPECT_FLOAT_EQ(result->ratio, 3.0f);  // a YAML int is fine for a floating field
  EXPECT_DOUBLE_EQ(result->value, -1.5e-3);
}

TEST(ConfigFromYamlTest, SignsZeroAndSpecialFloats) {
  Result<NumbersConfig> result = ConfigFromYaml<NumbersConfig>(
      YAML::Load("{small: +12, tiny: -0, medium: -7, ratio: -.inf, value: .inf}"));
  ASSERT_TRUE(result.ok()) << result.reason();
  EXPECT_EQ(result->small, 12);
  EXPECT_EQ(result->tiny, 0);
  EXPECT_EQ(result->medium, -7);
  EXPECT_EQ(result->ratio, -std::numeric_limits<float>::infinity());
  EXPECT_EQ(result->value, std::numeric_limits<double>::infinity());
  Result<NumbersConfig> nan = ConfigFromYaml<NumbersConfig>(YAML::Load("value: .nan"));
  ASSERT_TRUE(nan.ok()) << nan.reason();
  EXPECT_TRUE(std::isnan(nan->value));
}

TEST(ConfigFromYamlTest, StringsAcceptAnyScalar) {
  Result<SourceConfig> result =
      ConfigFromYaml<SourceConfig>(YAML::Load("{name: '42', tags: [true, 3.5, 'x y', '']}"));
  ASSERT_TRUE(result.ok()) << result.reason();
  EXPECT_EQ(result->name, "42");
  EXPECT_EQ(result->tags, (std::vector<std::string>{"true", "3.5", "x y", ""}));
}

TEST(ConfigFromYamlTest, BoolsAcceptExactlyTrueAndFalse) {
  Result<SourceConfig> result = ConfigFromYaml<SourceConfig>(YAML::Load("flags: [true, false]"));
  ASSERT_TRUE(result.ok()) << result.reason();
  EXPECT_EQ(result->flags, (std::vector<bool>{true, false}));
  for (const char* text : {"yes", "no", "on", "off", "True", "1", "y", "'true'"}) {
    EXPECT_EQ(OnlyError<PayloadConfig>(std::string("enabled: ") + text),
              std::string("enabled: expected true or false, got ") +
                  (text[0] == '\'' ? "the quoted string 'true'" : "'" + std::string(text) + "'"))
        << text;
  }
}

TEST(ConfigFromYamlTest, EmptyStructAcceptsEmptyMapAndRejectsKeys) {
  EXPECT_TRUE(Load<EmptyConfig>("{}").ok());
  EXPECT_EQ(OnlyError<EmptyConfig>("x: 1", "e"), "e.x: unknown key; this section takes no keys");
}

// ---------------------------------------------------------------------------------------------
// One error per case, each with its full path

TEST(ConfigFromYamlErrorsTest, UnknownKeyListsValidKeysAndSuggests) {
  const std::string error =
      OnlyError<SourceConfig>("payload: {payload_byte: 3}", "components.relay_source");
  EXPECT_EQ(error,
            "components.relay_source.payload.payload_byte: unknown key (did you mean "
            "'payload_bytes'?); valid keys: payload_bytes, rate_hz, mode, enabled");
}

TEST(ConfigFromYamlErrorsTest, UnknownKeyWithoutCloseMatchHasNoSuggestion) {
  const std::string error = OnlyError<PayloadConfig>("completely_different: 1");
  EXPECT_EQ(error,
            "completely_different: unknown key; valid keys: payload_bytes, rate_hz, mode, "
            "enabled");
}

TEST(ConfigFromYamlErrorsTest, NotANumber) {
  EXPECT_EQ(OnlyError<PayloadConfig>("rate_hz: abc", "p"),
            "p.rate_hz: expected a number, got 'abc'");
  EXPECT_EQ(OnlyError<NumbersConfig>("medium: abc"), "medium: expected a number, got 'abc'");
  EXPECT_EQ(OnlyError<NumbersConfig>("value: [1]"), "value: expected a number, got a list");
  EXPECT_EQ(OnlyError<NumbersConfig>("value: {a: 1}"), "value: expected a number, got a map");
  EXPECT_EQ(OnlyError<NumbersConfig>("value:"),
            "value: expected a number, got an empty value (null)");
  EXPECT_EQ(OnlyError<NumbersConfig>("value: inf"), "value: expected a number, got 'inf'");
  EXPECT_EQ(OnlyError<NumbersConfig>("value: 1_000"), "value: expected a number, got '1_000'");
}

TEST(ConfigFromYamlErrorsTest, QuotedNumberIsAString) {
  EXPECT_EQ(OnlyError<NumbersConfig>("medium: '3'"),
            "medium: expected a number, got the quoted string '3'");
  EXPECT_EQ(OnlyError<NumbersConfig>("value: \"2.5\""),
            "value: expected a number, got the quoted string '2.5'");
}

TEST(ConfigFromYamlErrorsTest, NonIntegerForIntegerField) {
  EXPECT_EQ(OnlyError<NumbersConfig>("medium: 1.5"), "medium: expected an integer, got '1.5'");
  EXPECT_EQ(OnlyError<NumbersConfig>("medium: 2.0"), "medium: expected an integer, got '2.0'");
  EXPECT_EQ(OnlyError<NumbersConfig>("port: 1e3"), "port: expected an integer, got '1e3'");
  EXPECT_EQ(OnlyError<NumbersConfig>("port: .inf"), "port: expected an integer, got '.inf'");
}

TEST(ConfigFromYamlErrorsTest, IntegerOutOfRangeForFieldType) {
  EXPECT_EQ(OnlyError<NumbersConfig>("small: 128"), "small: '128' is out of range [-128, 127]");
  EXPECT_EQ(OnlyError<NumbersConfig>("small: -129"), "small: '-129' is out of range [-128, 127]");
  EXPECT_EQ(OnlyError<NumbersConfig>("tiny: 256"), "tiny: '256' is out of range [0, 255]");
  EXPECT_EQ(OnlyError<NumbersConfig>("port: 70000"), "port: '70000' is out of range [0, 65535]");
  EXPECT_EQ(OnlyError<NumbersConfig>("medium: 2147483648"),
            "medium: '2147483648' is out of range [-2147483648, 2147483647]");
  EXPECT_EQ(OnlyError<NumbersConfig>("wide: 9223372036854775808"),
            "wide: '9223372036854775808' is out of range [-9223372036854775808, "
            "9223372036854775807]");
  EXPECT_EQ(OnlyError<NumbersConfig>("huge: 18446744073709551616"),
            "huge: '18446744073709551616' is out of range [0, 18446744073709551615]");
  EXPECT_EQ(OnlyError<NumbersConfig>("huge: 99999999999999999999999999"),
            "huge: '99999999999999999999999999' is out of range [0, 18446744073709551615]");
}

TEST(ConfigFromYamlErrorsTest, NegativeForUnsignedField) {
  EXPECT_EQ(OnlyError<PayloadConfig>("payload_bytes: -1", "relay"),
            "relay.payload_bytes: expected a non-negative integer, got '-1'");
  EXPECT_EQ(OnlyError<NumbersConfig>("huge: -18446744073709551616"),
            "huge: expected a non-negative integer, got '-18446744073709551616'");
  EXPECT_EQ(OnlyError<NumbersConfig>("tiny: -0.5"),
            "tiny: expected a non-negative integer, got '-0.5'");
}

TEST(ConfigFromYamlErrorsTest, FloatingOutOfRange) {
  EXPECT_EQ(OnlyError<NumbersConfig>("ratio: 1e39"),
            "ratio: '1e39' is out of range for this field");
  EXPECT_EQ(OnlyError<NumbersConfig>("value: 1e400"),
            "value: '1e400' is out of range for this field");
  // Fits a double, so it is fine there.
  EXPECT_TRUE(Load<NumbersConfig>("value: 1e39").ok());
}

TEST(ConfigFromYamlErrorsTest, StringGivenMapOrList) {
  EXPECT_EQ(OnlyError<SourceConfig>("name: {a: 1}"), "name: expected a string, got a map");
  EXPECT_EQ(OnlyError<SourceConfig>("name: [a]"), "name: expected a string, got a list");
  EXPECT_EQ(OnlyError<SourceConfig>("tags: [a, [b]]"), "tags[1]: expected a string, got a list");
}

TEST(ConfigFromYamlErrorsTest, ExpectedAList) {
  EXPECT_EQ(OnlyError<SourceConfig>("weights: 3", "s"), "s.weights: expected a list, got '3'");
  EXPECT_EQ(OnlyError<SourceConfig>("extras: {rate_hz: 1}"), "extras: expected a list, got a map");
  EXPECT_EQ(OnlyError<SourceConfig>("tags:"), "tags: expected a list, got an empty value (null)");
}

TEST(ConfigFromYamlErrorsTest, ExpectedAMapForStruct) {
  EXPECT_EQ(OnlyError<SourceConfig>("payload: 3", "src"), "src.payload: expected a map, got '3'");
  EXPECT_EQ(OnlyError<SourceConfig>("payload: [1, 2]"), "payload: expected a map, got a list");
  EXPECT_EQ(OnlyError<SourceConfig>("extras: [3]"), "extras[0]: expected a map, got '3'");
}

TEST(ConfigFromYamlErrorsTest, TopLevelNotAMap) {
  EXPECT_EQ(OnlyError<SourceConfig>("[1, 2]", "components.relay"),
            "components.relay: expected a map, got a list");
  const ConfigErrors unprefixed = Load<SourceConfig>("just text");
  ASSERT_EQ(unprefixed.errors().size(), 1u);
  EXPECT_EQ(unprefixed.errors()[0].path, "");
  EXPECT_EQ(FormatConfigErrors("invalid config", unprefixed),
            "invalid config: 1 error\n  expected a map, got 'just text'");
}

TEST(ConfigFromYamlErrorsTest, ErrorsInsideListsCarryIndex) {
  EXPECT_EQ(OnlyError<SourceConfig>("weights: [1, x, 3]", "s"),
            "s.weights[1]: expected a number, got 'x'");
  EXPECT_EQ(OnlyError<SourceConfig>("flags: [true, maybe]"),
            "flags[1]: expected true or false, got 'maybe'");
  EXPECT_EQ(OnlyError<SourceConfig>("extras: [{}, {rate: 1}]"),
            "extras[1].rate: unknown key (did you mean 'rate_hz'?); valid keys: payload_bytes, "
            "rate_hz, mode, enabled");
  EXPECT_EQ(OnlyError<SourceConfig>("extras: [{}, {}, {payload_bytes: x}]"),
            "extras[2].payload_bytes: expected a number, got 'x'");
}

TEST(ConfigFromYamlErrorsTest, DuplicateKey) {
  EXPECT_EQ(OnlyError<PayloadConfig>("rate_hz: 1\nrate_hz: 2\n", "p"), "p.rate_hz: duplicate key");
}

TEST(ConfigFromYamlErrorsTest, ValidateErrorsOfNestedStructsAndListElements) {
  const ConfigErrors errors = Load<SourceConfig>(R"(
name: ''
payload: {rate_hz: 0}
extras: [{}, {mode: fast}]
)",
                                                 "src");
  EXPECT_EQ(Lines(errors), (std::vector<std::string>{
                               "src.name: '': must not be empty",
                               "src.payload.rate_hz: 0: must be > 0",
                               "src.extras[1].mode: 'fast': must be one of burst, steady",
                           }));
}

// ---------------------------------------------------------------------------------------------
// Many errors at once

constexpr const char* kManyErrors = R"(
name: [oops]
nmae: typo
payload:
  payload_bytes: -5
  rate_hz: fast
  enabled: yes
  colour: red
extras:
  - {rate_hz: -1}
  - 7
weights: 1
)";

TEST(ConfigFromYamlManyErrorsTest, EveryErrorIsCollected) {
  const ConfigErrors errors = Load<SourceConfig>(kManyErrors, "components.relay_source");
  EXPECT_EQ(Lines(errors),
            (std::vector<std::string>{
                "components.relay_source.nmae: unknown key (did you mean 'name'?); valid keys: "
                "name, payload, extras, weights, tags, flags",
                "components.relay_source.name: expected a string, got a list",
                "components.relay_source.payload.colour: unknown key; valid keys: payload_bytes, "
                "rate_hz, mode, enabled",
                "components.relay_source.payload.payload_bytes: expected a non-negative integer, "
                "got '-5'",
                "components.relay_source.payload.rate_hz: expected a number, got 'fast'",
                "components.relay_source.payload.enabled: expected true or false, got 'yes'",
                "components.relay_source.extras[1]: expected a map, got '7'",
                "components.relay_source.weights: expected a list, got '1'",
                // Then Validate() on what could be loaded.
                "components.relay_source.extras[0].rate_hz: -1: must be > 0",
            }));
}

TEST(ConfigFromYamlManyErrorsTest, ResultReasonListsEveryError) {
  const YAML::Node node = YAML::Load(kManyErrors);
  Result<SourceConfig> result = ConfigFromYaml<SourceConfig>(node, "components.relay_source");
  ASSERT_FALSE(result.ok());
  SourceConfig scratch;
  const ConfigErrors errors = LoadConfigInto(node, scratch, "components.relay_source");
  EXPECT_EQ(result.reason(), FormatConfigErrors("invalid config", errors));
  EXPECT_TRUE(Contains(result.reason(), "invalid config: 9 errors\n"));
  EXPECT_TRUE(Contains(result.reason(),
                       "\n  components.relay_source.payload.rate_hz: expected a number, got "
                       "'fast'\n"));
  EXPECT_TRUE(Contains(result.reason(), "\n  components.relay_source.extras[0].rate_hz: -1"));
}

TEST(FormatConfigErrorsTest, HeaderAndOneIndentedLinePerError) {
  ConfigErrors errors("clock");
  EXPECT_EQ(FormatConfigErrors("invalid config", errors), "invalid config: 0 errors");
  errors.Add("step_period_s", "-1: must be > 0");
  EXPECT_EQ(FormatConfigErrors("clock", errors),
            "clock: 1 error\n  clock.step_period_s: -1: must be > 0");
  errors.Add("mode", "'x': must be one of lockstep, realtime");
  EXPECT_EQ(FormatConfigErrors("invalid config", errors),
            "invalid config: 2 errors\n"
            "  clock.step_period_s: -1: must be > 0\n"
            "  clock.mode: 'x': must be one of lockstep, realtime");
}

TEST(LoadConfigIntoTest, KeepsCurrentValuesForAbsentKeys) {
  PayloadConfig config;
  config.rate_hz = 42;
  config.mode = "steady";
  const ConfigErrors errors = LoadConfigInto(YAML::Load("payload_bytes: 7"), config);
  EXPECT_TRUE(errors.ok()) << errors.ToString();
  EXPECT_EQ(config.payload_bytes, 7u);
  EXPECT_DOUBLE_EQ(config.rate_hz, 42);
  EXPECT_EQ(config.mode, "steady");
}

TEST(LoadConfigIntoTest, FailedFieldKeepsItsValueOthersStillLoad) {
  PayloadConfig config;
  const ConfigErrors errors = LoadConfigInto(YAML::Load("{rate_hz: x, payload_bytes: 9}"), config);
  EXPECT_EQ(errors.errors().size(), 1u);
  EXPECT_DOUBLE_EQ(config.rate_hz, 10.0);
  EXPECT_EQ(config.payload_bytes, 9u);
}

// ---------------------------------------------------------------------------------------------
// ConfigToYaml

SourceConfig NonDefaultSource() {
  SourceConfig c;
  c.name = "true";  // strings that look like other types must stay strings
  c.payload.payload_bytes = 4'000'000'000u;
  c.payload.rate_hz = 0.1;
  c.payload.mode = "steady";
  c.payload.enabled = false;
  c.extras = {PayloadConfig{}, PayloadConfig{7, 1e-300, "burst", true}};
  c.weights = {-0.0, 1.0 / 3.0, 1e20, std::numeric_limits<double>::infinity()};
  c.tags = {"", "3", "~", "a: b", "- x", "null", "#hash"};
  c.flags = {true, false, true};
  return c;
}

TEST(ConfigToYamlTest, WritesStructuredYaml) {
  const YAML::Node node = ConfigToYaml(NonDefaultSource());
  ASSERT_TRUE(node.IsMap());
  EXPECT_EQ(node.size(), 6u);
  EXPECT_EQ(node["name"].Scalar(), "true");
  ASSERT_TRUE(node["payload"].IsMap());
  EXPECT_EQ(node["payload"]["payload_bytes"].Scalar(), "4000000000");
  EXPECT_EQ(node["payload"]["rate_hz"].Scalar(), "0.1");  // shortest form, not 0.1000000000001
  EXPECT_EQ(node["payload"]["enabled"].Scalar(), "false");
  ASSERT_TRUE(node["extras"].IsSequence());
  ASSERT_EQ(node["extras"].size(), 2u);
  EXPECT_TRUE(node["extras"][1].IsMap());
  ASSERT_TRUE(node["weights"].IsSequence());
  EXPECT_EQ(node["weights"][3].Scalar(), ".inf");
  EXPECT_TRUE(ConfigToYaml(SourceConfig{})["tags"].IsSequence());  // empty, but still a list
  EXPECT_EQ(ConfigToYaml(NumbersConfig{})["ratio"].Scalar(), "0.5");
}

TEST(ConfigToYamlTest, RoundTripThroughNodeGivesEqualValues) {
  const SourceConfig original = NonDefaultSource();
  Result<SourceConfig> back = ConfigFromYaml<SourceConfig>(ConfigToYaml(original));
  ASSERT_TRUE(back.ok()) << back.reason();
  EXPECT_EQ(*back, original);
  EXPECT_TRUE(std::signbit(back->weights[0]));
}

TEST(ConfigToYamlTest, RoundTripThroughTextGivesEqualValues) {
  const SourceConfig original = NonDefaultSource();
  const std::string text = YAML::Dump(ConfigToYaml(original));
  Result<SourceConfig> back = ConfigFromYaml<SourceConfig>(YAML::Load(text));
  ASSERT_TRUE(back.ok()) << back.reason() << "\n" << text;
  EXPECT_EQ(*back, original) << text;
}

TEST(ConfigToYamlTest, RoundTripOfNumberExtremes) {
  NumbersConfig original;
  original.small = std::numeric_limits<int8_t>::min();
  original.tiny = std::numeric_limits<uint8_t>::max();
  original.medium = std::numeric_limits<int32_t>::min();
  original.port = 65535;
  original.wide = std::numeric_limits<int64_t>::min();
  original.huge = std::numeric_limits<uint64_t>::max();
  original.ratio = 0.1f;
  original.value = std::numeric_limits<double>::denorm_min();
  const std::string text = YAML::Dump(ConfigToYaml(original));
  EXPECT_TRUE(Contains(text, "small: -128"));  // a number, not a character
  EXPECT_TRUE(Contains(text, "ratio: 0.1\n"));
  Result<NumbersConfig> back = ConfigFromYaml<NumbersConfig>(YAML::Load(text));
  ASSERT_TRUE(back.ok()) << back.reason() << "\n" << text;
  EXPECT_EQ(*back, original) << text;
}

TEST(ConfigToYamlTest, NanSurvivesRoundTrip) {
  NumbersConfig original;
  original.value = std::numeric_limits<double>::quiet_NaN();
  Result<NumbersConfig> back =
      ConfigFromYaml<NumbersConfig>(YAML::Load(YAML::Dump(ConfigToYaml(original))));
  ASSERT_TRUE(back.ok()) << back.reason();
  EXPECT_TRUE(std::isnan(back->value));
}

// ---------------------------------------------------------------------------------------------
// ApplyOverride

TEST(ApplyOverrideTest, CreatesNestedMaps) {
  YAML::Node root;
  ASSERT_TRUE(ApplyOverride(root, "a.b.c=3").ok());
  ASSERT_TRUE(root["a"].IsMap());
  ASSERT_TRUE(root["a"]["b"].IsMap());
  EXPECT_EQ(root["a"]["b"]["c"].as<int>(), 3);
}

TEST(ApplyOverrideTest, ParsesValueAsYaml) {
  YAML::Node root;
  ASSERT_TRUE(ApplyOverride(root, "n=3").ok());
  ASSERT_TRUE(ApplyOverride(root, "b=true").ok());
  ASSERT_TRUE(ApplyOverride(root, "l=[1, 2]").ok());
  ASSERT_TRUE(ApplyOverride(root, "m={a: 1}").ok());
  ASSERT_TRUE(ApplyOverride(root, "s=some text").ok());
  ASSERT_TRUE(ApplyOverride(root, "e=").ok());
  ASSERT_TRUE(ApplyOverride(root, "eq=a=b").ok());
  EXPECT_EQ(root["n"].as<int>(), 3);
  EXPECT_TRUE(root["b"].as<bool>());
  ASSERT_TRUE(root["l"].IsSequence());
  EXPECT_EQ(root["l"].as<std::vector<int>>(), (std::vector<int>{1, 2}));
  ASSERT_TRUE(root["m"].IsMap());
  EXPECT_EQ(root["m"]["a"].as<int>(), 1);
  EXPECT_EQ(root["s"].as<std::string>(), "some text");
  EXPECT_TRUE(root["e"].IsNull());
  EXPECT_EQ(root["eq"].as<std::string>(), "a=b");  // only the first '=' splits
}

TEST(ApplyOverrideTest, OverwritesAndKeepsSiblings) {
  YAML::Node root = YAML::Load("clock: {step_period_s: 0.1, mode: lockstep}\nother: 1");
  ASSERT_TRUE(ApplyOverride(root, " clock.step_period_s = 0.05").ok());
  EXPECT_DOUBLE_EQ(root["clock"]["step_period_s"].as<double>(), 0.05);
  EXPECT_EQ(root["clock"]["mode"].as<std::string>(), "lockstep");
  EXPECT_EQ(root["other"].as<int>(), 1);
  // A map may replace a scalar when it is the value itself.
  ASSERT_TRUE(ApplyOverride(root, "other={x: 2}").ok());
  EXPECT_EQ(root["other"]["x"].as<int>(), 2);
}

TEST(ApplyOverrideTest, ListIndex) {
  YAML::Node root = YAML::Load("procs: [{name: a, n: 1}, {name: b, n: 2}]");
  ASSERT_TRUE(ApplyOverride(root, "procs[1].n=5").ok());
  EXPECT_EQ(root["procs"][1]["n"].as<int>(), 5);
  EXPECT_EQ(root["procs"][1]["name"].as<std::string>(), "b");
  EXPECT_EQ(root["procs"][0]["n"].as<int>(), 1);
  ASSERT_TRUE(ApplyOverride(root, "procs[0]={name: z}").ok());
  EXPECT_EQ(root["procs"][0]["name"].as<std::string>(), "z");
  EXPECT_FALSE(root["procs"][0]["n"].IsDefined());
  // The index one past the end appends.
  ASSERT_TRUE(ApplyOverride(root, "procs[2].name=c").ok());
  ASSERT_EQ(root["procs"].size(), 3u);
  EXPECT_EQ(root["procs"][2]["name"].as<std::string>(), "c");
}

TEST(ApplyOverrideTest, NestedListsAndNewLists) {
  YAML::Node root = YAML::Load("grid: [[1, 2], [3, 4]]");
  ASSERT_TRUE(ApplyOverride(root, "grid[1][0]=9").ok());
  EXPECT_EQ(root["grid"][1][0].as<int>(), 9);
  ASSERT_TRUE(ApplyOverride(root, "fresh[0].x=1").ok());
  ASSERT_TRUE(root["fresh"].IsSequence());
  EXPECT_EQ(root["fresh"][0]["x"].as<int>(), 1);
}

TEST(ApplyOverrideTest, OverriddenTreeLoadsIntoConfig) {
  YAML::Node root = YAML::Load("source: {name: n, payload: {rate_hz: 1}}");
  ASSERT_TRUE(ApplyOverride(root, "source.payload.rate_hz=20").ok());
  ASSERT_TRUE(ApplyOverride(root, "source.extras=[{mode: steady}]").ok());
  Result<SourceConfig> config = ConfigFromYaml<SourceConfig>(root["source"], "source");
  ASSERT_TRUE(config.ok()) << config.reason();
  EXPECT_DOUBLE_EQ(config->payload.rate_hz, 20);
  ASSERT_EQ(config->extras.size(), 1u);
  EXPECT_EQ(config->extras[0].mode, "steady");

  ASSERT_TRUE(ApplyOverride(root, "source.payload.rate_hz=abc").ok());
  Result<SourceConfig> bad = ConfigFromYaml<SourceConfig>(root["source"], "source");
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(Contains(bad.reason(), "source.payload.rate_hz: expected a number, got 'abc'"));
}

TEST(ApplyOverrideTest, BadAssignmentsNameTheAssignment) {
  YAML::Node root = YAML::Load("a: 3\nl: [1, 2]\nm: {x: 1}");
  const YAML::Node before = YAML::Clone(root);
  struct Case {
    const char* assignment;
    const char* reason;
  };
  const Case cases[] = {
      {"novalue", "override 'novalue': expected key=value"},
      {"=3", "override '=3': empty key (expected key=value)"},
      {"  =3", "override '  =3': empty key (expected key=value)"},
      {"a..b=1", "override 'a..b=1': empty key segment in 'a..b'"},
      {".a=1", "override '.a=1': empty key segment in '.a'"},
      {"a.=1", "override 'a.=1': empty key segment in 'a.'"},
      {"[0]=1", "override '[0]=1': empty key before '[' in '[0]'"},
      {"l[x]=1", "override 'l[x]=1': index 'x' in 'l[x]' is not a non-negative integer"},
      {"l[-1]=1", "override 'l[-1]=1': index '-1' in 'l[-1]' is not a non-negative integer"},
      {"l[]=1", "override 'l[]=1': index '' in 'l[]' is not a non-negative integer"},
      {"l[1=1", "override 'l[1=1': malformed index in 'l[1' (expected name[N])"},
      {"l[1]x=1", "override 'l[1]x=1': malformed index in 'l[1]x' (expected name[N])"},
      {"m.x=[1", "override 'm.x=[1': value '[1' is not valid YAML: end of sequence flow not found"},
      {"a.b=1", "override 'a.b=1': 'a' is '3', not a map"},
      {"m[0]=1", "override 'm[0]=1': 'm' is a map, not a list"},
      {"l.x=1", "override 'l.x=1': 'l' is a list, not a map"},
      {"l[3]=1",
       "override 'l[3]=1': index 3 is out of range: 'l' has 2 element(s) (index 2 appends)"},
      {"l[0].x=1", "override 'l[0].x=1': 'l[0]' is '1', not a map"},
  };
  for (const Case& c : cases) {
    const Status status = ApplyOverride(root, c.assignment);
    EXPECT_FALSE(status.ok()) << c.assignment;
    EXPECT_EQ(status.reason(), c.reason);
  }
  EXPECT_EQ(YAML::Dump(root), YAML::Dump(before));
}

TEST(ApplyOverrideTest, FailedOverrideCreatesNothing) {
  YAML::Node root = YAML::Load("l: [1]");
  EXPECT_FALSE(ApplyOverride(root, "new.deeper.l[4]=1").ok());
  EXPECT_FALSE(root["new"].IsDefined());
  EXPECT_EQ(root.size(), 1u);
  EXPECT_FALSE(ApplyOverride(root, "l[1].x[2]=1").ok());
  EXPECT_EQ(root["l"].size(), 1u);
}

TEST(ApplyOverrideTest, RootMustBeAMap) {
  YAML::Node root = YAML::Load("[1, 2]");
  const Status status = ApplyOverride(root, "a=1");
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(status.reason(), "override 'a=1': the root is a list, not a map");
}

// ---------------------------------------------------------------------------------------------
// LoadYamlFile

class LoadYamlFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) /
           ("glocal_yaml_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path Write(const std::string& name, const std::string& text) {
    const std::filesystem::path path = dir_ / name;
    std::ofstream(path) << text;
    return path;
  }

  std::filesystem::path dir_;
};

TEST_F(LoadYamlFileTest, ReadsAFile) {
  Result<YAML::Node> node = LoadYamlFile(Write("ok.yaml", "clock:\n  mode: realtime\n"));
  ASSERT_TRUE(node.ok()) << node.reason();
  EXPECT_EQ((*node)["clock"]["mode"].as<std::string>(), "realtime");
}

TEST_F(LoadYamlFileTest, EmptyFileIsNull) {
  Result<YAML::Node> node = LoadYamlFile(Write("empty.yaml", ""));
  ASSERT_TRUE(node.ok()) << node.reason();
  EXPECT_TRUE(node->IsNull());
  EXPECT_TRUE(ConfigFromYaml<SourceConfig>(*node).ok());
}

TEST_F(LoadYamlFileTest, MissingFileNamesIt) {
  const std::filesystem::path path = dir_ / "nope.yaml";
  Result<YAML::Node> node = LoadYamlFile(path);
  ASSERT_FALSE(node.ok());
  EXPECT_EQ(node.reason(), "config file '" + path.string() + "' does not exist");
}

TEST_F(LoadYamlFileTest, DirectoryIsRejected) {
  Result<YAML::Node> node = LoadYamlFile(dir_);
  ASSERT_FALSE(node.ok());
  EXPECT_TRUE(Contains(node.reason(), dir_.string()));
  EXPECT_TRUE(Contains(node.reason(), "is a directory"));
}

TEST_F(LoadYamlFileTest, ParseErrorNamesFileLineAndColumn) {
  const std::filesystem::path path = Write("bad.yaml", "a: 1\n  b: 2\n");
  Result<YAML::Node> node = LoadYamlFile(path);
  ASSERT_FALSE(node.ok());
  EXPECT_EQ(node.reason(), path.string() + ":2:4: YAML parse error: illegal map value");
}

TEST_F(LoadYamlFileTest, SeveralDocumentsAreRejected) {
  const std::filesystem::path path = Write("two.yaml", "a: 1\n---\nb: 2\n");
  Result<YAML::Node> node = LoadYamlFile(path);
  ASSERT_FALSE(node.ok());
  EXPECT_EQ(node.reason(),
            "config file '" + path.string() + "' holds 2 YAML documents; expected one");
}

TEST(DescribeNodeTest, NamesEachKind) {
  EXPECT_EQ(yaml_detail::DescribeNode(YAML::Load("abc")), "'abc'");
  EXPECT_EQ(yaml_detail::DescribeNode(YAML::Load("'abc'")), "the quoted string 'abc'");
  EXPECT_EQ(yaml_detail::DescribeNode(YAML::Load("[1]")), "a list");
  EXPECT_EQ(yaml_detail::DescribeNode(YAML::Load("{a: 1}")), "a map");
  EXPECT_EQ(yaml_detail::DescribeNode(YAML::Load("~")), "an empty value (null)");
  EXPECT_EQ(yaml_detail::DescribeNode(YAML::Load("{a: 1}")["b"]), "nothing");
}

}  // namespace
}  // namespace glocal
