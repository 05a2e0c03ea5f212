// Savitzky-Golay smoothing and differentiation (cubic, zero phase): for records processed after the run,
// where a delay-free derivative of the encoder angles is wanted (the inertia fit, the Fig. 7 accelerations).
#pragma once

#include <vector>

#include <Eigen/Core>

namespace scara {

// Coefficients of the cubic least-squares fit over 2 half_window + 1 samples spaced h (s): row 0 gives the
// value, row 1 the first and row 2 the second derivative at the window's centre. Throws scara::Error for
// half_window < 2 or h <= 0.
Eigen::Matrix<double, 3, Eigen::Dynamic> SavitzkyGolay(int half_window, double h);

// `derivative` (0, 1, 2) of the samples x (spacing h) at every sample whose window lies inside the record:
// out[i] for i in [half_window, n - half_window); the others are left 0.
std::vector<Eigen::Vector2d> SavitzkyGolayFilter(const std::vector<Eigen::Vector2d>& x, int half_window, double h,
                                                 int derivative);

// Per sample, whether its window of 2 half_window + 1 samples lies inside the record and holds only samples
// marked valid (`valid` empty: every sample is).
std::vector<bool> WindowsOfValidSamples(const std::vector<bool>& valid, std::size_t samples, int half_window);

}  // namespace scara
