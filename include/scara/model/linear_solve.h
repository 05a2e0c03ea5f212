// A small dense Cholesky solve, templated on the scalar (double or ceres::Jet) and unrolled by size.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace scara {

// Solves A x = b for a symmetric positive definite A (only the lower triangle is read). Returns NaNs when A
// is not positive definite.
template <typename T, int N>
Eigen::Matrix<T, N, 1> SolveSymmetricPositiveDefinite(const Eigen::Matrix<T, N, N>& A,
                                                      const Eigen::Matrix<T, N, 1>& b) {
  using std::sqrt;
  Eigen::Matrix<T, N, N> L = Eigen::Matrix<T, N, N>::Zero();
  for (int j = 0; j < N; ++j) {
    T d = A(j, j);
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    L(j, j) = sqrt(d);  // NaN when A is not positive definite
    for (int i = j + 1; i < N; ++i) {
      T s = A(i, j);
      for (int k = 0; k < j; ++k) s -= L(i, k) * L(j, k);
      L(i, j) = s / L(j, j);
    }
  }
  Eigen::Matrix<T, N, 1> y;
  for (int i = 0; i < N; ++i) {
    T s = b[i];
    for (int k = 0; k < i; ++k) s -= L(i, k) * y[k];
    y[i] = s / L(i, i);
  }
  Eigen::Matrix<T, N, 1> x;
  for (int i = N - 1; i >= 0; --i) {
    T s = y[i];
    for (int k = i + 1; k < N; ++k) s -= L(k, i) * x[k];
    x[i] = s / L(i, i);
  }
  return x;
}

}  // namespace scara
