#include "glocal/common/time.h"

#include <gtest/gtest.h>

#include <chrono>

namespace glocal {
namespace {

TEST(SimTimeTest, DefaultIsZero) {
  EXPECT_EQ(SimTime().nanoseconds(), 0);
  EXPECT_EQ(SimTime(), SimTime::Zero());
}

TEST(SimTimeTest, FromSecondsRoundsToNearestNanosecond) {
  EXPECT_EQ(SimTime::FromSeconds(1.5).nanoseconds(), 1'500'000'000);
  // 0.1 s is not exact in binary; it must still land on 100 ms, not 99.999999 ms.
  EXPECT_EQ(SimTime::FromSeconds(0.1).nanoseconds(), 100'000'000);
  EXPECT_EQ(SimTime::FromSeconds(0.3).nanoseconds(), 300'000'000);
  EXPECT_EQ(SimTime::FromSeconds(1.0000000004).nanoseconds(), 1'000'000'000);
  EXPECT_EQ(SimTime::FromSeconds(1.0000000006).nanoseconds(), 1'000'000'001);
  EXPECT_EQ(SimTime::FromSeconds(0.4e-9).nanoseconds(), 0);
}

TEST(SimTimeTest, FromSecondsRoundsNegativeValuesAwayFromZero) {
  EXPECT_EQ(SimTime::FromSeconds(-0.1).nanoseconds(), -100'000'000);
  EXPECT_EQ(SimTime::FromSeconds(-1.0000000006).nanoseconds(), -1'000'000'001);
  EXPECT_EQ(SimTime::FromSeconds(-1.0000000004).nanoseconds(), -1'000'000'000);
}

TEST(SimTimeTest, SecondsRoundTrip) {
  EXPECT_DOUBLE_EQ(SimTime::FromNanoseconds(2'250'000'000).seconds(), 2.25);
  EXPECT_DOUBLE_EQ(SimTime::FromSeconds(-3.5).seconds(), -3.5);
  EXPECT_EQ(SimTime::FromNanoseconds(42).ToDuration(), std::chrono::nanoseconds(42));
}

TEST(SimTimeTest, ToStringShowsNineDecimals) {
  EXPECT_EQ(SimTime::FromSeconds(12.3).ToString(), "12.300000000 s");
  EXPECT_EQ(SimTime::Zero().ToString(), "0.000000000 s");
  EXPECT_EQ(SimTime::FromNanoseconds(1).ToString(), "0.000000001 s");
  EXPECT_EQ(SimTime::FromNanoseconds(-1).ToString(), "-0.000000001 s");
  EXPECT_EQ(SimTime::FromSeconds(-2.5).ToString(), "-2.500000000 s");
}

TEST(SimTimeTest, Ordering) {
  const SimTime a = SimTime::FromNanoseconds(5);
  const SimTime b = SimTime::FromNanoseconds(7);
  EXPECT_LT(a, b);
  EXPECT_GT(b, a);
  EXPECT_LE(a, a);
  EXPECT_NE(a, b);
  EXPECT_EQ(a, SimTime::FromNanoseconds(5));
  EXPECT_LT(SimTime::FromNanoseconds(-1), SimTime::Zero());
  EXPECT_GT(SimTime::Max(), SimTime::FromSeconds(1e9));
}

TEST(SimTimeTest, Arithmetic) {
  const SimTime a = SimTime::FromSeconds(1.25);
  const SimTime b = SimTime::FromSeconds(0.5);
  EXPECT_EQ((a + b).nanoseconds(), 1'750'000'000);
  EXPECT_EQ((a - b).nanoseconds(), 750'000'000);
  EXPECT_EQ((b - a).nanoseconds(), -750'000'000);
  EXPECT_EQ((b * 3).nanoseconds(), 1'500'000'000);
  SimTime t = SimTime::Zero();
  for (int i = 0; i < 10; ++i) t += SimTime::FromSeconds(0.1);
  // Integer nanoseconds: ten 0.1 s steps are exactly one second, unlike summed doubles.
  EXPECT_EQ(t, SimTime::FromSeconds(1.0));
}

TEST(SimTimeTest, UsableInConstantExpressions) {
  constexpr SimTime kStep = SimTime::FromSeconds(0.05);
  static_assert(kStep.nanoseconds() == 50'000'000);
  static_assert(kStep * 2 == SimTime::FromSeconds(0.1));
  EXPECT_EQ(kStep.nanoseconds(), 50'000'000);
}

}  // namespace
}  // namespace glocal
