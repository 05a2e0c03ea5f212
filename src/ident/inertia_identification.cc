#include "scara/ident/inertia_identification.h"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <numbers>
#include <random>

#include <ceres/ceres.h>
#include <Eigen/SVD>

#include "scara/common/error.h"
#include "scara/control/dynamic_compensation.h"
#include "scara/estimation/savitzky_golay.h"
#include "scara/hw/simulated_robot.h"
#include "scara/model/arm_dynamics.h"
#include "scara/plant/plant.h"

namespace scara {
namespace {

// The arm with base parameters theta, unchecked (the regressor evaluates it at unit vectors, which are not
// physical arms). Link 2 gets a unit mass, its centre of mass and inertia chosen so that m2 l1 lc2 = theta_3
// and I2 + m2 lc2^2 = theta_2; link 1 carries theta_1 - m2 l1^2 as a bare inertia; rotor 1 is lumped into it.
ArmParams ArmWithBaseParametersUnchecked(const ArmParams& geometry, const Eigen::Vector4d& theta) {
  ArmParams arm = geometry;
  const double l1 = geometry.link[0].length;
  arm.link[1].mass = 1.0;
  arm.link[1].com = theta[2] / l1;
  arm.link[1].inertia = theta[1] - arm.link[1].com * arm.link[1].com;
  arm.link[0].mass = 0.0;
  arm.link[0].com = 0.0;
  arm.link[0].inertia = theta[0] - l1 * l1;
  arm.rotor_inertia[0] = 0.0;
  arm.rotor_inertia[1] = theta[3] / (geometry.gear_ratio[1] * geometry.gear_ratio[1]);
  return arm;
}

struct TorqueResidual {
  TorqueResidual(const Eigen::Vector4d& y, double velocity, double torque)
      : y(y), velocity(velocity), torque(torque) {}
  template <typename T>
  bool operator()(const T* theta, const T* friction, T* r) const {
    T model = T(0);
    for (int k = 0; k < 4; ++k) model += T(y[k]) * theta[k];
    const double sign = velocity > 0 ? 1.0 : -1.0;
    model += friction[0] * T(sign) + friction[1] * T(velocity);
    r[0] = T(torque) - model;
    return true;
  }
  Eigen::Vector4d y;
  double velocity, torque;
};

}  // namespace

Eigen::Vector4d ArmBaseParameters(const ArmParams& arm) {
  const LinkParams& a = arm.link[0];
  const LinkParams& b = arm.link[1];
  const Eigen::Vector2d r = arm.ReflectedRotorInertia();
  return {a.inertia + a.mass * a.com * a.com + b.mass * a.length * a.length + r[0],
          b.inertia + b.mass * b.com * b.com, b.mass * a.length * b.com, r[1]};
}

ArmParams ArmWithBaseParameters(const ArmParams& geometry, const Eigen::Vector4d& theta) {
  SCARA_THROW_UNLESS(theta.allFinite() && theta[1] > 0 && theta[3] >= 0,
                     "base parameters: theta_2 must be > 0 and theta_4 >= 0 kg m^2, got theta = ("
                         << theta.transpose() << ")");
  // M(q) is positive definite for every elbow angle iff it is at c2 = +-1 (its entries are affine in c2).
  for (double c2 : {-1.0, 1.0}) {
    Eigen::Matrix2d M;
    M << theta[0] + theta[1] + 2 * theta[2] * c2, theta[1] + theta[2] * c2, theta[1] + theta[2] * c2,
        theta[1] + theta[3];
    SCARA_THROW_UNLESS(M(0, 0) > 0 && M.determinant() > 0,
                       "base parameters: the mass matrix is not positive definite at cos(q2) = "
                           << c2 << " for theta = (" << theta.transpose() << ")");
  }
  return ArmWithBaseParametersUnchecked(geometry, theta);
}

ExcitationRecord RecordExcitation(ArmSession& session, const RobotFile& robot, const ExcitationOptions& o) {
  const ArmParams& arm = robot.model.arm;
  SCARA_THROW_UNLESS(o.duration > 0 && o.base_frequency > 0 && o.harmonics >= 1 && o.tracking_bandwidth > 0 &&
                         o.speed_fraction > 0 && o.speed_fraction <= 1,
                     "excitation: duration, base_frequency, harmonics and tracking_bandwidth must be > 0 and "
                     "speed_fraction in (0, 1]");
  const double w0 = 2 * std::numbers::pi * o.base_frequency;
  // Fourier coefficients (seeded), f_j(t) = sum_k a_jk sin(k w0 t) + b_jk cos(k w0 t), scaled to the
  // amplitude and the speed bound over one period.
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd a(2, o.harmonics), b(2, o.harmonics);
  for (int j = 0; j < 2; ++j) {
    for (int k = 0; k < o.harmonics; ++k) {
      a(j, k) = u(rng) / (k + 1);
      b(j, k) = u(rng) / (k + 1);
    }
  }
  auto series = [&](int j, double t, double* f, double* df, double* ddf) {
    *f = *df = *ddf = 0;
    for (int k = 0; k < o.harmonics; ++k) {
      const double w = (k + 1) * w0, s = std::sin(w * t), c = std::cos(w * t);
      *f += a(j, k) * s + b(j, k) * c;
      *df += w * (a(j, k) * c - b(j, k) * s);
      *ddf += -w * w * (a(j, k) * s + b(j, k) * c);
    }
  };
  for (int j = 0; j < 2; ++j) {
    double f_max = 0, df_max = 0;
    for (double t = 0; t < 1.0 / o.base_frequency; t += 1e-3) {
      double f, df, ddf;
      series(j, t, &f, &df, &ddf);
      f_max = std::max(f_max, std::fabs(f));
      df_max = std::max(df_max, std::fabs(df));
    }
    const double scale =
        std::min(o.amplitude[j] / f_max, o.speed_fraction * arm.velocity_limit[j] / df_max);
    a.row(j) *= scale;
    b.row(j) *= scale;
    SCARA_THROW_UNLESS(o.center[j] - o.amplitude[j] > arm.joint_min[j] &&
                           o.center[j] + o.amplitude[j] < arm.joint_max[j],
                       "excitation: joint " << j + 1 << " range [" << o.center[j] - o.amplitude[j] << ", "
                                            << o.center[j] + o.amplitude[j] << "] rad leaves the joint limits");
  }
  // A quintic ramp-in over the first 2 s, so that the arm starts at rest at the centre (s(0) = s'(0) = 0).
  const double ramp = 2.0;  // s
  auto reference = [&](double t, Eigen::Vector2d* q, Eigen::Vector2d* dq, Eigen::Vector2d* ddq) {
    const double x = std::min(t / ramp, 1.0);
    const double s = x * x * x * (10 - 15 * x + 6 * x * x);
    const double ds = 30 * x * x * (1 - x) * (1 - x) / ramp;
    const double dds = 60 * x * (1 - x) * (1 - 2 * x) / (ramp * ramp);
    for (int j = 0; j < 2; ++j) {
      double f, df, ddf;
      series(j, t, &f, &df, &ddf);
      (*q)[j] = o.center[j] + s * f;
      (*dq)[j] = ds * f + s * df;
      (*ddq)[j] = dds * f + 2 * ds * df + s * ddf;
    }
  };

  const std::shared_ptr<const FrictionModel> friction =
      MakeFrictionCompensationModel(robot.control.friction_compensation);
  const ArmTrackingController tracking(robot.model, *friction, robot.control.friction_lookahead,
                                       o.tracking_bandwidth);
  session.SetRun("the excitation's move to its centre");
  session.MoveTo(o.center);
  session.SetRun("the excitation");
  ExcitationRecord rec;
  rec.sample_period = session.sample_period();
  const long n = std::lround(o.duration / rec.sample_period);
  rec.q.reserve(n);
  rec.tau.reserve(n);
  const double t0 = session.last().t + rec.sample_period;
  for (long k = 0; k < n; ++k) {
    const ArmSample& s = session.Read();
    Eigen::Vector2d q_ref, dq_ref, ddq_ref;
    reference(s.t - t0, &q_ref, &dq_ref, &ddq_ref);
    const Eigen::Vector2d tau = tracking.Compute(s.q, s.dq, q_ref, dq_ref, ddq_ref)
                                    .tau.cwiseMax(-arm.torque_limit)
                                    .cwiseMin(arm.torque_limit);
    session.Write(tau);
    if (k > 0) rec.valid.push_back(s.previous_command_applied);
    rec.t.push_back(s.t);
    rec.q.push_back(s.q);
    rec.tau.push_back(tau);
  }
  session.Brake();
  rec.valid.push_back(false);  // the last torque's fate is not read here: left out
  return rec;
}

namespace {

// The simulated robot, recording the plant's true motor-side angle over the gear ratio at every Read(): the
// exact angles a noise-free study needs, which no real robot delivers.
class ExactAngleRecorder final : public RobotInterface {
 public:
  explicit ExactAngleRecorder(SimulatedRobot& simulated) : simulated_(simulated) {}
  Measurement Read() override {
    const Measurement m = simulated_.Read();
    t.push_back(m.t);
    exact.push_back(simulated_.plant().motor_angle());
    return m;
  }
  void Write(const Eigen::Vector2d& tau) override { simulated_.Write(tau); }
  double sample_period() const override { return simulated_.sample_period(); }
  std::vector<double> t;                // s, of each Read()
  std::vector<Eigen::Vector2d> exact;   // rad, at each Read()

 private:
  SimulatedRobot& simulated_;
};

// The excitation recorded on the simulated robot of `plant_params` (arm at rest at the trajectory's centre,
// pendulum off), with the exact angles of the samples the record holds.
ExcitationRecord RecordOnSimulatedRobot(const RobotFile& robot, const PlantParams& plant_params,
                                        const ExcitationOptions& o, std::vector<Eigen::Vector2d>* exact) {
  Plant plant(plant_params.WithoutPendulum());
  State<double> x0 = State<double>::Zero();
  x0.head<2>() = o.center;
  plant.Reset(x0);
  SimulatedRobot simulated(plant, robot.control.sample_period, 0);
  ExactAngleRecorder recorder(simulated);
  ArmSession session(recorder, robot, ArmSessionParams{});
  ExcitationRecord rec = RecordExcitation(session, robot, o);
  if (exact) {
    exact->clear();
    std::size_t i = 0;
    for (double t : rec.t) {
      while (i < recorder.t.size() && recorder.t[i] != t) ++i;
      SCARA_THROW_UNLESS(i < recorder.t.size(), "excitation: no exact angle at t = " << t << " s");
      exact->push_back(recorder.exact[i]);
    }
  }
  return rec;
}

}  // namespace

ExcitationRecord WithSensing(const ExcitationRecord& encoder, const std::vector<Eigen::Vector2d>* exact,
                             const AngleSensing& sensing) {
  SCARA_THROW_UNLESS(sensing.angle_noise_std >= 0 && std::isfinite(sensing.angle_noise_std),
                     "excitation: angle_noise_std must be >= 0 rad, got " << sensing.angle_noise_std);
  SCARA_THROW_UNLESS(sensing.quantized || (exact && exact->size() == encoder.q.size()),
                     "excitation: exact angles are known only on the simulated robot");
  ExcitationRecord rec = encoder;
  if (!sensing.quantized) rec.q = *exact;
  if (sensing.angle_noise_std > 0) {
    std::mt19937_64 noise_rng(sensing.seed);
    std::normal_distribution<double> n01;
    for (Eigen::Vector2d& q : rec.q) {
      for (int j = 0; j < 2; ++j) q[j] += sensing.angle_noise_std * n01(noise_rng);
    }
  }
  return rec;
}

ExcitationRecord RecordExcitation(const RobotFile& robot, const PlantParams& plant_params,
                                  const ExcitationOptions& o, const AngleSensing& sensing) {
  std::vector<Eigen::Vector2d> exact;
  const ExcitationRecord encoder = RecordOnSimulatedRobot(robot, plant_params, o, &exact);
  return WithSensing(encoder, &exact, sensing);
}

InertiaFit FitBaseParameters(const ExcitationRecord& rec, const ArmParams& geometry,
                             const InertiaFitOptions& o, const std::string& what) {
  const int w = o.half_window;
  SCARA_THROW_UNLESS(w >= 2, what << ": half_window must be >= 2 samples, got " << w);
  SCARA_THROW_UNLESS(rec.sample_period > 0 && rec.q.size() == rec.tau.size(),
                     what << ": the record needs a positive sample period and one torque per angle");
  SCARA_THROW_UNLESS(static_cast<long>(rec.q.size()) > 10L * (2 * w + 1),
                     what << ": " << rec.q.size() << " samples are too few for a " << 2 * w + 1
                          << "-sample filter (need more than " << 10 * (2 * w + 1) << ")");
  const Eigen::Matrix<double, 3, Eigen::Dynamic> C = SavitzkyGolay(w, rec.sample_period);
  // Unit-parameter arms: the regressor's columns come from the same arm_dynamics.h the plant integrates.
  std::array<ArmParams, 4> unit;
  for (int k = 0; k < 4; ++k) unit[k] = ArmWithBaseParametersUnchecked(geometry, Eigen::Vector4d::Unit(k));

  struct Row {
    Eigen::Vector4d y;
    double v, tau;
    int joint;
  };
  std::vector<Row> rows;
  const long n = static_cast<long>(rec.q.size());
  SCARA_THROW_UNLESS(rec.valid.empty() || static_cast<long>(rec.valid.size()) == n,
                     what << ": the record's validity flags must be one per sample");
  // Windows over a sample whose torque did not act over it are left out.
  const std::vector<bool> clear = WindowsOfValidSamples(rec.valid, rec.q.size(), w);
  for (long i = w; i < n - w; ++i) {
    if (!clear[i]) continue;
    Vec2<double> q = Vec2<double>::Zero(), dq = Vec2<double>::Zero(), ddq = Vec2<double>::Zero();
    Eigen::Vector2d tau = Eigen::Vector2d::Zero();
    for (int k = -w; k <= w; ++k) {
      q += C(0, k + w) * rec.q[i + k];
      dq += C(1, k + w) * rec.q[i + k];
      ddq += C(2, k + w) * rec.q[i + k];
      tau += C(0, k + w) * rec.tau[i + k];  // the same filter on both sides of the equation
    }
    Eigen::Matrix<double, 2, 4> Y;
    for (int k = 0; k < 4; ++k) {
      Y.col(k) = ArmMassMatrix<double>(unit[k], q) * ddq + ArmCoriolis<double>(unit[k], q, dq);
    }
    for (int j = 0; j < 2; ++j) {
      if (std::fabs(dq[j]) >= o.min_speed) rows.push_back({Y.row(j).transpose(), dq[j], tau[j], j});
    }
  }
  int per_joint[2] = {0, 0};
  for (const Row& r : rows) ++per_joint[r.joint];
  for (int j = 0; j < 2; ++j) {
    SCARA_THROW_UNLESS(per_joint[j] >= 100, what << ": joint " << j + 1 << " has " << per_joint[j]
                                                 << " samples faster than " << o.min_speed
                                                 << " rad/s; the fit needs at least 100 (excite it more)");
  }
  // Excitation: the condition number of the column-scaled regressor (theta, then Coulomb and viscous).
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows.size(), 8);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    A.row(i).head<4>() = rows[i].y.transpose();
    A(i, 4 + 2 * rows[i].joint) = rows[i].v > 0 ? 1.0 : -1.0;
    A(i, 5 + 2 * rows[i].joint) = rows[i].v;
  }
  const Eigen::VectorXd norms = A.colwise().norm();
  for (int c = 0; c < 8; ++c) {
    SCARA_THROW_UNLESS(norms[c] > 0, what << ": the trajectory does not excite parameter " << c + 1);
    A.col(c) /= norms[c];
  }
  // The singular values of A are those of the 8 x 8 triangular factor of its QR decomposition.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::Matrix<double, 8, 8> R = qr.matrixQR().topRows<8>().triangularView<Eigen::Upper>();
  const Eigen::Matrix<double, 8, 1> sv = Eigen::JacobiSVD<Eigen::Matrix<double, 8, 8>>(R).singularValues();
  InertiaFit fit;
  fit.condition_number = sv[0] / sv[7];
  SCARA_THROW_UNLESS(fit.condition_number < 1e6, what << ": the trajectory does not excite all parameters "
                                                         "(condition number "
                                                      << fit.condition_number << ")");

  Eigen::Vector4d theta = Eigen::Vector4d::Constant(0.1);
  std::array<Eigen::Vector2d, 2> friction = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  ceres::Problem problem;
  for (const Row& r : rows) {
    ceres::LossFunction* loss = o.robust_scale > 0 ? new ceres::HuberLoss(o.robust_scale) : nullptr;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TorqueResidual, 1, 4, 2>(
                                 new TorqueResidual(r.y, r.v, r.tau)),
                             loss, theta.data(), friction[r.joint].data());
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 50;
  so.function_tolerance = 1e-14;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  SCARA_THROW_UNLESS(summary.IsSolutionUsable() && theta.allFinite(),
                     what << ": the inertial fit failed: " << summary.message);
  double ssr = 0;
  for (const Row& r : rows) {
    double model = r.y.dot(theta) + friction[r.joint][0] * (r.v > 0 ? 1.0 : -1.0) + friction[r.joint][1] * r.v;
    ssr += (r.tau - model) * (r.tau - model);
  }
  fit.theta = theta;
  fit.coulomb << friction[0][0], friction[1][0];
  fit.viscous << friction[0][1], friction[1][1];
  fit.samples_used = static_cast<int>(rows.size());
  fit.rms_residual = std::sqrt(ssr / rows.size());
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{theta.data(), theta.data()}};
  if (covariance.Compute(blocks, &problem)) {
    Eigen::Matrix<double, 4, 4, Eigen::RowMajor> Ctt;
    covariance.GetCovarianceBlock(theta.data(), theta.data(), Ctt.data());
    const double s2 = ssr / std::max(1.0, static_cast<double>(rows.size()) - 8);
    fit.theta_std = (s2 * Ctt.diagonal()).cwiseMax(0.0).cwiseSqrt();
  }
  return fit;
}

double InertiaIdentification::SweepCase::WorstRelativeError(const Eigen::Vector4d& truth) const {
  return (fit.theta - truth).cwiseQuotient(truth).cwiseAbs().maxCoeff();
}

namespace {

void CheckIdentifyInertia(const ExcitationOptions& excitation, const std::vector<double>& noise_levels) {
  SCARA_THROW_UNLESS(std::isfinite(excitation.duration) && excitation.duration >= 5 && excitation.duration <= 600,
                     "inertia identification: the excitation's duration (--duration) must lie in [5, 600] s, got "
                         << excitation.duration);
  for (double n : noise_levels) {
    SCARA_THROW_UNLESS(std::isfinite(n) && n >= 0 && n < 0.1,
                       "inertia identification: noise levels (--noise) must lie in [0, 0.1) rad, got " << n);
  }
}

// The fit of the record as sensed, and the sweep over the same record (with exact angles where known).
InertiaIdentification FitRecord(const RobotFile& robot, const std::string& robot_name,
                                const ExcitationOptions& excitation, const InertiaFitOptions& fit_options,
                                bool sweep_noise, const std::vector<double>& noise_levels,
                                const ExcitationRecord& encoder, const std::vector<Eigen::Vector2d>* exact) {
  InertiaIdentification id;
  id.source = robot_name;
  id.duration = excitation.duration;
  id.true_theta = ArmBaseParameters(robot.plant.model.arm);
  id.nominal_theta = ArmBaseParameters(robot.model.arm);
  const std::string what = robot_name + " excitation";
  id.fit = FitBaseParameters(encoder, robot.model.arm, fit_options, what);
  if (sweep_noise) {
    if (exact) {
      AngleSensing s;
      s.quantized = false;
      id.noise_sweep.push_back({"exact", 0.0, FitBaseParameters(WithSensing(encoder, exact, s), robot.model.arm,
                                                                 fit_options, what)});
    }
    for (double n : noise_levels) {
      AngleSensing s;
      s.angle_noise_std = n;
      id.noise_sweep.push_back(
          {"encoder", n, FitBaseParameters(WithSensing(encoder, nullptr, s), robot.model.arm, fit_options, what)});
    }
  }
  return id;
}

}  // namespace

InertiaIdentification IdentifyInertia(const RobotFile& robot, RobotInterface& arm, const std::string& robot_name,
                                      const ExcitationOptions& excitation, const InertiaFitOptions& fit_options,
                                      bool sweep_noise, const std::vector<double>& noise_levels) {
  CheckIdentifyInertia(excitation, noise_levels);
  const auto wall_start = std::chrono::steady_clock::now();
  ArmSession session(arm, robot, ArmSessionParams{});
  const ExcitationRecord encoder = RecordExcitation(session, robot, excitation);
  session.TorqueOff();
  InertiaIdentification id =
      FitRecord(robot, robot_name, excitation, fit_options, sweep_noise, noise_levels, encoder, nullptr);
  id.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return id;
}

InertiaIdentification IdentifyInertia(const RobotFile& robot, const ExcitationOptions& excitation,
                                      const InertiaFitOptions& fit_options, bool sweep_noise,
                                      const std::vector<double>& noise_levels) {
  CheckIdentifyInertia(excitation, noise_levels);
  const auto wall_start = std::chrono::steady_clock::now();
  std::vector<Eigen::Vector2d> exact;
  const ExcitationRecord encoder = RecordOnSimulatedRobot(robot, robot.plant, excitation, &exact);
  InertiaIdentification id = FitRecord(robot, "the simulated robot of " + robot.path, excitation, fit_options,
                                       sweep_noise, noise_levels, encoder, &exact);
  id.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return id;
}

namespace {
void List(std::ostream& out, const Eigen::Ref<const Eigen::VectorXd>& v) {
  for (Eigen::Index k = 0; k < v.size(); ++k) out << (k ? ", " : "") << v[k];
}
}  // namespace

void WriteInertiaFile(std::ostream& y, const InertiaIdentification& id) {
  y << std::setprecision(8)
    << "# Base inertial parameters identified by `scara-balance identify inertia` on " << id.source
    << "\n# (kg m^2): theta = (I1 + m1 lc1^2 + m2 l1^2 + n1^2 Jr1, I2 + m2 lc2^2, m2 l1 lc2, n2^2 Jr2).\n"
    << "base_parameters: {theta: [";
  List(y, id.fit.theta);
  y << "], theta_std: [";
  List(y, id.fit.theta_std);
  y << "]}   # kg m^2, 1 sigma\nfriction: {coulomb: [";
  List(y, id.fit.coulomb);
  y << "], viscous: [";
  List(y, id.fit.viscous);
  y << "]}   # N m, N m s/rad, fitted with them\nplant_true_theta: [";
  List(y, id.true_theta);
  y << "]   # kg m^2, for comparison\n";
}

void WriteNoiseSweepCsv(std::ostream& c, const InertiaIdentification& id) {
  c << "sensing,noise,theta1,theta2,theta3,theta4,std1,std2,std3,std4,err1,err2,err3,err4\n";
  for (const InertiaIdentification::SweepCase& k : id.noise_sweep) {
    c << k.sensing << "," << k.noise;
    for (int i = 0; i < 4; ++i) c << "," << k.fit.theta[i];
    for (int i = 0; i < 4; ++i) c << "," << k.fit.theta_std[i];
    for (int i = 0; i < 4; ++i) c << "," << (k.fit.theta[i] - id.true_theta[i]) / id.true_theta[i];
    c << "\n";
  }
}

}  // namespace scara
