// The Savitzky-Golay filter: exact on cubics (value, first and second derivative), close on a smooth signal,
// and its argument errors.
#include <cmath>

#include <gtest/gtest.h>

#include "scara/common/error.h"
#include "scara/estimation/savitzky_golay.h"

namespace scara {
namespace {

TEST(SavitzkyGolay, ExactOnACubic) {
  const double h = 0.002;
  std::vector<Eigen::Vector2d> x;
  auto f = [](double t) { return Eigen::Vector2d(1 - 2 * t + 3 * t * t - 4 * t * t * t, 0.5 * t * t * t); };
  for (int i = 0; i < 200; ++i) x.push_back(f(i * h));
  const auto v = SavitzkyGolayFilter(x, 10, h, 0), d = SavitzkyGolayFilter(x, 10, h, 1),
             dd = SavitzkyGolayFilter(x, 10, h, 2);
  for (int i = 10; i < 190; ++i) {
    const double t = i * h;
    EXPECT_NEAR((v[i] - f(t)).norm(), 0.0, 1e-12) << i;
    EXPECT_NEAR((d[i] - Eigen::Vector2d(-2 + 6 * t - 12 * t * t, 1.5 * t * t)).norm(), 0.0, 1e-9) << i;
    EXPECT_NEAR((dd[i] - Eigen::Vector2d(6 - 24 * t, 3 * t)).norm(), 0.0, 1e-6) << i;
  }
  // Outside the window's reach the output is left 0.
  EXPECT_EQ(dd[9].norm(), 0.0);
  EXPECT_EQ(dd[190].norm(), 0.0);
}

TEST(SavitzkyGolay, SecondDerivativeOfASineAtOneHertz) {
  const double h = 0.002, w = 2 * M_PI;
  std::vector<Eigen::Vector2d> x;
  for (int i = 0; i < 1000; ++i) x.push_back(Eigen::Vector2d(std::sin(w * i * h), 0.0));
  const auto dd = SavitzkyGolayFilter(x, 10, h, 2);
  // Within 0.2 % of the peak: the 42 ms window barely attenuates the 1-1.3 Hz band of Fig. 7.
  for (int i = 10; i < 990; ++i) EXPECT_NEAR(dd[i][0], -w * w * std::sin(w * i * h), 2e-3 * w * w) << i;
}

TEST(SavitzkyGolay, WindowsOfValidSamples) {
  std::vector<bool> valid(20, true);
  valid[10] = false;
  const std::vector<bool> clear = WindowsOfValidSamples(valid, 20, 2);
  for (int i = 0; i < 20; ++i) {
    const bool inside = i >= 2 && i < 18, touches = i >= 8 && i <= 12;
    EXPECT_EQ(clear[i], inside && !touches) << i;
  }
  EXPECT_EQ(WindowsOfValidSamples({}, 5, 2), std::vector<bool>({false, false, true, false, false}));
  EXPECT_THROW(WindowsOfValidSamples(valid, 19, 2), Error);
}

TEST(SavitzkyGolay, RejectsBadArguments) {
  EXPECT_THROW(SavitzkyGolay(1, 0.002), Error);
  EXPECT_THROW(SavitzkyGolay(5, 0.0), Error);
  EXPECT_THROW(SavitzkyGolayFilter({}, 5, 0.002, 3), Error);
}

}  // namespace
}  // namespace scara
