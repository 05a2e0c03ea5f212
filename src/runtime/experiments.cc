#include "scara/runtime/experiments.h"

#include <algorithm>
#include <cmath>

#include "scara/common/error.h"
#include "scara/control/dynamic_compensation.h"

namespace scara {

namespace {
ClosedLoopResult RunWith(const RobotFile& robot, const ControllerFactory& make, const Scenario& s,
                         const BalanceCriterion& criterion = {}) {
  std::unique_ptr<Controller> c = make(robot);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  return RunClosedLoop(robot, robot.plant, s, *c, fc, criterion);
}
}  // namespace

std::vector<LimitCycle> MeasureLimitCycles(const RobotFile& robot, const ControllerFactory& make,
                                           const std::vector<double>& quantizations, double duration,
                                           double settle) {
  std::vector<LimitCycle> out;
  for (double q : quantizations) {
    Scenario s = DefaultScenario(robot);
    s.name = "limit cycle, quantisation " + std::to_string(q) + " rad";
    s.duration = duration;
    TiltSensorParams tilt = robot.plant.tilt_sensor;
    tilt.quantization = q;
    s.tilt_sensor = tilt;
    const ClosedLoopResult r = RunWith(robot, make, s);
    LimitCycle lc;
    lc.quantization = q;
    lc.balanced = !r.summary.fell;
    double amin = 1e9, amax = -1e9, dmin = 1e9, dmax = -1e9, bmin = 1e9, bmax = -1e9, e2 = 0;
    long n = 0;
    for (const LogRow& row : r.log) {
      if (row.t < settle) continue;
      const double a = row.x_true[2], da = row.x_true[6], b = row.x_true[3];
      amin = std::min(amin, a), amax = std::max(amax, a);
      dmin = std::min(dmin, da), dmax = std::max(dmax, da);
      bmin = std::min(bmin, b), bmax = std::max(bmax, b);
      e2 += row.pivot_error * row.pivot_error;
      ++n;
      lc.t.push_back(row.t);
      lc.alpha.push_back(a);
      lc.dalpha.push_back(da);
    }
    if (n > 0) {
      lc.alpha_amplitude = 0.5 * (amax - amin);
      lc.dalpha_amplitude = 0.5 * (dmax - dmin);
      lc.beta_amplitude = 0.5 * (bmax - bmin);
      lc.pivot_rms_error = std::sqrt(e2 / n);
    }
    out.push_back(std::move(lc));
  }
  return out;
}

void WriteLimitCycleCsv(std::ostream& out, const std::vector<LimitCycle>& cycles) {
  out << "quantization,alpha_amplitude,dalpha_amplitude,beta_amplitude,pivot_rms_error,balanced\n";
  for (const LimitCycle& c : cycles) {
    out << c.quantization << "," << c.alpha_amplitude << "," << c.dalpha_amplitude << "," << c.beta_amplitude
        << "," << c.pivot_rms_error << "," << (c.balanced ? 1 : 0) << "\n";
  }
}

void WritePhasePlaneCsv(std::ostream& out, const std::vector<LimitCycle>& cycles) {
  out << "quantization,t,alpha,dalpha\n";
  for (const LimitCycle& c : cycles) {
    for (std::size_t i = 0; i < c.t.size(); ++i) {
      out << c.quantization << "," << c.t[i] << "," << c.alpha[i] << "," << c.dalpha[i] << "\n";
    }
  }
}

LargestTilt MeasureLargestTilt(const RobotFile& robot, const ControllerFactory& make,
                               const std::vector<double>& directions, double duration, double resolution,
                               const BalanceCriterion& criterion) {
  SCARA_THROW_UNLESS(std::isfinite(resolution) && resolution > 0,
                     "largest tilt: the bisection's resolution (--resolution) must be > 0 rad, got " << resolution);
  LargestTilt out;
  out.controller = make(robot)->Name();
  out.duration = duration;
  out.criterion = criterion;
  for (double phi : directions) {
    auto recovers = [&](double tilt) {
      Scenario s = DefaultScenario(robot);
      s.duration = duration;
      s.initial[2] = tilt * std::cos(phi);
      s.initial[3] = tilt * std::sin(phi);
      return RunWith(robot, make, s, criterion).summary.balanced;
    };
    double lo = 0.0, hi = std::min(0.45, robot.plant.fall_tilt * 0.9);
    if (recovers(hi)) {
      out.directions.push_back({phi, hi, hi});
      continue;
    }
    while (hi - lo > resolution) {
      const double mid = 0.5 * (lo + hi);
      (recovers(mid) ? lo : hi) = mid;
    }
    out.directions.push_back({phi, lo, hi});
  }
  return out;
}

}  // namespace scara
