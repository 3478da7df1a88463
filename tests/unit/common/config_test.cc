#include "glocal/common/config.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace glocal {
namespace {

struct WheelConfig {
  double radius_m = 0.1;
  std::string side = "left";
  template <class V>
  void VisitFields(V& v) {
    v("radius_m", radius_m, "wheel radius");
    v("side", side, "left | right");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(radius_m > 0, "radius_m", radius_m, "must be > 0");
    e.CheckOneOf("side", side, {"left", "right"});
  }
};

struct BaseConfig {
  WheelConfig front;
  std::vector<WheelConfig> wheels = {WheelConfig{}, WheelConfig{}};
  int count = 2;
  template <class V>
  void VisitFields(V& v) {
    v("front", front, "front wheel");
    v("wheels", wheels, "all wheels");
    v("count", count, "number of wheels");
  }
  void Validate(ConfigErrors& e) const { e.Check(count >= 0, "count", count, "must be >= 0"); }
};

// No Validate(): only its nested struct is checked.
struct RobotConfig {
  BaseConfig base;
  template <class V>
  void VisitFields(V& v) {
    v("base", base, "mobile base");
  }
};

std::vector<std::string> Paths(const ConfigErrors& errors) {
  std::vector<std::string> paths;
  for (const ConfigError& e : errors.errors()) paths.push_back(e.path);
  return paths;
}

TEST(ConfigTest, ConceptRecognizesConfigStructs) {
  static_assert(ConfigStruct<WheelConfig>);
  static_assert(ConfigStruct<RobotConfig>);
  static_assert(!ConfigStruct<int>);
  static_assert(!ConfigStruct<std::string>);
  static_assert(IsStdVector<std::vector<WheelConfig>>::value);
  static_assert(!IsStdVector<std::string>::value);
}

TEST(ConfigTest, DefaultsAreValid) {
  EXPECT_TRUE(ValidateConfig(RobotConfig{}).ok());
  EXPECT_TRUE(ValidateConfig(RobotConfig{}, "robot").ok());
}

TEST(ConfigTest, CheckReportsValueAndRequirement) {
  WheelConfig wheel;
  wheel.radius_m = -1.5;
  const ConfigErrors errors = ValidateConfig(wheel, "wheel");
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_EQ(errors.errors()[0].path, "wheel.radius_m");
  EXPECT_EQ(errors.errors()[0].message, "-1.5: must be > 0");
}

TEST(ConfigTest, NestedStructErrorsCarryFullPath) {
  RobotConfig robot;
  robot.base.front.radius_m = 0;
  const ConfigErrors errors = ValidateConfig(robot, "robot");
  EXPECT_EQ(Paths(errors), std::vector<std::string>{"robot.base.front.radius_m"});
}

TEST(ConfigTest, VectorOfStructsErrorsCarryIndex) {
  RobotConfig robot;
  robot.base.wheels[1].side = "middle";
  robot.base.wheels.push_back(WheelConfig{});
  robot.base.wheels[2].radius_m = -2;
  const ConfigErrors errors = ValidateConfig(robot);
  EXPECT_EQ(Paths(errors),
            (std::vector<std::string>{"base.wheels[1].side", "base.wheels[2].radius_m"}));
}

TEST(ConfigTest, CollectsAllErrorsStructFirstThenNested) {
  RobotConfig robot;
  robot.base.count = -1;
  robot.base.front.side = "up";
  robot.base.wheels[0].radius_m = 0;
  const ConfigErrors errors = ValidateConfig(robot, "r");
  EXPECT_FALSE(errors.ok());
  EXPECT_EQ(Paths(errors), (std::vector<std::string>{"r.base.count", "r.base.front.side",
                                                     "r.base.wheels[0].radius_m"}));
}

TEST(ConfigTest, CheckOneOfListsAllowedValues) {
  ConfigErrors errors("clock");
  errors.CheckOneOf("mode", "lockstep", {"lockstep", "realtime"});
  EXPECT_TRUE(errors.ok());
  errors.CheckOneOf("mode", "fast", {"lockstep", "realtime"});
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_EQ(errors.errors()[0].path, "clock.mode");
  EXPECT_EQ(errors.errors()[0].message, "'fast': must be one of lockstep, realtime");
}

TEST(ConfigTest, CheckOneOfIsCaseSensitive) {
  ConfigErrors errors;
  errors.CheckOneOf("mode", "Lockstep", {"lockstep"});
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_EQ(errors.errors()[0].path, "mode");
}

TEST(ConfigTest, DescribeFormatsEachKind) {
  EXPECT_EQ(ConfigErrors::Describe(std::string("x")), "'x'");
  EXPECT_EQ(ConfigErrors::Describe(true), "true");
  EXPECT_EQ(ConfigErrors::Describe(std::vector<int>{1, 2, 3}), "list of 3");
  EXPECT_EQ(ConfigErrors::Describe(int8_t{-5}), "-5");  // a number, not a character
  EXPECT_EQ(ConfigErrors::Describe(0.25), "0.25");
}

TEST(ConfigTest, JoinHandlesEmptyPrefixAndIndices) {
  EXPECT_EQ(ConfigErrors::Join("", "a"), "a");
  EXPECT_EQ(ConfigErrors::Join("a", "b"), "a.b");
  EXPECT_EQ(ConfigErrors::Join("a", "[3]"), "a[3]");
  EXPECT_EQ(ConfigErrors("a").Nested("b").Nested("c").prefix(), "a.b.c");
}

TEST(ConfigTest, ToStringHasOneIndentedLinePerError) {
  ConfigErrors errors("clock");
  errors.Add("a", "bad");
  errors.Add("b", "worse");
  EXPECT_EQ(errors.ToString(), "  clock.a: bad\n  clock.b: worse\n");
}

}  // namespace
}  // namespace glocal
