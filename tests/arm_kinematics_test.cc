// SCARA kinematics: FK/IK round trip over the workspace, the Jacobian and Jdot*dq against finite
// differences, and the inverse acceleration kinematics (eq. 11) against finite differences of the FK.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "scara/common/error.h"
#include "scara/model/arm_kinematics.h"
#include "test_util.h"

namespace scara {
namespace {

const ArmParams& Arm() { return testing::DefaultRobot().model.arm; }

TEST(ArmKinematics, ForwardKinematicsKnownPoses) {
  const ArmParams& a = Arm();
  const double l1 = a.link[0].length, l2 = a.link[1].length;
  EXPECT_TRUE(ForwardKinematics<double>(a, Vec2<double>(0, 0)).isApprox(Vec2<double>(l1 + l2, 0)));
  const Vec2<double> up = ForwardKinematics<double>(a, Vec2<double>(M_PI / 2, 0));
  EXPECT_NEAR(up.x(), 0.0, 1e-15);
  EXPECT_NEAR(up.y(), l1 + l2, 1e-15);
  const Vec2<double> p = ForwardKinematics<double>(a, Vec2<double>(0, M_PI / 2));
  EXPECT_NEAR(p.x(), l1, 1e-15);
  EXPECT_NEAR(p.y(), l2, 1e-15);
}

TEST(ArmKinematics, InverseKinematicsRoundTripOverTheWorkspace) {
  const ArmParams& a = Arm();
  const double l1 = a.link[0].length, l2 = a.link[1].length;
  int checked = 0;
  for (double r = std::fabs(l1 - l2) + 1e-3; r < l1 + l2 - 1e-3; r += 0.01) {
    for (double phi = -M_PI; phi < M_PI; phi += 0.05) {
      const Eigen::Vector2d p(r * std::cos(phi), r * std::sin(phi));
      for (Elbow e : {Elbow::kPositive, Elbow::kNegative}) {
        const Eigen::Vector2d q = InverseKinematics(a, p, e);
        EXPECT_LT((ForwardKinematics<double>(a, q) - p).norm(), 1e-12) << "r=" << r << " phi=" << phi;
        EXPECT_EQ(q[1] > 0, e == Elbow::kPositive);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 5000);
  // And from joint space: q -> FK -> IK (same elbow) gives q back.
  std::mt19937 rng(3);
  for (int i = 0; i < 1000; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Eigen::Vector2d q = x.head<2>();
    const Eigen::Vector2d back =
        InverseKinematics(a, ForwardKinematics<double>(a, q), q[1] > 0 ? Elbow::kPositive : Elbow::kNegative);
    EXPECT_LT(std::fabs(std::remainder(back[0] - q[0], 2 * M_PI)), 1e-9);
    EXPECT_NEAR(back[1], q[1], 1e-9);
  }
}

TEST(ArmKinematics, InverseKinematicsOutsideTheReachIsAnError) {
  const ArmParams& a = Arm();
  EXPECT_THROW(InverseKinematics(a, Eigen::Vector2d(0.81, 0.0), Elbow::kPositive), Error);
  EXPECT_THROW(InverseKinematics(a, Eigen::Vector2d(0.05, 0.0), Elbow::kPositive), Error);
  try {
    InverseKinematics(a, Eigen::Vector2d(1.0, 0.0), Elbow::kPositive);
    ADD_FAILURE() << "no error outside the reach";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("outside the reach"), std::string::npos) << e.what();
  }
}

TEST(ArmKinematics, JacobianMatchesFiniteDifferences) {
  const ArmParams& a = Arm();
  std::mt19937 rng(4);
  const double h = 1e-6;
  for (int i = 0; i < 200; ++i) {
    const Vec2<double> q = testing::RandomState(rng).head<2>();
    Mat2<double> fd;
    for (int k = 0; k < 2; ++k) {
      const Vec2<double> dq = h * Vec2<double>::Unit(k);
      fd.col(k) = (ForwardKinematics<double>(a, q + dq) - ForwardKinematics<double>(a, q - dq)) / (2 * h);
    }
    EXPECT_LT((Jacobian<double>(a, q) - fd).norm(), 1e-8);
  }
}

TEST(ArmKinematics, JacobianDotTimesQdotMatchesFiniteDifferences) {
  const ArmParams& a = Arm();
  std::mt19937 rng(5);
  const double h = 1e-5;
  for (int i = 0; i < 200; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Vec2<double> q = x.head<2>(), dq = x.segment<2>(4);
    // Along q(t) = q + dq t: d^2/dt^2 p(q(t)) = Jdot dq (no ddq term).
    const Vec2<double> fd = (ForwardKinematics<double>(a, q + h * dq) - 2 * ForwardKinematics<double>(a, q) +
                             ForwardKinematics<double>(a, q - h * dq)) /
                            (h * h);
    EXPECT_LT((JacobianDotTimesQdot<double>(a, q, dq) - fd).norm(), 1e-4 * (1 + fd.norm()));
  }
}

TEST(ArmKinematics, InverseAccelerationKinematicsReproducesThePivotAcceleration) {
  const ArmParams& a = Arm();
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  const double h = 1e-4;
  for (int i = 0; i < 200; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Vec2<double> q = x.head<2>(), dq = x.segment<2>(4);
    const Vec2<double> ddp(u(rng), u(rng));
    const Vec2<double> ddq = InverseAccelerationKinematics<double>(a, q, dq, ddp);
    // The pivot path of q(t) = q + dq t + ddq t^2 / 2, differentiated twice by central differences.
    auto p = [&](double t) {
      return ForwardKinematics<double>(a, Vec2<double>(q + dq * t + 0.5 * ddq * t * t));
    };
    const Vec2<double> fd = (p(h) - 2 * p(0) + p(-h)) / (h * h);
    EXPECT_LT((fd - ddp).norm(), 1e-5 * (1 + ddp.norm() + ddq.norm())) << "state " << x.transpose();
  }
}

TEST(ArmKinematics, InverseAccelerationKinematicsAtTheSingularityIsAnError) {
  EXPECT_THROW(InverseAccelerationKinematics<double>(Arm(), Vec2<double>(0.3, 0.0), Vec2<double>(0, 0),
                                                     Vec2<double>(1, 0)),
               Error);
}

TEST(ArmKinematics, JetDerivativeOfForwardKinematicsIsTheJacobian) {
  const ArmParams& a = Arm();
  const Vec2<double> q(0.4, -1.1);
  Vec2<AutoDiff> qj(AutoDiff(q[0], 0), AutoDiff(q[1], 1));
  const Vec2<AutoDiff> p = ForwardKinematics<AutoDiff>(a, qj);
  const Mat2<double> J = Jacobian<double>(a, q);
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) EXPECT_NEAR(p[r].v[c], J(r, c), 1e-14);
  }
}

TEST(ArmKinematics, JetDerivativeOfInverseKinematicsIsTheInverseJacobian) {
  const ArmParams& a = Arm();
  const Vec2<double> q(0.4, 1.1);
  const Vec2<double> p = ForwardKinematics<double>(a, q);
  const Vec2<AutoDiff> pj(AutoDiff(p[0], 0), AutoDiff(p[1], 1));
  const Vec2<AutoDiff> qj = InverseKinematics<AutoDiff>(a, pj, Elbow::kPositive);
  const Mat2<double> Jinv = Jacobian<double>(a, q).inverse();
  for (int r = 0; r < 2; ++r) {
    EXPECT_NEAR(qj[r].a, q[r], 1e-12);
    for (int c = 0; c < 2; ++c) EXPECT_NEAR(qj[r].v[c], Jinv(r, c), 1e-9);
  }
}

}  // namespace
}  // namespace scara
