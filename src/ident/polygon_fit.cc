#include "scara/ident/polygon_fit.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include <ceres/ceres.h>

#include "scara/common/error.h"

namespace scara {
namespace {

constexpr int kFree = 2;  // free breakpoints: one inside each direction's measured range

// The measured range: [v_min, v_neg] and [v_pos, v_max] (v_neg < 0 < v_pos the slowest steady speeds), and
// for the breakaway-anchored polygon the sticking velocity.
struct Range {
  double v_min, v_neg, v_pos, v_max;
  bool anchored = false;
  double v_stick = 0;
};

template <typename T>
T Sigmoid(const T& z) {
  using std::exp;
  return T(1) / (T(1) + exp(-z));
}

// The paper's polygon: v_min, b1(z0) in (v_min, v_neg), v_neg, v_pos, b4(z1) in (v_pos, v_max), v_max; the
// middle segment bridges the gap around zero velocity, where constant torques cannot hold a steady speed.
// The anchored one: v_min, v_neg, -v_stick, v_stick, v_pos, v_max (z unused).
template <typename T>
std::array<T, 6> Breakpoints(const T* z, const Range& r) {
  if (r.anchored) {
    return {T(r.v_min), T(r.v_neg), T(-r.v_stick), T(r.v_stick), T(r.v_pos), T(r.v_max)};
  }
  return {T(r.v_min), T(r.v_min) + T(r.v_neg - r.v_min) * Sigmoid(z[0]), T(r.v_neg),
          T(r.v_pos), T(r.v_pos) + T(r.v_max - r.v_pos) * Sigmoid(z[1]), T(r.v_max)};
}

template <typename T>
T EvaluatePolygon(const std::array<T, 6>& v, const T* f, const T& x) {
  int s = 0;
  while (s < 4 && x > v[s + 1]) ++s;
  const T w = (x - v[s]) / (v[s + 1] - v[s]);
  return (T(1) - w) * f[s] + w * f[s + 1];
}

struct Residual {
  Residual(double velocity, double torque, const Range& range)
      : velocity(velocity), torque(torque), range(range) {}
  template <typename T>
  bool operator()(const T* z, const T* f, T* r) const {
    r[0] = T(torque) - EvaluatePolygon(Breakpoints(z, range), f, T(velocity));
    return true;
  }
  double velocity, torque;
  Range range;
};

PolygonFit Fit(const std::vector<FrictionSample>& samples, const BreakawayTorque* breakaway,
               const PolygonFitOptions& options, const std::string& what) {
  const bool anchored = breakaway != nullptr;
  // Unknowns: the paper's polygon 6 torques and 2 breakpoints; the anchored one the 4 outer torques.
  const int n_params = anchored ? 4 : 6 + kFree;
  SCARA_THROW_UNLESS(static_cast<int>(samples.size()) >= 4 * options.min_points_per_segment &&
                         static_cast<int>(samples.size()) > n_params,
                     what << ": " << samples.size()
                          << " measurements are too few for a 5-segment polygon (need at least "
                          << std::max(4 * options.min_points_per_segment, n_params + 1) << ")");
  Range r{1e300, -1e300, 1e300, -1e300, anchored, options.sticking_velocity};
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double v = samples[i].velocity;
    SCARA_THROW_UNLESS(std::isfinite(v) && std::isfinite(samples[i].torque),
                       what << ": measurement " << i << " is not finite");
    r.v_min = std::min(r.v_min, v);
    r.v_max = std::max(r.v_max, v);
    if (v < 0) r.v_neg = std::max(r.v_neg, v);
    if (v > 0) r.v_pos = std::min(r.v_pos, v);
  }
  SCARA_THROW_UNLESS(r.v_min < 0 && r.v_max > 0,
                     what << ": the velocities span [" << r.v_min << ", " << r.v_max
                          << "] rad/s; the polygon needs both directions of motion");
  // Per direction the paper's polygon has four unknowns (three torques and one breakpoint): it needs at least
  // four measurements at three or more distinct speeds; the anchored one fits a line: two at two speeds.
  const long need_distinct = anchored ? 2 : 3, need_points = anchored ? 2 : 4;
  for (int side : {-1, 1}) {
    std::vector<double> speeds;
    for (const FrictionSample& s : samples) {
      if (s.velocity * side > 0) speeds.push_back(s.velocity);
    }
    std::sort(speeds.begin(), speeds.end());
    const long distinct = std::unique(speeds.begin(), speeds.end()) - speeds.begin();
    SCARA_THROW_UNLESS(
        distinct >= need_distinct && static_cast<long>(speeds.size()) >= need_points,
        what << ": the measured velocities do not cover the breakpoints: the "
             << (side < 0 ? "negative" : "positive") << " direction has " << speeds.size()
             << " measurements at " << distinct
             << " distinct speeds; the polygon needs at least " << need_points << " at " << need_distinct
             << " or more speeds per direction");
  }
  if (anchored) {
    SCARA_THROW_UNLESS(options.sticking_velocity > 0 &&
                           options.sticking_velocity < std::min(-r.v_neg, r.v_pos),
                       what << ": the measured velocities do not cover the breakpoints: the sticking velocity "
                            << options.sticking_velocity << " rad/s must lie in (0, "
                            << std::min(-r.v_neg, r.v_pos) << "), below the slowest steady measurement");
    for (const auto& [name, value, count] :
         {std::tuple{"negative", breakaway->negative, breakaway->negative_count},
          std::tuple{"positive", breakaway->positive, breakaway->positive_count}}) {
      SCARA_THROW_UNLESS(std::isfinite(value) && value > 0 && count >= 1,
                         what << ": the " << name << " breakaway torque must be a positive measured value, got "
                              << value << " N m from " << count << " runs that moved");
    }
  }
  // Start: the free breakpoints in the middle of each side (z = 0), torques from the nearest measurements.
  std::array<double, kFree> z = {0.0, 0.0};
  std::array<double, 6> f{};
  if (anchored) {
    f[2] = -breakaway->negative;
    f[3] = breakaway->positive;
  }
  {
    const std::array<double, 6> v0 = Breakpoints(z.data(), r);
    for (int k = 0; k < 6; ++k) {
      if (anchored && (k == 2 || k == 3)) continue;
      double best = 1e300;
      for (const FrictionSample& s : samples) {
        if (std::fabs(s.velocity - v0[k]) < best) {
          best = std::fabs(s.velocity - v0[k]);
          f[k] = s.torque;
        }
      }
    }
  }

  ceres::Problem problem;
  for (const FrictionSample& s : samples) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<Residual, 1, kFree, 6>(new Residual(s.velocity, s.torque, r)),
        new ceres::CauchyLoss(options.robust_scale), z.data(), f.data());
  }
  if (anchored) {
    problem.SetParameterBlockConstant(z.data());
    problem.SetManifold(f.data(), new ceres::SubsetManifold(6, {2, 3}));  // the breakaway torques are data
  }
  ceres::Solver::Options so;
  so.max_num_iterations = options.max_iterations;
  so.linear_solver_type = ceres::DENSE_QR;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  SCARA_THROW_UNLESS(summary.IsSolutionUsable(), what << ": the polygon fit failed: " << summary.message);

  PolygonFit fit;
  fit.iterations = static_cast<int>(summary.iterations.size());
  const std::array<double, 6> v = Breakpoints(z.data(), r);
  fit.polygon.velocity = v;
  fit.polygon.torque = f;
  fit.points_per_segment.assign(5, 0);
  double sq = 0;
  for (const FrictionSample& s : samples) {
    int seg = 0;
    while (seg < 4 && s.velocity > v[seg + 1]) ++seg;
    ++fit.points_per_segment[seg];
    const double e = s.torque - PolygonFriction::Evaluate(fit.polygon, s.velocity);
    sq += e * e;
    fit.max_abs_residual = std::max(fit.max_abs_residual, std::fabs(e));
  }
  fit.rms_residual = std::sqrt(sq / samples.size());
  // The paper's polygon: segment 3 bridges the zero-velocity gap and holds no steady measurement. The
  // anchored one: segments 2-4 lie inside the gap.
  for (int s : anchored ? std::vector<int>{0, 4} : std::vector<int>{0, 1, 3, 4}) {
    SCARA_THROW_UNLESS(fit.points_per_segment[s] >= options.min_points_per_segment,
                       what << ": the measured velocities do not cover the fitted breakpoints: segment "
                            << s + 1 << " [" << v[s] << ", " << v[s + 1] << "] rad/s holds "
                            << fit.points_per_segment[s] << " measurements (need "
                            << options.min_points_per_segment << "); measure more velocities there");
  }

  // Parameter uncertainty: Ceres' covariance of (z, f), then the breakpoints' through the Jacobian dv/dz.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{z.data(), z.data()}, {f.data(), f.data()}};
  // Ceres gives (J^T J)^-1 for unit residual variance; scale by the residual variance s^2 = SSR / (n - p).
  const double s2 = sq / std::max(1.0, static_cast<double>(samples.size()) - n_params);
  if (anchored) blocks = {{f.data(), f.data()}};
  if (covariance.Compute(blocks, &problem)) {
    Eigen::Matrix<double, kFree, kFree, Eigen::RowMajor> Czz = Eigen::Matrix2d::Zero();
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> Cff;
    if (!anchored) covariance.GetCovarianceBlock(z.data(), z.data(), Czz.data());
    covariance.GetCovarianceBlock(f.data(), f.data(), Cff.data());
    using J2 = ceres::Jet<double, kFree>;
    std::array<J2, kFree> zj;
    for (int i = 0; i < kFree; ++i) zj[i] = J2(z[i], i);
    const std::array<J2, 6> vj = Breakpoints(zj.data(), r);
    Eigen::Matrix<double, 6, kFree> D;
    for (int k = 0; k < 6; ++k) D.row(k) = vj[k].v.transpose();
    const Eigen::Matrix<double, 6, 6> Cvv = D * Czz * D.transpose();
    for (int k = 0; k < 6; ++k) {
      fit.velocity_std[k] = std::sqrt(std::max(0.0, s2 * Cvv(k, k)));
      fit.torque_std[k] = std::sqrt(std::max(0.0, s2 * Cff(k, k)));
    }
  }
  if (anchored) {  // the breakaway torques: the standard error of their measurement
    fit.torque_std[2] = breakaway->negative_std;
    fit.torque_std[3] = breakaway->positive_std;
  }
  return fit;
}

}  // namespace

PolygonFit FitFrictionPolygon(const std::vector<FrictionSample>& samples, const PolygonFitOptions& options,
                              const std::string& what) {
  return Fit(samples, nullptr, options, what);
}

PolygonFit FitFrictionPolygon(const std::vector<FrictionSample>& samples, const BreakawayTorque& breakaway,
                              const PolygonFitOptions& options, const std::string& what) {
  return Fit(samples, &breakaway, options, what);
}

}  // namespace scara
