#include "scara/plant/open_loop.h"

#include <algorithm>
#include <cmath>

#include "scara/common/error.h"
#include "scara/model/arm_kinematics.h"
#include "scara/model/pendulum.h"

namespace scara {

namespace {
PlantSample Sample(Plant& plant, const Eigen::Vector2d& tau_next) {
  PlantSample s;
  s.t = plant.time();
  s.x = plant.state();
  s.tau = tau_next;
  s.motor_angle = plant.motor_angle();
  s.friction = plant.friction_torque();
  s.normal_force = plant.normal_force();
  const ModelParams& m = plant.params().model;
  s.p_pivot_W = ForwardKinematics<double>(m.arm, s.x.segment<2>(0));
  s.p_tip_W = Vec3<double>(s.p_pivot_W.x(), s.p_pivot_W.y(), 0) +
              m.pendulum.length * TiltDirection<double>(s.x.segment<2>(2));
  s.energy = plant.Energy();
  s.measurement = plant.Read();
  return s;
}

}  // namespace

OpenLoopResult SimulateOpenLoop(Plant& plant, const State<double>& x0, const TorqueSchedule& schedule,
                                double duration, double dt_out) {
  SCARA_THROW_UNLESS(std::isfinite(duration) && duration > 0 && duration <= 1e6,
                     "the duration must lie in (0, 1e6] s, got " << duration);
  SCARA_THROW_UNLESS(std::isfinite(dt_out) && dt_out > 0, "the output period must be > 0 s, got " << dt_out);
  plant.Reset(x0, 0.0);
  OpenLoopResult result;
  SCARA_THROW_UNLESS(duration / dt_out <= 5e7, "the output would have more than 5e7 rows (duration "
                                                   << duration << " s, output period " << dt_out << " s)");
  const long n_grid = static_cast<long>(std::floor(duration / dt_out + 1e-9));
  const bool off_grid = duration - n_grid * dt_out > 1e-9;
  const long n_out = n_grid + (off_grid ? 1 : 0);
  result.samples.reserve(n_out + 1);
  result.samples.push_back(Sample(plant, plant.Saturate(schedule.At(0.0))));
  for (long k = 1; k <= n_out && !plant.halted(); ++k) {
    const double t_target = k <= n_grid ? k * dt_out : duration;
    // Advance to the output time, stopping at every torque change on the way.
    while (plant.time() < t_target - 1e-12 && !plant.halted()) {
      const double t_now = plant.time();
      const double t_next = std::min(t_target, schedule.NextChangeAfter(t_now + 1e-12));
      plant.Advance(schedule.At(t_now + 1e-12), t_next - t_now);
    }
    result.samples.push_back(Sample(plant, plant.Saturate(schedule.At(plant.time() + 1e-12))));
  }
  result.events = plant.events();
  result.halted = plant.halted();
  return result;
}

std::vector<std::string> PlantSampleColumns() {
  return {"t",      "q1",     "q2",     "dq1",          "dq2",        "alpha",     "beta",
          "dalpha", "dbeta",  "tau1",   "tau2",         "ee_x",       "ee_y",      "tip_x",
          "tip_y",  "tip_z",  "qm1",    "qm2",          "friction1",  "friction2", "normal_force",
          "energy", "enc_q1", "enc_q2", "tilt_alpha_E", "tilt_beta_E"};
}

void WriteSamplesCsv(const std::vector<PlantSample>& samples, std::ostream& out) {
  const std::vector<std::string> cols = PlantSampleColumns();
  for (std::size_t i = 0; i < cols.size(); ++i) out << (i ? "," : "") << cols[i];
  out << "\n";
  for (const PlantSample& s : samples) {
    out << s.t;
    // Header order q1,q2,dq1,dq2,alpha,beta,dalpha,dbeta; state order is (q1,q2,alpha,beta, rates).
    for (int i : {0, 1, 4, 5, 2, 3, 6, 7}) out << "," << s.x[i];
    out << "," << s.tau[0] << "," << s.tau[1] << "," << s.p_pivot_W.x() << "," << s.p_pivot_W.y() << ","
        << s.p_tip_W.x() << "," << s.p_tip_W.y() << "," << s.p_tip_W.z() << "," << s.motor_angle[0] << ","
        << s.motor_angle[1] << "," << s.friction[0] << "," << s.friction[1] << "," << s.normal_force << ","
        << s.energy << "," << s.measurement.q_encoder[0] << "," << s.measurement.q_encoder[1] << ","
        << s.measurement.tilt_E[0] << "," << s.measurement.tilt_E[1] << "\n";
  }
}

}  // namespace scara
