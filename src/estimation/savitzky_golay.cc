#include "scara/estimation/savitzky_golay.h"

#include <Eigen/Dense>

#include "scara/common/error.h"

namespace scara {

Eigen::Matrix<double, 3, Eigen::Dynamic> SavitzkyGolay(int half_window, double h) {
  SCARA_THROW_UNLESS(half_window >= 2 && h > 0,
                     "Savitzky-Golay: half_window must be >= 2 and the spacing > 0, got " << half_window << ", " << h);
  const int n = 2 * half_window + 1;
  Eigen::MatrixXd A(n, 4);
  for (int i = 0; i < n; ++i) {
    const double x = (i - half_window) * h;
    A.row(i) << 1.0, x, x * x, x * x * x;
  }
  const Eigen::MatrixXd P = (A.transpose() * A).ldlt().solve(A.transpose());  // 4 x n
  Eigen::Matrix<double, 3, Eigen::Dynamic> C(3, n);
  C.row(0) = P.row(0);
  C.row(1) = P.row(1);
  C.row(2) = 2.0 * P.row(2);
  return C;
}

std::vector<Eigen::Vector2d> SavitzkyGolayFilter(const std::vector<Eigen::Vector2d>& x, int half_window, double h,
                                                 int derivative) {
  SCARA_THROW_UNLESS(derivative >= 0 && derivative <= 2,
                     "Savitzky-Golay: the derivative must be 0, 1 or 2, got " << derivative);
  const Eigen::Matrix<double, 3, Eigen::Dynamic> C = SavitzkyGolay(half_window, h);
  const long n = static_cast<long>(x.size()), w = half_window;
  std::vector<Eigen::Vector2d> out(x.size(), Eigen::Vector2d::Zero());
  for (long i = w; i < n - w; ++i) {
    Eigen::Vector2d v = Eigen::Vector2d::Zero();
    for (long k = -w; k <= w; ++k) v += C(derivative, k + w) * x[i + k];
    out[i] = v;
  }
  return out;
}

std::vector<bool> WindowsOfValidSamples(const std::vector<bool>& valid, std::size_t samples, int half_window) {
  SCARA_THROW_UNLESS(valid.empty() || valid.size() == samples,
                     "Savitzky-Golay: the validity flags must be one per sample, got " << valid.size() << " for "
                                                                                        << samples);
  const long n = static_cast<long>(samples), w = half_window;
  std::vector<long> invalid_before(n + 1, 0);  // samples before i not marked valid
  for (long i = 0; i < n; ++i) invalid_before[i + 1] = invalid_before[i] + (valid.empty() || valid[i] ? 0 : 1);
  std::vector<bool> out(samples, false);
  for (long i = w; i < n - w; ++i) out[i] = invalid_before[i + w + 1] == invalid_before[i - w];
  return out;
}

}  // namespace scara
