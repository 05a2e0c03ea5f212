// The solver's record of its recent Ipopt iterations (ocp/src/iteration_times.h): quantiles by rank over
// what it holds, the oldest durations falling out once it is full, nothing held giving 0, and a quantile
// outside [0, 1] rejected.
#include <gtest/gtest.h>

#include "../ocp/src/iteration_times.h"

namespace scara::internal {
namespace {

TEST(IterationTimes, QuantilesAreTheRanksOfTheDurationsHeld) {
  IterationTimes times;
  EXPECT_EQ(times.size(), 0);
  EXPECT_EQ(times.Quantile(0.95), 0.0);
  for (int i = 100; i >= 1; --i) times.Record(1e-5 * i);  // 10 us ... 1 ms, in no particular order of rank
  EXPECT_EQ(times.size(), 100);
  EXPECT_DOUBLE_EQ(times.Quantile(0.0), 1e-5);
  EXPECT_DOUBLE_EQ(times.Quantile(0.5), 50e-5);
  EXPECT_DOUBLE_EQ(times.Quantile(0.95), 95e-5);
  EXPECT_DOUBLE_EQ(times.Quantile(0.951), 96e-5);  // the ceil(q n)-th smallest
  EXPECT_DOUBLE_EQ(times.Quantile(1.0), 100e-5);
}

TEST(IterationTimes, TheOldestFallOutOnceItIsFull) {
  IterationTimes times;
  for (int i = 0; i < IterationTimes::kCapacity; ++i) times.Record(1.0);
  EXPECT_EQ(times.Quantile(0.0), 1.0);
  for (int i = 0; i < IterationTimes::kCapacity - 1; ++i) times.Record(2.0);
  EXPECT_EQ(times.size(), IterationTimes::kCapacity);
  EXPECT_EQ(times.Quantile(0.0), 1.0);  // one of the first left
  times.Record(2.0);
  EXPECT_EQ(times.Quantile(0.0), 2.0);
}

TEST(IterationTimes, RejectsAQuantileOutsideZeroToOne) {
  IterationTimes times;
  times.Record(1.0);
  EXPECT_THROW(times.Quantile(-0.1), Error);
  EXPECT_THROW(times.Quantile(1.5), Error);
}

}  // namespace
}  // namespace scara::internal
