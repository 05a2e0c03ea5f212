// The fixed window the real-time statistics keep (include/scara/common/ring_window.h): it holds the last N
// values, and Add returns the value it replaced (zero while filling), which is what a running sum over the
// window subtracts.
#include <algorithm>
#include <numeric>

#include <gtest/gtest.h>

#include "scara/common/ring_window.h"

namespace scara {
namespace {

TEST(RingWindow, HoldsTheLastNAndReturnsWhatEachAddReplaced) {
  RingWindow<int, 3> w;
  EXPECT_TRUE(w.empty());
  EXPECT_EQ(w.Add(1), 0);
  EXPECT_EQ(w.Add(2), 0);
  EXPECT_EQ(w.Add(3), 0);
  EXPECT_EQ(w.size(), 3);
  EXPECT_EQ(w.Add(4), 1);  // the oldest
  EXPECT_EQ(w.Add(5), 2);
  EXPECT_EQ(w.size(), 3);
  EXPECT_EQ(std::accumulate(w.begin(), w.end(), 0), 3 + 4 + 5);
  EXPECT_EQ(*std::min_element(w.begin(), w.end()), 3);
}

TEST(RingWindow, ARunningSumThroughAddMatchesTheSumOfWhatItHolds) {
  RingWindow<double, 4> w;
  double sum = 0;
  for (int i = 1; i <= 11; ++i) {
    const double v = 0.5 * i * i;
    sum += v - w.Add(v);
    EXPECT_DOUBLE_EQ(sum, std::accumulate(w.begin(), w.end(), 0.0)) << "after " << i;
    EXPECT_EQ(w.size(), std::min(i, 4));
  }
}

}  // namespace
}  // namespace scara
