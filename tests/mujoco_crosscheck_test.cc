// Cross-check of scara::CoupledModel against MuJoCo, an independent rigid-body engine.
//
// The MuJoCo model is built here (MJCF text) from the same parameters, config/scara.yaml:
//   link1  hinge about z at the origin, COM at (lc1, 0, 0), izz = I1, armature = n1^2 Jr1
//   link2  hinge about z at (l1, 0, 0) of link 1, COM at (lc2, 0, 0), izz = I2, armature = n2^2 Jr2
//   pend   at (l2, 0, 0) of link 2 (the pivot, z = 0), COM at (0, 0, c) of its own frame, transverse
//          inertia about the COM J - m c^2, some axial inertia; attached either by a ball joint or by a
//          gimbal of three hinges (z, x, y). Every test runs with both.
// MuJoCo's generalised coordinates differ from ours (the ball's quaternion is relative to link 2, which is
// turned by q1 + q2 about z, and its angular velocity is in the pendulum's frame), so only physical
// quantities are compared, read from MuJoCo's own kinematics: the joint angles and accelerations, the tip
// direction u (world frame) and its derivatives, the pivot force, the energies and the mass matrix.
//
// Why the inertias our model does not have are irrelevant in MuJoCo (and checked below by varying them):
// the links' ixx, iyy never enter because the links only turn about z; the pendulum is axisymmetric and the
// pivot force and gravity exert no torque about its axis through the COM, so Euler's equation keeps the
// axial spin u . omega constant; started at zero it stays zero, and the axial inertia then multiplies
// nothing. That is exactly our model's "no inertia about its own axis" with attitude u alone.
#include <mujoco/mujoco.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "scara/model/arm_kinematics.h"
#include "scara/model/coupled_model.h"
#include "scara/model/pendulum.h"
#include "scara/params/params.h"

namespace scara {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kTimestep = 1e-4;  // s, both integrators (the plant's substep)

// Inertias our model does not have; any positive values must give the same motion.
struct ExtraInertias {
  double link_ixx_iyy_scale = 1.0;  // links' ixx = iyy = scale * I_i (the triangle inequality needs >= 0.5)
  double pendulum_axial = 1e-4;     // kg m^2, pendulum about its own axis (J = 0.0196 kg m^2)
};

// How the pendulum hangs on link 2 in MuJoCo.
enum class Attachment {
  kBall,    // a ball joint: quaternion relative to link 2, angular velocity in the pendulum's frame
  kGimbal,  // three hinges z, x, y (set up with the z hinge undoing q1 + q2); scalar coordinates only
};

struct MjcfSpec {
  bool with_rotor = true;  // armature = n^2 Jr, else 0 (for RotorInertia::kExcluded)
  Attachment attachment = Attachment::kBall;
  ExtraInertias extra;
};

// The gimbal's two intermediate bodies (rings) sit at the pivot; MuJoCo wants a positive mass and inertia
// for every moving body. 1e-14 kg and kg m^2 next to the 0.12 kg pendulum and the 12 kg arm is far below any
// tolerance here. The rings do exert a torque about the pendulum's axis, of relative size ~ ring inertia /
// axial inertia (1e-10 with the default axial inertia), which is why that one is not tiny.
constexpr double kGimbalBodyMass = 1e-14;

std::string BuildMjcf(const ModelParams& p, const MjcfSpec& spec) {
  const LinkParams& a = p.arm.link[0];
  const LinkParams& b = p.arm.link[1];
  const PendulumParams& pd = p.pendulum;
  const ExtraInertias& extra = spec.extra;
  const Eigen::Vector2d armature =
      spec.with_rotor ? p.arm.ReflectedRotorInertia() : Eigen::Vector2d::Zero().eval();
  const double transverse_about_com = pd.inertia - pd.mass * pd.com * pd.com;
  std::ostringstream pend;  // the pendulum's own inertial element
  pend << std::setprecision(17) << "<inertial pos=\"0 0 " << pd.com << "\" mass=\"" << pd.mass
       << "\" diaginertia=\"" << transverse_about_com << " " << transverse_about_com << " "
       << extra.pendulum_axial << "\"/>";
  std::ostringstream s;
  s << std::setprecision(17);
  s << "<mujoco model=\"scara_balance_crosscheck\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
    << "  <option timestep=\"" << kTimestep << "\" gravity=\"0 0 " << -p.gravity << "\" integrator=\"RK4\">\n"
    << "    <flag contact=\"disable\" constraint=\"disable\" energy=\"enable\"/>\n"
    << "  </option>\n"
    << "  <default><joint limited=\"false\" damping=\"0\" frictionloss=\"0\" stiffness=\"0\"/></default>\n"
    << "  <worldbody>\n"
    << "    <body name=\"link1\" pos=\"0 0 0\">\n"
    << "      <joint name=\"j1\" type=\"hinge\" axis=\"0 0 1\" armature=\"" << armature[0] << "\"/>\n"
    << "      <inertial pos=\"" << a.com << " 0 0\" mass=\"" << a.mass << "\" diaginertia=\""
    << extra.link_ixx_iyy_scale * a.inertia << " " << extra.link_ixx_iyy_scale * a.inertia << " " << a.inertia
    << "\"/>\n"
    << "      <body name=\"link2\" pos=\"" << a.length << " 0 0\">\n"
    << "        <joint name=\"j2\" type=\"hinge\" axis=\"0 0 1\" armature=\"" << armature[1] << "\"/>\n"
    << "        <inertial pos=\"" << b.com << " 0 0\" mass=\"" << b.mass << "\" diaginertia=\""
    << extra.link_ixx_iyy_scale * b.inertia << " " << extra.link_ixx_iyy_scale * b.inertia << " " << b.inertia
    << "\"/>\n";
  if (spec.attachment == Attachment::kBall) {
    s << "        <body name=\"pendulum\" pos=\"" << b.length << " 0 0\">\n"
      << "          <joint name=\"p0\" type=\"ball\"/>\n"
      << "          " << pend.str() << "\n"
      << "        </body>\n";
  } else {
    std::ostringstream t;
    t << "<inertial pos=\"0 0 0\" mass=\"" << kGimbalBodyMass << "\" diaginertia=\"" << kGimbalBodyMass << " "
      << kGimbalBodyMass << " " << kGimbalBodyMass << "\"/>";
    const std::string tiny = t.str();
    s << "        <body name=\"gimbal_z\" pos=\"" << b.length << " 0 0\">\n"
      << "          <joint name=\"p0\" type=\"hinge\" axis=\"0 0 1\"/>\n"
      << "          " << tiny << "\n"
      << "          <body name=\"gimbal_x\">\n"
      << "            <joint name=\"p1\" type=\"hinge\" axis=\"1 0 0\"/>\n"
      << "            " << tiny << "\n"
      << "            <body name=\"pendulum\">\n"
      << "              <joint name=\"p2\" type=\"hinge\" axis=\"0 1 0\"/>\n"
      << "              " << pend.str() << "\n"
      << "            </body>\n"
      << "          </body>\n"
      << "        </body>\n";
  }
  s << "      </body>\n"
    << "    </body>\n"
    << "  </worldbody>\n"
    << "</mujoco>\n";
  return s.str();
}

// What MuJoCo says about the physical quantities we compare (all read from MuJoCo's own kinematics).
struct MjSnapshot {
  Eigen::Vector2d q, dq, ddq;
  Vector3d u, u_dot, u_ddot;  // tip direction and its derivatives, world frame
  Vector3d omega, omega_dot;  // pendulum angular velocity and acceleration, world frame
  Vector3d pivot_force;       // force of link 2 on the pendulum, world frame, N
  double kinetic = 0;         // J
  double potential = 0;       // J
};

// One MuJoCo model + data, loaded from an MJCF string through the virtual file system.
class MujocoArm {
 public:
  explicit MujocoArm(const ModelParams& p, const MjcfSpec& spec = {}) : attachment_(spec.attachment) {
    const std::string xml = BuildMjcf(p, spec);
    auto vfs = std::make_unique<mjVFS>();  // ~2 MB, keep it off the stack
    mj_defaultVFS(vfs.get());
    const char* kName = "crosscheck.xml";
    const int index = mj_makeEmptyFileVFS(vfs.get(), kName, static_cast<int>(xml.size())) == 0
                          ? mj_findFileVFS(vfs.get(), kName)
                          : -1;
    if (index < 0) {
      ADD_FAILURE() << "could not put the MJCF into MuJoCo's virtual file system";
      return;
    }
    std::memcpy(vfs->filedata[index], xml.data(), xml.size());
    char error[1000] = "";
    m_ = mj_loadXML(kName, vfs.get(), error, sizeof(error));
    mj_deleteVFS(vfs.get());
    if (m_ == nullptr) {
      ADD_FAILURE() << "MuJoCo rejected the model: " << error << "\n" << xml;
      return;
    }
    d_ = mj_makeData(m_);
    pend_ = mj_name2id(m_, mjOBJ_BODY, "pendulum");
    const int j1 = mj_name2id(m_, mjOBJ_JOINT, "j1"), j2 = mj_name2id(m_, mjOBJ_JOINT, "j2");
    const int p0 = mj_name2id(m_, mjOBJ_JOINT, "p0");
    qpos_ = {m_->jnt_qposadr[j1], m_->jnt_qposadr[j2], m_->jnt_qposadr[p0]};
    dof_ = {m_->jnt_dofadr[j1], m_->jnt_dofadr[j2], m_->jnt_dofadr[p0]};
    // The pendulum's coordinates must be contiguous (ball: 4 qpos, 3 dof; gimbal: three hinges in order).
    EXPECT_EQ(m_->nv, 5);
    EXPECT_EQ(m_->nq, attachment_ == Attachment::kBall ? 6 : 5);
    if (attachment_ == Attachment::kGimbal) {
      EXPECT_EQ(m_->jnt_dofadr[mj_name2id(m_, mjOBJ_JOINT, "p1")], dof_[2] + 1);
      EXPECT_EQ(m_->jnt_dofadr[mj_name2id(m_, mjOBJ_JOINT, "p2")], dof_[2] + 2);
    }
  }
  ~MujocoArm() {
    if (d_ != nullptr) mj_deleteData(d_);
    if (m_ != nullptr) mj_deleteModel(m_);
  }
  MujocoArm(const MujocoArm&) = delete;
  MujocoArm& operator=(const MujocoArm&) = delete;

  bool ok() const { return m_ != nullptr && d_ != nullptr; }
  int nv() const { return m_->nv; }

  // Our state -> MuJoCo's. Ball: the pendulum's world attitude is the shortest rotation taking e_z to u (any
  // rotation about u would do, the body is axisymmetric), held relative to link 2 (turned by q1 + q2).
  // Gimbal: the z hinge undoes q1 + q2, then u = Rx(a) Ry(b) e_z = (sin b, -sin a cos b, cos a cos b), so
  // a = -alpha and b = asin(u_x). The world angular velocity is u x u_dot in both cases (no axial spin).
  void SetState(const State<double>& x, const Eigen::Vector2d& tau) {
    mj_resetData(m_, d_);
    const Vector3d u = TiltDirection<double>(x.segment<2>(2));
    d_->qpos[qpos_[0]] = x[0];
    d_->qpos[qpos_[1]] = x[1];
    double* qp = d_->qpos + qpos_[2];
    if (attachment_ == Attachment::kBall) {
      const Quaterniond q_world = Quaterniond::FromTwoVectors(Vector3d::UnitZ(), u);
      const Quaterniond q_link2(Eigen::AngleAxisd(x[0] + x[1], Vector3d::UnitZ()));
      const Quaterniond q_ball = (q_link2.conjugate() * q_world).normalized();
      qp[0] = q_ball.w();
      qp[1] = q_ball.x();
      qp[2] = q_ball.y();
      qp[3] = q_ball.z();
    } else {
      qp[0] = -(x[0] + x[1]);
      qp[1] = -x[2];
      qp[2] = std::asin(u.x());
    }
    const Eigen::VectorXd v = VelocityMap(x, x.tail<4>());
    for (int i = 0; i < m_->nv; ++i) d_->qvel[i] = v[i];
    SetTorque(tau);
  }

  // MuJoCo's qvel for our dQ at the positions of x (as set by SetState): linear in dQ.
  Eigen::VectorXd VelocityMap(const State<double>& x, const Vec4<double>& dQ) const {
    const TiltKinematics<double> k = ComputeTiltKinematics<double>(x.segment<2>(2), dQ.tail<2>());
    const Vector3d omega = k.u.cross(k.u_dot);  // world frame, perpendicular to u
    const double yaw_rate = dQ[0] + dQ[1];
    Vector3d w;  // the pendulum joint's dofs
    if (attachment_ == Attachment::kBall) {
      const Quaterniond q_world = Quaterniond::FromTwoVectors(Vector3d::UnitZ(), k.u);
      w = q_world.toRotationMatrix().transpose() * (omega - yaw_rate * Vector3d::UnitZ());
    } else {
      // omega = (yaw_rate + dgz) e_z + dgx e_x + dgy Rx(gx) e_y, with gx = -alpha.
      const double gx = -x[2];
      Matrix3d A;
      A.col(0) = Vector3d::UnitZ();
      A.col(1) = Vector3d::UnitX();
      A.col(2) = Vector3d(0, std::cos(gx), std::sin(gx));
      w = A.partialPivLu().solve(omega);
      w[0] -= yaw_rate;
    }
    Eigen::VectorXd v = Eigen::VectorXd::Zero(m_->nv);
    v[dof_[0]] = dQ[0];
    v[dof_[1]] = dQ[1];
    for (int i = 0; i < 3; ++i) v[dof_[2] + i] = w[i];
    return v;
  }

  void SetTorque(const Eigen::Vector2d& tau) {
    mju_zero(d_->qfrc_applied, m_->nv);
    d_->qfrc_applied[dof_[0]] = tau[0];
    d_->qfrc_applied[dof_[1]] = tau[1];
  }

  void Step() { mj_step(m_, d_); }

  // Runs MuJoCo's forward dynamics at the current state and reads everything we compare.
  MjSnapshot Forward() {
    mj_forward(m_, d_);
    mj_rnePostConstraint(m_, d_);  // body accelerations (cacc) and interaction forces (cfrc_int)
    MjSnapshot s;
    s.q = {d_->qpos[qpos_[0]], d_->qpos[qpos_[1]]};
    s.dq = {d_->qvel[dof_[0]], d_->qvel[dof_[1]]};
    s.ddq = {d_->qacc[dof_[0]], d_->qacc[dof_[1]]};
    Matrix3d R;  // xmat is row major
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) R(i, j) = d_->xmat[9 * pend_ + 3 * i + j];
    s.u = R.col(2);
    // 6D (angular, linear) at the body's COM, world orientation; only the angular parts are used, which do
    // not depend on the reference point (the linear acceleration would also carry MuJoCo's gravity offset).
    mjtNum vel[6], acc[6];
    mj_objectVelocity(m_, d_, mjOBJ_BODY, pend_, vel, 0);
    mj_objectAcceleration(m_, d_, mjOBJ_BODY, pend_, acc, 0);
    s.omega = Vector3d(vel[0], vel[1], vel[2]);
    s.omega_dot = Vector3d(acc[0], acc[1], acc[2]);
    s.u_dot = s.omega.cross(s.u);
    s.u_ddot = s.omega_dot.cross(s.u) + s.omega.cross(s.omega.cross(s.u));
    // cfrc_int = (torque, force) the parent exerts on the body, com-based; the force needs no shifting.
    s.pivot_force = Vector3d(d_->cfrc_int + 6 * pend_ + 3);
    s.potential = d_->energy[0];
    s.kinetic = d_->energy[1];
    return s;
  }

  // The full MuJoCo mass matrix (nv x nv, armature included) at the state last given to Forward().
  Eigen::MatrixXd FullMassMatrix() const {
    std::vector<mjtNum> dense(m_->nv * m_->nv);
    mj_fullM(m_, dense.data(), d_->qM);
    Eigen::MatrixXd M(m_->nv, m_->nv);
    for (int i = 0; i < m_->nv; ++i)
      for (int j = 0; j < m_->nv; ++j) M(i, j) = dense[i * m_->nv + j];
    return M;
  }

 private:
  Attachment attachment_;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  int pend_ = -1;
  std::array<int, 3> qpos_{}, dof_{};
};

// Our model's version of the same quantities.
struct OurSnapshot {
  Eigen::Vector2d ddq;
  Vector3d u, u_dot, u_ddot, pivot_force;
  double normal_force = 0;
};

OurSnapshot Ours(const CoupledModel& model, const State<double>& x, const Eigen::Vector2d& tau) {
  const Vec4<double> ddQ = model.Accelerations<double>(x, tau);
  CoupledData<double> data;
  model.Compute<double>(x, &data);
  const TiltKinematics<double> k = ComputeTiltKinematics<double>(x.segment<2>(2), x.segment<2>(6));
  OurSnapshot s;
  s.ddq = ddQ.head<2>();
  s.u = k.u;
  s.u_dot = k.u_dot;
  s.u_ddot = k.U * ddQ.tail<2>() + k.u_ddot_bias;
  s.pivot_force = model.PivotForce<double>(data, ddQ);
  s.normal_force = model.NormalForce<double>(data, ddQ);
  return s;
}

// q1 in [-2, 2], |q2| in [0.3, 2.5] (either elbow), tilts in [-0.4, 0.4], rates in [-2, 2].
State<double> RandomState(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  State<double> x;
  x[0] = 2.0 * u(rng);
  const double q2 = 0.3 + 2.2 * std::abs(u(rng));
  x[1] = u(rng) > 0 ? q2 : -q2;
  x[2] = 0.4 * u(rng);
  x[3] = 0.4 * u(rng);
  for (int i = 4; i < 8; ++i) x[i] = 2.0 * u(rng);
  return x;
}

Eigen::Vector2d RandomTorque(std::mt19937& rng, const ArmParams& arm) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return {arm.torque_limit[0] * u(rng), arm.torque_limit[1] * u(rng)};
}

// Relative error of a vector against a reference, with a floor of 1 (rad/s^2, 1/s^2, N) so that a near-zero
// reference does not blow the ratio up. Typical magnitudes: ddq ~ 10-100 rad/s^2, u_ddot ~ 10-100 1/s^2,
// pivot force ~ 1.2 N.
double RelError(const Eigen::VectorXd& ours, const Eigen::VectorXd& ref) {
  return (ours - ref).norm() / std::max(ref.norm(), 1.0);
}

// Accelerations involve no discretisation on either side: both solve a small SPD system in double (ours
// 4x4 in (q, alpha, beta), MuJoCo 5x5 in its own coordinates, the 5th dof being the pendulum's axial spin),
// so they agree to rounding. Measured over 200 states: ball <= 4e-15; gimbal <= 6e-14 (ddq), 6e-13 (u_ddot),
// 1.5e-12 (pivot force), the rings' 1e-14 kg m^2 and the conditioning of the 3-hinge chain. The bound 1e-10
// leaves ~70x margin and is still seven orders below what a 1 % parameter error produces (>= 2e-3, see
// CatchesAWrongReferenceModel).
constexpr double kAccelerationTol = 1e-10;

struct Worst {
  double ddq = 0, u_ddot = 0, force = 0;
};

// `axial_inertia`: the pendulum's in the MuJoCo model. MuJoCo's axial angular acceleration is zero up to the
// rounding amplified by the conditioning J / axial_inertia, and up to the gimbal rings' torque (~1e-10).
Worst ExpectAgreementOnRandomStates(const CoupledModel& model, MujocoArm* mj, int n, std::uint32_t seed,
                                    double axial_inertia = ExtraInertias{}.pendulum_axial) {
  const double axial_tol =
      1e-9 + 100 * std::numeric_limits<double>::epsilon() * model.params().pendulum.inertia / axial_inertia;
  std::mt19937 rng(seed);
  Worst w;
  for (int i = 0; i < n; ++i) {
    const State<double> x = RandomState(rng);
    const Eigen::Vector2d tau = RandomTorque(rng, model.params().arm);
    mj->SetState(x, tau);
    const MjSnapshot r = mj->Forward();
    const OurSnapshot o = Ours(model, x, tau);
    // The state mapping must be exact before the dynamics are compared: MuJoCo's own kinematics give back
    // our q, dq, u and u_dot, with no spin about the pendulum's axis.
    EXPECT_LT((r.q - x.head<2>()).norm(), 1e-14) << "state " << i;
    EXPECT_LT((r.dq - x.segment<2>(4)).norm(), 1e-14) << "state " << i;
    EXPECT_LT((r.u - o.u).norm(), 1e-14) << "state " << i;
    EXPECT_LT((r.u_dot - o.u_dot).norm(), 1e-13) << "state " << i;
    EXPECT_LT(std::abs(r.omega.dot(r.u)), 1e-13) << "state " << i << ": axial spin";
    // Euler's equation of the axisymmetric body: no torque about its axis, so no axial angular
    // acceleration; our model, which has no axial degree of freedom, relies on it.
    EXPECT_LT(std::abs(r.omega_dot.dot(r.u)), axial_tol * std::max(1.0, r.omega_dot.norm())) << "state " << i;

    const double e_ddq = RelError(o.ddq, r.ddq);
    const double e_u = RelError(o.u_ddot, r.u_ddot);
    const double e_f = RelError(o.pivot_force, r.pivot_force);
    w.ddq = std::max(w.ddq, e_ddq);
    w.u_ddot = std::max(w.u_ddot, e_u);
    w.force = std::max(w.force, e_f);
    EXPECT_LT(e_ddq, kAccelerationTol)
        << "state " << i << " x = " << x.transpose() << " tau = " << tau.transpose() << "\n ours ddq "
        << o.ddq.transpose() << "\n mujoco   " << r.ddq.transpose();
    EXPECT_LT(e_u, kAccelerationTol) << "state " << i << " x = " << x.transpose() << "\n ours u_ddot "
                                     << o.u_ddot.transpose() << "\n mujoco      " << r.u_ddot.transpose();
    EXPECT_LT(e_f, kAccelerationTol) << "state " << i << " x = " << x.transpose() << "\n ours pivot force "
                                     << o.pivot_force.transpose() << "\n mujoco           "
                                     << r.pivot_force.transpose();
    // The notch's normal force is the pivot force's vertical component (gravity is along -z here).
    EXPECT_LT(std::abs(o.normal_force - r.pivot_force.z()),
              kAccelerationTol * std::max(1.0, r.pivot_force.norm()))
        << "state " << i << ": normal force ours " << o.normal_force << ", MuJoCo " << r.pivot_force.z();
  }
  return w;
}

class MujocoCrosscheck : public ::testing::TestWithParam<Attachment> {
 protected:
  MjcfSpec Spec() const {
    MjcfSpec spec;
    spec.attachment = GetParam();
    return spec;
  }
  const ModelParams params_ = LoadRobotFile(SCARA_SOURCE_DIR "/config/scara.yaml").model;
};

std::string AttachmentName(const ::testing::TestParamInfo<Attachment>& info) {
  return info.param == Attachment::kBall ? "Ball" : "Gimbal";
}

INSTANTIATE_TEST_SUITE_P(Pendulum, MujocoCrosscheck,
                         ::testing::Values(Attachment::kBall, Attachment::kGimbal), AttachmentName);

// ddq, u_ddot and the pivot force on 200 random states and torques within the limits.
TEST_P(MujocoCrosscheck, AccelerationsMatchOnRandomStates) {
  const CoupledModel model(params_);
  MujocoArm mj(params_, Spec());
  ASSERT_TRUE(mj.ok());
  const Worst w = ExpectAgreementOnRandomStates(model, &mj, 200, 20240611u);
  std::printf("max relative error vs MuJoCo: ddq %.3g, u_ddot %.3g, pivot force %.3g\n", w.ddq, w.u_ddot,
              w.force);
}

// The reference must not depend on the inertias our model lacks (links' ixx, iyy; the pendulum's axial
// inertia): with them changed by large factors the agreement is the same.
TEST_P(MujocoCrosscheck, ReferenceIgnoresInertiasOutsideTheModel) {
  const CoupledModel model(params_);
  std::vector<ExtraInertias> variants = {{0.5, 1e-3}, {5.0, 1e-4}, {1.0, 4e-3}};
  // The ball joint also takes a nearly zero axial inertia (1e-7 of J); the gimbal's rings would then spin the
  // pendulum up about its axis (see kGimbalBodyMass).
  if (GetParam() == Attachment::kBall) variants.push_back({2.0, 2e-9});
  for (const ExtraInertias& extra : variants) {
    SCOPED_TRACE(::testing::Message() << "ixx/iyy scale " << extra.link_ixx_iyy_scale << ", axial inertia "
                                      << extra.pendulum_axial);
    MjcfSpec spec = Spec();
    spec.extra = extra;
    MujocoArm mj(params_, spec);
    ASSERT_TRUE(mj.ok());
    ExpectAgreementOnRandomStates(model, &mj, 50, 7u, extra.pendulum_axial);
  }
}

// Without the rotors (RotorInertia::kExcluded) the model must match MuJoCo with zero armature.
TEST_P(MujocoCrosscheck, AccelerationsMatchWithoutRotorInertia) {
  const CoupledModel model(params_, RotorInertia::kExcluded);
  MjcfSpec spec = Spec();
  spec.with_rotor = false;
  MujocoArm mj(params_, spec);
  ASSERT_TRUE(mj.ok());
  ExpectAgreementOnRandomStates(model, &mj, 50, 99u);
}

// Mass matrix and energy: with MuJoCo's velocity v = T(x) dQ (T from the state mapping, no axial spin), the
// kinetic energy is 1/2 v^T M_mj v = 1/2 dQ^T (T^T M_mj T) dQ, so our M(Q) must equal T^T M_mj T, and the
// kinetic and potential energies must agree. Pure algebra on both sides, measured ~1e-15: bound 1e-12.
TEST_P(MujocoCrosscheck, MassMatrixAndEnergyMatch) {
  const CoupledModel model(params_);
  MujocoArm mj(params_, Spec());
  ASSERT_TRUE(mj.ok());
  std::mt19937 rng(3);
  double worst_M = 0, worst_E = 0;
  for (int i = 0; i < 100; ++i) {
    const State<double> x = RandomState(rng);
    mj.SetState(x, Eigen::Vector2d::Zero());
    const MjSnapshot r = mj.Forward();
    const Eigen::MatrixXd M_mj = mj.FullMassMatrix();
    Eigen::MatrixXd T(mj.nv(), 4);
    for (int j = 0; j < 4; ++j) T.col(j) = mj.VelocityMap(x, Vec4<double>::Unit(j));
    const Eigen::Matrix4d M_from_mj = T.transpose() * M_mj * T;
    const Eigen::Matrix4d M = model.MassMatrix<double>(x);
    const double e_M = (M - M_from_mj).norm() / M_from_mj.norm();
    worst_M = std::max(worst_M, e_M);
    EXPECT_LT(e_M, 1e-12) << "state " << i << "\n ours\n" << M << "\n from MuJoCo\n" << M_from_mj;
    const double e_T = std::abs(model.KineticEnergy(x) - r.kinetic) / std::max(r.kinetic, 1e-3);
    const double e_V = std::abs(model.PotentialEnergy(x) - r.potential) / std::abs(r.potential);
    worst_E = std::max({worst_E, e_T, e_V});
    EXPECT_LT(e_T, 1e-12) << "state " << i << " kinetic: ours " << model.KineticEnergy(x) << ", MuJoCo "
                          << r.kinetic;
    EXPECT_LT(e_V, 1e-12) << "state " << i << " potential: ours " << model.PotentialEnergy(x) << ", MuJoCo "
                          << r.potential;
  }
  std::printf("max relative error vs MuJoCo: mass matrix %.3g, energy %.3g\n", worst_M, worst_E);
}

State<double> Rk4Step(const CoupledModel& model, const State<double>& x, const Eigen::Vector2d& tau,
                      double h) {
  const State<double> k1 = model.Derivative<double>(x, tau);
  const State<double> k2 = model.Derivative<double>(x + 0.5 * h * k1, tau);
  const State<double> k3 = model.Derivative<double>(x + 0.5 * h * k2, tau);
  const State<double> k4 = model.Derivative<double>(x + h * k3, tau);
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

State<double> MakeState(std::initializer_list<double> v) {
  State<double> x;
  std::copy(v.begin(), v.end(), x.data());
  return x;
}

struct TrajectoryCase {
  State<double> x0;
  Eigen::Vector2d tau;
  double duration;  // s
};

// From near upright the inverted pendulum falls (growth rate sqrt(m c g / J) = 4.6 /s) while constant
// torques swing the arm; the tilt stays below 0.6 rad.
const std::vector<TrajectoryCase>& TrajectoryCases() {
  static const std::vector<TrajectoryCase> cases = {
      {MakeState({0.3, 1.2, 0.05, -0.03, 0.2, -0.1, 0.1, 0.2}), {1.0, -0.5}, 0.5},
      {MakeState({-1.0, -1.5, -0.1, 0.08, -0.5, 0.8, 0.3, -0.2}), {-3.0, 1.5}, 0.4},
      {MakeState({1.5, 2.2, 0.02, 0.02, 0.0, 0.0, 0.0, 0.0}), {0.0, 0.0}, 0.5},
      {MakeState({0.0, 0.8, 0.15, -0.1, 1.5, -2.0, -0.5, 0.5}), {4.0, -2.0}, 0.3},
  };
  return cases;
}

// Trajectories: our RK4 on (q, alpha, beta) against MuJoCo's RK4 (mj_step) in its own coordinates, same
// dt = 1e-4 s, constant torques, compared at every step.
//  * Gimbal (hinges only): both are 4th-order methods on smooth coordinates; the two discretisations differ
//    by O(dt^4) and rounding, amplified by the unstable pendulum (e^{4.6 t} ~ 10 over 0.5 s). Measured max
//    2.6e-13 on u, 1.6e-14 rad on q; bounds 1e-11 and 1e-12 rad (40-60x, rounding differs between builds).
//  * Ball joint: MuJoCo 2.2's RK4 combines the stage velocities of the quaternion in the tangent space
//  without
//    the dexp correction, which is only 2nd-order accurate on SO(3). Measured over 0.1 s of trajectory 3
//    against a dt = 1e-5 solution: MuJoCo's error falls 4x per halving of dt (2.0e-8, 5.1e-9, 1.3e-9,
//    3.2e-10 for dt = 4e-4 .. 5e-5) while ours falls 16x (6.4e-14, 4.4e-15, ...). So here MuJoCo itself is
//    ~1e-8 off: measured max 1.2e-8 on u, 2.5e-11 rad on q (the arm feels the pendulum only through its
//    0.12 kg), 6e-9 rad/s of spurious axial spin; bounds 1e-7, 3e-10 rad and 5e-8 rad/s (~10x).
// All bounds are far below the >= 8e-6 that a 1 % parameter error produces within 0.1 s.
struct TrajectoryTolerance {
  double u, q, axial_spin;
};
TrajectoryTolerance TrajectoryToleranceFor(Attachment a) {
  return a == Attachment::kBall ? TrajectoryTolerance{1e-7, 3e-10, 5e-8}
                                : TrajectoryTolerance{1e-11, 1e-12, 1e-9};
}

TEST_P(MujocoCrosscheck, TrajectoriesMatch) {
  const TrajectoryTolerance tol = TrajectoryToleranceFor(GetParam());
  const CoupledModel model(params_);
  MujocoArm mj(params_, Spec());
  ASSERT_TRUE(mj.ok());
  double worst_q = 0, worst_u = 0, worst_theta = 0, worst_spin = 0;
  for (std::size_t c = 0; c < TrajectoryCases().size(); ++c) {
    SCOPED_TRACE(::testing::Message() << "trajectory " << c);
    const TrajectoryCase& tc = TrajectoryCases()[c];
    State<double> x = tc.x0;
    mj.SetState(x, tc.tau);
    const int steps = static_cast<int>(std::lround(tc.duration / kTimestep));
    double max_tilt = 0, max_axial_spin = 0;
    for (int k = 1; k <= steps; ++k) {
      x = Rk4Step(model, x, tc.tau, kTimestep);
      mj.Step();
      const MjSnapshot r = mj.Forward();
      const Vector3d u_ours = TiltDirection<double>(x.segment<2>(2));
      const double e_q = (r.q - x.head<2>()).norm();
      const double e_u = (r.u - u_ours).norm();  // ~ the angle between them, rad
      const double e_theta = (ProjectionAngles<double>(r.u) - x.segment<2>(2)).norm();
      worst_q = std::max(worst_q, e_q);
      worst_u = std::max(worst_u, e_u);
      worst_theta = std::max(worst_theta, e_theta);
      max_tilt = std::max(max_tilt, x.segment<2>(2).cwiseAbs().maxCoeff());
      max_axial_spin = std::max(max_axial_spin, std::abs(r.omega.dot(r.u)));
      if (e_q > tol.q || e_u > tol.u) {
        ADD_FAILURE() << "t = " << k * kTimestep << " s: |dq| = " << e_q << " rad, |du| = " << e_u
                      << ", |d(alpha, beta)| = " << e_theta << " rad\n ours x = " << x.transpose()
                      << "\n mujoco q = " << r.q.transpose() << ", u = " << r.u.transpose();
        break;
      }
    }
    // Keep the comparison meaningful: the pendulum really moved, and stayed in the range of interest.
    EXPECT_LT(max_tilt, 0.6);
    EXPECT_GT(max_tilt, 0.1);
    EXPECT_LT(max_axial_spin, tol.axial_spin) << "MuJoCo's pendulum started spinning about its axis";
    worst_spin = std::max(worst_spin, max_axial_spin);
  }
  std::printf(
      "max trajectory error vs MuJoCo: q %.3g rad, u %.3g, (alpha, beta) %.3g rad, axial spin %.3g rad/s\n",
      worst_q, worst_u, worst_theta, worst_spin);
}

// The cross-check must be able to fail: MuJoCo models that differ from ours by 1 % in one parameter must be
// rejected by the same tolerances, in the accelerations and along a trajectory.
TEST_P(MujocoCrosscheck, CatchesAWrongReferenceModel) {
  const CoupledModel model(params_);
  std::vector<std::pair<std::string, ModelParams>> wrong;
  auto add = [&](const std::string& name, auto change) {
    ModelParams q = params_;
    change(q);
    wrong.emplace_back(name, q);
  };
  add("pendulum com +1%", [](ModelParams& q) { q.pendulum.com *= 1.01; });
  add("pendulum inertia +1%", [](ModelParams& q) { q.pendulum.inertia *= 1.01; });
  add("pendulum mass +1%", [](ModelParams& q) { q.pendulum.mass *= 1.01; });
  add("link1 length +1%", [](ModelParams& q) { q.arm.link[0].length *= 1.01; });
  add("link2 com +1%", [](ModelParams& q) { q.arm.link[1].com *= 1.01; });
  add("link1 inertia +1%", [](ModelParams& q) { q.arm.link[0].inertia *= 1.01; });
  add("link2 mass +1%", [](ModelParams& q) { q.arm.link[1].mass *= 1.01; });
  add("rotor inertia 2 +10%", [](ModelParams& q) { q.arm.rotor_inertia[1] *= 1.1; });
  add("gravity +1%", [](ModelParams& q) { q.gravity *= 1.01; });
  for (const auto& [name, q] : wrong) {
    MjcfSpec spec = Spec();
    MujocoArm mj(q, spec);
    ASSERT_TRUE(mj.ok());
    std::mt19937 rng(5);
    double worst = 0;
    for (int i = 0; i < 20; ++i) {
      const State<double> x = RandomState(rng);
      const Eigen::Vector2d tau = RandomTorque(rng, params_.arm);
      mj.SetState(x, tau);
      const MjSnapshot r = mj.Forward();
      const OurSnapshot o = Ours(model, x, tau);
      worst = std::max({worst, RelError(o.ddq, r.ddq), RelError(o.u_ddot, r.u_ddot)});
    }
    EXPECT_GT(worst, 1e4 * kAccelerationTol) << name << " was not detected in the accelerations";
    // 0.1 s of the first trajectory.
    const TrajectoryCase& tc = TrajectoryCases()[0];
    State<double> x = tc.x0;
    mj.SetState(x, tc.tau);
    for (int k = 0; k < 1000; ++k) {
      x = Rk4Step(model, x, tc.tau, kTimestep);
      mj.Step();
    }
    const MjSnapshot r = mj.Forward();
    const double traj =
        std::max((r.q - x.head<2>()).norm(), (r.u - TiltDirection<double>(x.segment<2>(2))).norm());
    EXPECT_GT(traj, 10 * TrajectoryToleranceFor(GetParam()).u) << name << " was not detected in a trajectory";
    std::printf("%-22s max relative acceleration error %.3g, trajectory error after 0.1 s %.3g\n",
                name.c_str(), worst, traj);
  }
}

}  // namespace
}  // namespace scara
