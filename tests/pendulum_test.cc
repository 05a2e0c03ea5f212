// The pendulum: the projection-angle parametrisation and its derivatives, the frame rotation of the tilt,
// the full nonlinear pendulum on a moving pivot against the exact planar pendulum, its linearisation at
// upright rest (eq. 15) and the small-angle agreement of the full and planar models.
#include <gtest/gtest.h>

#include <random>

#include "scara/model/pendulum.h"
#include "test_util.h"

namespace scara {
namespace {

const PendulumParams& Pend() { return testing::DefaultRobot().model.pendulum; }
double g() { return testing::DefaultRobot().model.gravity; }

TEST(Pendulum, TiltDirectionMatchesTheProjectionAngles) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.3, 1.3);
  for (int i = 0; i < 1000; ++i) {
    const Vec2<double> th(u(rng), u(rng));
    const Vec3<double> d = TiltDirection<double>(th);
    EXPECT_NEAR(d.norm(), 1.0, 1e-15);
    EXPECT_GT(d.z(), 0.0);
    EXPECT_NEAR(std::atan2(d.y(), d.z()), th[0], 1e-14);  // alpha: yz-plane
    EXPECT_NEAR(std::atan2(d.x(), d.z()), th[1], 1e-14);  // beta: xz-plane
    EXPECT_LT((ProjectionAngles<double>(d) - th).norm(), 1e-14);
  }
}

TEST(Pendulum, TiltKinematicsMatchFiniteDifferences) {
  std::mt19937 rng(2);
  const double h = 1e-5;
  for (int i = 0; i < 300; ++i) {
    const State<double> x = testing::RandomState(rng, 1.0, 3.0);
    const Vec2<double> th = x.segment<2>(2), dth = x.segment<2>(6);
    const TiltKinematics<double> k = ComputeTiltKinematics<double>(th, dth);
    EXPECT_LT((k.u - TiltDirection<double>(th)).norm(), 1e-15);
    Eigen::Matrix<double, 3, 2> fd;
    for (int c = 0; c < 2; ++c) {
      const Vec2<double> e = h * Vec2<double>::Unit(c);
      fd.col(c) = (TiltDirection<double>(th + e) - TiltDirection<double>(th - e)) / (2 * h);
    }
    EXPECT_LT((k.U - fd).norm(), 1e-8);
    EXPECT_LT((k.u_dot - k.U * dth).norm(), 1e-14);
    // theta(t) = th + dth t has no acceleration: u_ddot is the bias alone.
    const Vec3<double> udd = (TiltDirection<double>(th + h * dth) - 2 * TiltDirection<double>(th) +
                              TiltDirection<double>(th - h * dth)) /
                             (h * h);
    EXPECT_LT((k.u_ddot_bias - udd).norm(), 2e-4 * (1 + udd.norm())) << "theta " << th.transpose();
  }
}

TEST(Pendulum, RotationIntoTheEndEffectorFrame) {
  // A tilt toward world +x (beta > 0), seen from a frame turned by +90 deg, leans toward that frame's -y.
  const Vec2<double> th_W(0.0, 0.1);
  const Vec2<double> th_E = RotateProjectionAngles<double>(th_W, M_PI / 2);
  EXPECT_NEAR(th_E[0], -0.1, 1e-15);
  EXPECT_NEAR(th_E[1], 0.0, 1e-15);
  // Turning back recovers the world angles, for any tilt and yaw.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const Vec2<double> th(u(rng), u(rng));
    const double yaw = 3 * u(rng);
    const Vec2<double> back = RotateProjectionAngles<double>(RotateProjectionAngles<double>(th, yaw), -yaw);
    EXPECT_LT((back - th).norm(), 1e-13);
    // The total tilt angle (angle between u and z) does not depend on the frame.
    EXPECT_NEAR(TiltDirection<double>(th).z(),
                TiltDirection<double>(RotateProjectionAngles<double>(th, yaw)).z(), 1e-14);
  }
}

TEST(Pendulum, FullModelInOnePlaneIsTheExactPlanarPendulum) {
  // With alpha = dalpha = 0 and the pivot accelerating along x, the motion stays in the xz-plane and the full
  // model must equal the 1-dof pendulum beta_ddot = (m c / J)(g sin beta - x_ddot cos beta), at any angle.
  for (double beta : {-1.2, -0.5, 0.0, 0.3, 1.0}) {
    for (double dbeta : {-3.0, 0.0, 2.0}) {
      for (double xdd : {-4.0, 0.0, 7.0}) {
        const Vec2<double> acc = PendulumAcceleration<double>(Pend(), g(), Vec2<double>(0, beta),
                                                              Vec2<double>(0, dbeta), Vec2<double>(xdd, 0));
        EXPECT_NEAR(acc[0], 0.0, 1e-12);
        EXPECT_NEAR(acc[1], PlanarPendulumAcceleration<double>(Pend(), g(), beta, xdd), 1e-11);
        // The same in the yz-plane with alpha.
        const Vec2<double> acc2 = PendulumAcceleration<double>(Pend(), g(), Vec2<double>(beta, 0),
                                                               Vec2<double>(dbeta, 0), Vec2<double>(0, xdd));
        EXPECT_NEAR(acc2[1], 0.0, 1e-12);
        EXPECT_NEAR(acc2[0], PlanarPendulumAcceleration<double>(Pend(), g(), beta, xdd), 1e-11);
      }
    }
  }
}

TEST(Pendulum, LinearisationAtUprightRestIsEquation15) {
  // Differentiate the full model with ceres::Jet at theta = dtheta = 0 with respect to (alpha, beta,
  // dalpha, dbeta, x_ddot, y_ddot).
  using J6 = ceres::Jet<double, 6>;
  const Vec2<J6> th(J6(0, 0), J6(0, 1)), dth(J6(0, 2), J6(0, 3)), ddp(J6(0, 4), J6(0, 5));
  const Vec2<J6> acc = PendulumAcceleration<J6>(Pend(), g(), th, dth, ddp);
  const PlanarLinearModel lin = PlanarPendulumModel(Pend(), g());
  // yz-plane: X = (alpha, dalpha, y, dy), input y_ddot -> row alpha_ddot: d/dalpha, d/ddalpha, d/dy_ddot.
  EXPECT_NEAR(acc[0].v[0], lin.A(1, 0), 1e-12);
  EXPECT_NEAR(acc[0].v[2], lin.A(1, 1), 1e-12);
  EXPECT_NEAR(acc[0].v[5], lin.B(1), 1e-12);
  // ... and no coupling to the other plane.
  EXPECT_NEAR(acc[0].v[1], 0, 1e-12);
  EXPECT_NEAR(acc[0].v[3], 0, 1e-12);
  EXPECT_NEAR(acc[0].v[4], 0, 1e-12);
  // xz-plane: X = (beta, dbeta, x, dx), input x_ddot.
  EXPECT_NEAR(acc[1].v[1], lin.A(1, 0), 1e-12);
  EXPECT_NEAR(acc[1].v[3], lin.A(1, 1), 1e-12);
  EXPECT_NEAR(acc[1].v[4], lin.B(1), 1e-12);
  EXPECT_NEAR(acc[1].v[0], 0, 1e-12);
  EXPECT_NEAR(acc[1].v[5], 0, 1e-12);
  // The values themselves: m c g / J and -m c / J; for a uniform rod, 3 g / (2 l) and -3 / (2 l).
  const PendulumParams& p = Pend();
  EXPECT_NEAR(lin.A(1, 0), p.mass * p.com * g() / p.inertia, 1e-12);
  EXPECT_NEAR(lin.A(1, 0), 3 * g() / (2 * p.length), 1e-9);  // the default pendulum is a uniform rod
  EXPECT_NEAR(lin.B(1), -3 / (2 * p.length), 1e-9);
  EXPECT_EQ(lin.A(0, 1), 1);
  EXPECT_EQ(lin.A(2, 3), 1);
  EXPECT_EQ(lin.B(3), 1);
}

TEST(Pendulum, FullAndPlanarModelsAgreeForSmallAngles) {
  // Both planes tilted at once: the full model's coupling is second order in the angles and rates, so the
  // relative difference to the two uncoupled planar pendulums falls like eps^2.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double eps : {0.1, 0.01, 0.001}) {
    double worst = 0;
    for (int i = 0; i < 200; ++i) {
      const Vec2<double> th(eps * u(rng), eps * u(rng)), dth(5 * eps * u(rng), 5 * eps * u(rng));
      const Vec2<double> ddp(eps * g() * u(rng), eps * g() * u(rng));  // small, as in balancing
      const Vec2<double> full = PendulumAcceleration<double>(Pend(), g(), th, dth, ddp);
      const Vec2<double> planar(PlanarPendulumAcceleration<double>(Pend(), g(), th[0], ddp[1]),
                                PlanarPendulumAcceleration<double>(Pend(), g(), th[1], ddp[0]));
      worst =
          std::max(worst, (full - planar).norm() / (eps * g() * Pend().mass * Pend().com / Pend().inertia));
    }
    EXPECT_LT(worst, 30 * eps * eps) << "eps " << eps;
  }
}

}  // namespace
}  // namespace scara
