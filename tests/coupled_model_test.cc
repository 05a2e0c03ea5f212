// The coupled arm + pendulum model: mass matrix, power balance, energy conservation, symmetries, consistency
// with the pendulum-on-pivot model and with the arm's reaction force, the linearisation at upright rest, and
// the ceres::Jet derivatives against finite differences. (The independent MuJoCo cross-check is in
// mujoco_crosscheck_test.cc.)
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "scara/model/arm_kinematics.h"
#include "scara/model/coupled_model.h"
#include "scara/model/pendulum.h"
#include "test_util.h"

namespace scara {
namespace {

const ModelParams& Params() { return testing::DefaultRobot().model; }

Vec2<double> RandomTorque(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return Vec2<double>(40 * u(rng), 20 * u(rng));
}

State<double> Rk4(const CoupledModel& m, const State<double>& x, const Vec2<double>& tau, double h) {
  const State<double> k1 = m.Derivative<double>(x, tau);
  const State<double> k2 = m.Derivative<double>(x + 0.5 * h * k1, tau);
  const State<double> k3 = m.Derivative<double>(x + 0.5 * h * k2, tau);
  const State<double> k4 = m.Derivative<double>(x + h * k3, tau);
  return x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
}

TEST(CoupledModel, MassMatrixIsSymmetricPositiveDefinite) {
  const CoupledModel model(Params());
  std::mt19937 rng(1);
  for (int i = 0; i < 500; ++i) {
    const Mat4<double> M = model.MassMatrix<double>(testing::RandomState(rng, 1.2));
    EXPECT_LT((M - M.transpose()).norm(), 1e-15);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat4<double>>(M).eigenvalues().minCoeff(), 1e-4);
  }
}

TEST(CoupledModel, BlockSolveMatchesADenseSolve) {
  const CoupledModel model(Params());
  std::mt19937 rng(9);
  for (int i = 0; i < 200; ++i) {
    CoupledData<double> d;
    model.Compute<double>(testing::RandomState(rng, 1.2), &d);
    const Vec4<double> b = Vec4<double>::Random();
    const Vec4<double> x = CoupledModel::SolveMassMatrix<double>(d, b);
    EXPECT_LT((d.M * x - b).norm(), 1e-12 * (1 + b.norm() + x.norm()));
    EXPECT_LT((x - d.M.ldlt().solve(b)).norm(), 1e-10 * (1 + x.norm()));
  }
}

TEST(CoupledModel, PowerBalance) {
  // dE/dt = dq . tau_net: checks the velocity and gravity terms against the energy.
  const CoupledModel model(Params());
  std::mt19937 rng(2);
  const double h = 1e-6;
  for (int i = 0; i < 300; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Vec2<double> tau = RandomTorque(rng);
    const State<double> dx = model.Derivative<double>(x, tau);
    const double dE = (model.Energy(x + h * dx) - model.Energy(x - h * dx)) / (2 * h);
    EXPECT_NEAR(dE, x.segment<2>(4).dot(tau), 1e-5 * (1 + std::fabs(dE))) << x.transpose();
  }
}

ModelParams FlippedGravity() {
  // With gravity reversed the upright pendulum hangs stably, so a 2 s run does not leave the projection
  // angles' domain; every term of the model is still exercised.
  ModelParams p = Params();
  p.gravity = -p.gravity;
  return p;
}

TEST(CoupledModel, EnergyIsConservedOverTwoSeconds) {
  const CoupledModel model(FlippedGravity());
  State<double> x;
  x << 0.3, 1.4, 0.35, -0.25, 1.5, -2.0, 0.5, 1.0;
  const double e0 = model.Energy(x);
  double worst = 0, max_tilt = 0;
  for (int k = 0; k < 20000; ++k) {  // 2 s at 0.1 ms
    x = Rk4(model, x, Vec2<double>::Zero(), 1e-4);
    worst = std::max(worst, std::fabs(model.Energy(x) - e0) / std::fabs(e0));
    max_tilt = std::max(max_tilt, x.segment<2>(2).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-8);
  EXPECT_GT(max_tilt, 0.3);  // the pendulum really swings
}

TEST(CoupledModel, EnergyIsConservedWhileTheInvertedPendulumFalls) {
  const CoupledModel model(Params());
  State<double> x;
  x << -0.2, 1.1, 0.02, 0.03, 0.8, -0.5, 0.1, 0.0;
  const double e0 = model.Energy(x);
  double worst = 0;
  int steps = 0;
  while (x.segment<2>(2).cwiseAbs().maxCoeff() < 1.0 && steps < 20000) {
    x = Rk4(model, x, Vec2<double>::Zero(), 1e-4);
    worst = std::max(worst, std::fabs(model.Energy(x) - e0) / std::fabs(e0));
    ++steps;
  }
  EXPECT_GT(steps, 1000);
  EXPECT_LT(worst, 1e-8);
}

TEST(CoupledModel, MirrorSymmetryAboutTheXAxis) {
  // y -> -y: q -> -q, alpha -> -alpha, beta -> beta, tau -> -tau.
  const CoupledModel model(Params());
  const Eigen::Matrix<double, 4, 1> s(-1, -1, -1, 1);
  std::mt19937 rng(3);
  for (int i = 0; i < 200; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Vec2<double> tau = RandomTorque(rng);
    State<double> xm;
    xm << s.cwiseProduct(x.head<4>()), s.cwiseProduct(x.tail<4>());
    const Vec4<double> a = model.Accelerations<double>(x, tau);
    const Vec4<double> am = model.Accelerations<double>(xm, -tau);
    EXPECT_LT((am - s.cwiseProduct(a)).norm(), 1e-10 * (1 + a.norm()));
  }
}

TEST(CoupledModel, RotationalSymmetryAboutJointOne) {
  // Turning everything by phi about z: q1 + phi, tilt turned with it. Joint accelerations are unchanged and
  // the tilt's acceleration turns with the system.
  const CoupledModel model(Params());
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Vec2<double> tau = RandomTorque(rng);
    const double phi = u(rng);
    // Turn u, du by Rz(phi) and convert back to projection angles and rates (via U's pseudo-inverse).
    const TiltKinematics<double> k = ComputeTiltKinematics<double>(x.segment<2>(2), x.segment<2>(6));
    const Eigen::Matrix3d R = Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Vec2<double> th_r = ProjectionAngles<double>(R * k.u);
    const TiltKinematics<double> kr0 = ComputeTiltKinematics<double>(th_r, Vec2<double>::Zero());
    const Vec2<double> dth_r = (kr0.U.transpose() * kr0.U).ldlt().solve(kr0.U.transpose() * (R * k.u_dot));
    State<double> xr = x;
    xr[0] += phi;
    xr.segment<2>(2) = th_r;
    xr.segment<2>(6) = dth_r;
    const Vec4<double> a = model.Accelerations<double>(x, tau);
    const Vec4<double> ar = model.Accelerations<double>(xr, tau);
    EXPECT_LT((ar.head<2>() - a.head<2>()).norm(), 1e-9 * (1 + a.norm()));
    const Vec3<double> udd = k.U * a.tail<2>() + k.u_ddot_bias;
    const TiltKinematics<double> kr = ComputeTiltKinematics<double>(th_r, dth_r);
    const Vec3<double> udd_r = kr.U * ar.tail<2>() + kr.u_ddot_bias;
    EXPECT_LT((udd_r - R * udd).norm(), 1e-8 * (1 + udd.norm()));
  }
}

TEST(CoupledModel, PendulumRowsAreThePendulumOnTheMovingPivot) {
  const CoupledModel model(Params());
  const ModelParams& p = Params();
  std::mt19937 rng(5);
  for (int i = 0; i < 300; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Vec4<double> a = model.Accelerations<double>(x, RandomTorque(rng));
    const Vec2<double> q = x.head<2>(), dq = x.segment<2>(4);
    const Vec2<double> ddp =
        Jacobian<double>(p.arm, q) * a.head<2>() + JacobianDotTimesQdot<double>(p.arm, q, dq);
    const Vec2<double> th_dd =
        PendulumAcceleration<double>(p.pendulum, p.gravity, x.segment<2>(2), x.segment<2>(6), ddp);
    EXPECT_LT((th_dd - a.tail<2>()).norm(), 1e-9 * (1 + th_dd.norm()));
  }
}

TEST(CoupledModel, ArmRowsAreTheArmUnderThePendulumsReaction) {
  // M_arm ddq + V_arm = tau - Jp^T f_h, with f_h the horizontal force the pivot exerts on the pendulum.
  const CoupledModel model(Params());
  const ModelParams& p = Params();
  std::mt19937 rng(6);
  for (int i = 0; i < 300; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Vec2<double> tau = RandomTorque(rng);
    const Vec4<double> a = model.Accelerations<double>(x, tau);
    const Vec2<double> q = x.head<2>(), dq = x.segment<2>(4);
    CoupledData<double> d;
    model.Compute<double>(x, &d);
    const Vec3<double> f = model.PivotForce<double>(d, a);
    const Vec2<double> lhs =
        ArmMassMatrix<double>(p.arm, q) * a.head<2>() + ArmCoriolis<double>(p.arm, q, dq);
    const Vec2<double> rhs = tau - Jacobian<double>(p.arm, q).transpose() * f.head<2>();
    EXPECT_LT((lhs - rhs).norm(), 1e-9 * (1 + tau.norm()));
  }
}

TEST(CoupledModel, NormalForce) {
  const CoupledModel model(Params());
  const PendulumParams& pp = Params().pendulum;
  State<double> x = State<double>::Zero();
  x[1] = 1.2;
  CoupledData<double> d;
  model.Compute<double>(x, &d);
  const Vec4<double> a = CoupledModel::Accelerations<double>(d, Vec2<double>::Zero());
  EXPECT_TRUE(a.isZero(1e-14));  // upright at rest is an equilibrium
  EXPECT_NEAR(model.PivotForce<double>(d, a).z(), pp.mass * Params().gravity, 1e-12);
  EXPECT_NEAR(model.NormalForce<double>(d, a), pp.mass * Params().gravity, 1e-12);
  std::mt19937 rng(8);
  for (int i = 0; i < 100; ++i) {
    const State<double> xr = testing::RandomState(rng);
    model.Compute<double>(xr, &d);
    const Vec4<double> ar = CoupledModel::Accelerations<double>(d, RandomTorque(rng));
    EXPECT_NEAR(model.NormalForce<double>(d, ar), model.PivotForce<double>(d, ar).z(), 1e-12);
  }
  // A fast swing pulls the pendulum out of the notch: m (g + c u_ddot_z) < 0.
  x[7] = 12.0;
  x[3] = 0.2;
  model.Compute<double>(x, &d);
  EXPECT_LT(model.NormalForce<double>(d, CoupledModel::Accelerations<double>(d, Vec2<double>::Zero())), 0.0);
}

TEST(CoupledModel, LinearisationAtUprightRestDecouplesIntoTheTwoPlanes) {
  // At rest and upright, d(theta_ddot)/d(theta) = (m c g / J) I and the pendulum sees the pivot acceleration
  // as in eq. 15: alpha_ddot = a alpha - b y_ddot, beta_ddot = a beta - b x_ddot.
  const CoupledModel model(Params());
  const ModelParams& p = Params();
  const PlanarLinearModel lin = PlanarPendulumModel(p.pendulum, p.gravity);
  for (double q2 : {0.8, 1.5, -1.2}) {
    const Vec2<double> q(0.4, q2);
    State<AutoDiff> x;
    for (int i = 0; i < 8; ++i) x[i] = AutoDiff(i == 0 ? q[0] : (i == 1 ? q[1] : 0.0), i);
    const Vec2<AutoDiff> tau(AutoDiff(0.0, 8), AutoDiff(0.0, 9));
    const Vec4<AutoDiff> a = model.Accelerations<AutoDiff>(x, tau);
    // d/d(tilt): diagonal gravity stiffness of the pendulum rows, plus the arm's response to the tilt.
    Mat2<double> dq_dd_dtau, dth_dd_dth, dth_dd_dtau, dq_dd_dth;
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 2; ++c) {
        dq_dd_dtau(r, c) = a[r].v[8 + c];
        dq_dd_dth(r, c) = a[r].v[2 + c];
        dth_dd_dth(r, c) = a[2 + r].v[2 + c];
        dth_dd_dtau(r, c) = a[2 + r].v[8 + c];
      }
    }
    // The pivot acceleration the torques produce, and what the planar models predict for the tilt.
    const Mat2<double> Jp = Jacobian<double>(p.arm, q);
    Mat2<double> swap;  // (alpha, beta) respond to (y_ddot, x_ddot)
    swap << 0, 1, 1, 0;
    EXPECT_LT((dth_dd_dtau - lin.B(1) * swap * Jp * dq_dd_dtau).norm(), 1e-10);
    EXPECT_LT(
        (dth_dd_dth - (lin.A(1, 0) * Mat2<double>::Identity() + lin.B(1) * swap * Jp * dq_dd_dth)).norm(),
        1e-10);
    // No dependence on the rates at rest (the velocity terms are quadratic).
    for (int r = 0; r < 4; ++r)
      for (int c = 4; c < 8; ++c) EXPECT_NEAR(a[r].v[c], 0.0, 1e-12);
  }
}

TEST(CoupledModel, JetDerivativesMatchFiniteDifferences) {
  const CoupledModel model(Params());
  std::mt19937 rng(7);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const State<double> x0 = testing::RandomState(rng);
    const Vec2<double> tau0 = RandomTorque(rng);
    State<AutoDiff> x;
    for (int i = 0; i < 8; ++i) x[i] = AutoDiff(x0[i], i);
    const Vec2<AutoDiff> tau(AutoDiff(tau0[0], 8), AutoDiff(tau0[1], 9));
    const State<AutoDiff> dx = model.Derivative<AutoDiff>(x, tau);
    for (int c = 0; c < 10; ++c) {
      State<double> xp = x0, xm = x0;
      Vec2<double> tp = tau0, tm = tau0;
      if (c < 8) {
        xp[c] += h;
        xm[c] -= h;
      } else {
        tp[c - 8] += h;
        tm[c - 8] -= h;
      }
      const State<double> fd =
          (model.Derivative<double>(xp, tp) - model.Derivative<double>(xm, tm)) / (2 * h);
      for (int r = 0; r < 8; ++r) {
        EXPECT_NEAR(dx[r].v[c], fd[r], 1e-5 * (1 + std::fabs(fd[r]))) << "d f" << r << " / d z" << c;
      }
    }
    const State<double> value = dx.unaryExpr([](const AutoDiff& j) { return j.a; });
    const State<double> plain = model.Derivative<double>(x0, tau0);
    EXPECT_LT((value - plain).norm(), 1e-13 * (1 + plain.norm()));
  }
}

}  // namespace
}  // namespace scara
