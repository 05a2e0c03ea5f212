// A forward-mode scalar with the value, the gradient and the Hessian in N variables: what the NMPC's exact
// Lagrangian Hessian is computed with (OptimalControlProblem::StageLagrangianHessian). Nesting ceres::Jet in
// itself does not work with Eigen (Eigen builds scalars from plain numbers, Jet<Jet> cannot be), and would
// carry the Hessian twice; this type keeps its lower triangle once, N (N + 1) / 2 numbers.
//
// Arithmetic follows the chain rule to second order: for a product,
//   (ab)' = a' b + a b',   (ab)'' = a'' b + a b'' + a' b'^T + b' a'^T,
// and for a smooth function f of one argument, f(x)' = f1 x',  f(x)'' = f1 x'' + f2 x' x'^T (f1, f2 the
// first and second derivatives of f at x). tests/second_order_jet_test.cc checks them against closed forms.
#pragma once

#include <cmath>
#include <limits>
#include <ostream>

#include <Eigen/Core>

namespace scara {

template <int N>
struct SecondOrderJet {
  static constexpr int kPacked = N * (N + 1) / 2;
  using Gradient = Eigen::Matrix<double, N, 1>;
  using Packed = Eigen::Matrix<double, kPacked, 1>;  // H(i, j), j <= i, at i (i + 1) / 2 + j

  double a = 0;
  Gradient g = Gradient::Zero();
  Packed h = Packed::Zero();

  SecondOrderJet() = default;
  // A constant (Eigen builds scalars from plain numbers, e.g. Scalar(0)).
  explicit SecondOrderJet(double value) : a(value) {}
  // The k-th independent variable at `value`.
  SecondOrderJet(double value, int k) : a(value) { g[k] = 1.0; }

  static constexpr int Index(int i, int j) { return i >= j ? i * (i + 1) / 2 + j : j * (j + 1) / 2 + i; }
  double hessian(int i, int j) const { return h[Index(i, j)]; }
  Eigen::Matrix<double, N, N> Hessian() const {
    Eigen::Matrix<double, N, N> H;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j <= i; ++j) H(i, j) = H(j, i) = h[Index(i, j)];
    return H;
  }

  SecondOrderJet& operator+=(const SecondOrderJet& o) { return *this = *this + o; }
  SecondOrderJet& operator-=(const SecondOrderJet& o) { return *this = *this - o; }
  SecondOrderJet& operator*=(const SecondOrderJet& o) { return *this = *this * o; }
  SecondOrderJet& operator/=(const SecondOrderJet& o) { return *this = *this / o; }
  SecondOrderJet& operator+=(double s) {
    a += s;
    return *this;
  }
  SecondOrderJet& operator-=(double s) {
    a -= s;
    return *this;
  }
  SecondOrderJet& operator*=(double s) { return *this = *this * s; }
  SecondOrderJet& operator/=(double s) { return *this = *this * (1.0 / s); }
};

namespace internal {

// f(x) with f1 = f'(x.a), f2 = f''(x.a).
template <int N>
SecondOrderJet<N> Chain(const SecondOrderJet<N>& x, double f, double f1, double f2) {
  SecondOrderJet<N> r;
  r.a = f;
  r.g = f1 * x.g;
  for (int i = 0, p = 0; i < N; ++i) {
    const double gi = f2 * x.g[i];
    for (int j = 0; j <= i; ++j, ++p) r.h[p] = f1 * x.h[p] + gi * x.g[j];
  }
  return r;
}

}  // namespace internal

template <int N>
SecondOrderJet<N> operator+(const SecondOrderJet<N>& x) {
  return x;
}
template <int N>
SecondOrderJet<N> operator-(const SecondOrderJet<N>& x) {
  SecondOrderJet<N> r;
  r.a = -x.a;
  r.g = -x.g;
  r.h = -x.h;
  return r;
}
template <int N>
SecondOrderJet<N> operator+(const SecondOrderJet<N>& x, const SecondOrderJet<N>& y) {
  SecondOrderJet<N> r;
  r.a = x.a + y.a;
  r.g = x.g + y.g;
  r.h = x.h + y.h;
  return r;
}
template <int N>
SecondOrderJet<N> operator-(const SecondOrderJet<N>& x, const SecondOrderJet<N>& y) {
  SecondOrderJet<N> r;
  r.a = x.a - y.a;
  r.g = x.g - y.g;
  r.h = x.h - y.h;
  return r;
}
template <int N>
SecondOrderJet<N> operator*(const SecondOrderJet<N>& x, const SecondOrderJet<N>& y) {
  SecondOrderJet<N> r;
  r.a = x.a * y.a;
  r.g = x.a * y.g + y.a * x.g;
  for (int i = 0, p = 0; i < N; ++i) {
    const double xi = x.g[i], yi = y.g[i];
    for (int j = 0; j <= i; ++j, ++p) r.h[p] = x.a * y.h[p] + y.a * x.h[p] + xi * y.g[j] + yi * x.g[j];
  }
  return r;
}
template <int N>
SecondOrderJet<N> operator/(const SecondOrderJet<N>& x, const SecondOrderJet<N>& y) {
  const double inv = 1.0 / y.a;
  return x * internal::Chain(y, inv, -inv * inv, 2.0 * inv * inv * inv);
}

// With plain numbers.
template <int N>
SecondOrderJet<N> operator+(const SecondOrderJet<N>& x, double s) {
  SecondOrderJet<N> r = x;
  r.a += s;
  return r;
}
template <int N>
SecondOrderJet<N> operator+(double s, const SecondOrderJet<N>& x) {
  return x + s;
}
template <int N>
SecondOrderJet<N> operator-(const SecondOrderJet<N>& x, double s) {
  return x + (-s);
}
template <int N>
SecondOrderJet<N> operator-(double s, const SecondOrderJet<N>& x) {
  return -x + s;
}
template <int N>
SecondOrderJet<N> operator*(const SecondOrderJet<N>& x, double s) {
  SecondOrderJet<N> r;
  r.a = x.a * s;
  r.g = x.g * s;
  r.h = x.h * s;
  return r;
}
template <int N>
SecondOrderJet<N> operator*(double s, const SecondOrderJet<N>& x) {
  return x * s;
}
template <int N>
SecondOrderJet<N> operator/(const SecondOrderJet<N>& x, double s) {
  return x * (1.0 / s);
}
template <int N>
SecondOrderJet<N> operator/(double s, const SecondOrderJet<N>& x) {
  const double inv = 1.0 / x.a;
  return internal::Chain(x, s * inv, -s * inv * inv, 2.0 * s * inv * inv * inv);
}

// Comparisons look at the value, as ceres::Jet's do.
template <int N>
bool operator<(const SecondOrderJet<N>& x, const SecondOrderJet<N>& y) {
  return x.a < y.a;
}
template <int N>
bool operator>(const SecondOrderJet<N>& x, const SecondOrderJet<N>& y) {
  return x.a > y.a;
}
template <int N>
bool operator<=(const SecondOrderJet<N>& x, const SecondOrderJet<N>& y) {
  return x.a <= y.a;
}
template <int N>
bool operator>=(const SecondOrderJet<N>& x, const SecondOrderJet<N>& y) {
  return x.a >= y.a;
}
template <int N>
bool operator==(const SecondOrderJet<N>& x, const SecondOrderJet<N>& y) {
  return x.a == y.a;
}
template <int N>
bool operator!=(const SecondOrderJet<N>& x, const SecondOrderJet<N>& y) {
  return x.a != y.a;
}
template <int N>
bool operator<(const SecondOrderJet<N>& x, double s) {
  return x.a < s;
}
template <int N>
bool operator>(const SecondOrderJet<N>& x, double s) {
  return x.a > s;
}
template <int N>
bool operator<=(const SecondOrderJet<N>& x, double s) {
  return x.a <= s;
}
template <int N>
bool operator>=(const SecondOrderJet<N>& x, double s) {
  return x.a >= s;
}

template <int N>
SecondOrderJet<N> sin(const SecondOrderJet<N>& x) {
  const double s = std::sin(x.a), c = std::cos(x.a);
  return internal::Chain(x, s, c, -s);
}
template <int N>
SecondOrderJet<N> cos(const SecondOrderJet<N>& x) {
  const double s = std::sin(x.a), c = std::cos(x.a);
  return internal::Chain(x, c, -s, -c);
}
template <int N>
SecondOrderJet<N> tan(const SecondOrderJet<N>& x) {
  const double t = std::tan(x.a), d = 1.0 + t * t;
  return internal::Chain(x, t, d, 2.0 * t * d);
}
template <int N>
SecondOrderJet<N> sqrt(const SecondOrderJet<N>& x) {
  const double s = std::sqrt(x.a);
  return internal::Chain(x, s, 0.5 / s, -0.25 / (s * x.a));
}
template <int N>
SecondOrderJet<N> exp(const SecondOrderJet<N>& x) {
  const double e = std::exp(x.a);
  return internal::Chain(x, e, e, e);
}
template <int N>
SecondOrderJet<N> abs(const SecondOrderJet<N>& x) {
  return x.a < 0 ? -x : x;
}
template <int N>
SecondOrderJet<N> abs2(const SecondOrderJet<N>& x) {
  return x * x;
}
template <int N>
SecondOrderJet<N> atan2(const SecondOrderJet<N>& y, const SecondOrderJet<N>& x) {
  // d/dy = x / r2, d/dx = -y / r2; d2/dy2 = -2xy / r4, d2/dx2 = 2xy / r4, d2/dxdy = (y^2 - x^2) / r4.
  const double r2 = x.a * x.a + y.a * y.a, r4 = r2 * r2;
  const double fy = x.a / r2, fx = -y.a / r2;
  const double fyy = -2.0 * x.a * y.a / r4, fxx = -fyy, fxy = (y.a * y.a - x.a * x.a) / r4;
  SecondOrderJet<N> r;
  r.a = std::atan2(y.a, x.a);
  r.g = fy * y.g + fx * x.g;
  for (int i = 0, p = 0; i < N; ++i) {
    for (int j = 0; j <= i; ++j, ++p) {
      r.h[p] = fy * y.h[p] + fx * x.h[p] + fyy * y.g[i] * y.g[j] + fxx * x.g[i] * x.g[j] +
               fxy * (x.g[i] * y.g[j] + y.g[i] * x.g[j]);
    }
  }
  return r;
}
// Prints the value (error messages show numbers).
template <int N>
std::ostream& operator<<(std::ostream& out, const SecondOrderJet<N>& x) {
  return out << x.a;
}
template <int N>
bool isfinite(const SecondOrderJet<N>& x) {
  return std::isfinite(x.a) && x.g.allFinite() && x.h.allFinite();
}

}  // namespace scara

namespace Eigen {

template <int N>
struct NumTraits<scara::SecondOrderJet<N>> {
  using Real = scara::SecondOrderJet<N>;
  using NonInteger = Real;
  using Nested = Real;
  using Literal = Real;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1 + N + scara::SecondOrderJet<N>::kPacked,
    AddCost = ReadCost,
    MulCost = 4 * ReadCost,
  };
  static Real epsilon() { return Real(std::numeric_limits<double>::epsilon()); }
  static Real dummy_precision() { return Real(1e-12); }
  static Real highest() { return Real(std::numeric_limits<double>::max()); }
  static Real lowest() { return Real(-std::numeric_limits<double>::max()); }
  static Real infinity() { return Real(std::numeric_limits<double>::infinity()); }
  static Real quiet_NaN() { return Real(std::numeric_limits<double>::quiet_NaN()); }
  static int digits10() { return NumTraits<double>::digits10(); }
};

}  // namespace Eigen
