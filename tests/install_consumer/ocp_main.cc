// Links scara::ocp alone (no controller, no plant): builds the NMPC's optimal control problem from the
// installed default robot file and solves it from a tilted pendulum. A broken install fails: the solve must
// succeed, keep the dynamics, and bring the pendulum back toward upright over the horizon.
#include <cmath>
#include <iostream>

#include <scara/model/arm_kinematics.h>
#include <scara/ocp/nmpc_solver.h>
#include <scara/ocp/optimal_control_problem.h>
#include <scara/params/params.h>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const scara::RobotFile file = scara::LoadRobotFile(argv[1]);
  const scara::OptimalControlProblem ocp(file.model, file.workspace, file.control.mpc.problem);
  scara::NmpcSolver solver(ocp, file.control.mpc.solver);
  scara::State<double> x0 = scara::State<double>::Zero();
  x0[1] = 1.2;   // elbow, rad
  x0[2] = 0.05;  // alpha, rad
  const Eigen::Vector2d p0 = scara::ForwardKinematics<double>(file.model.arm, x0.head<2>());
  const scara::NmpcSolution& s = solver.Solve(x0, p0, 0.0);
  const double alpha_end = s.z[ocp.state_index(ocp.horizon()) + 2];
  const bool ok = scara::Usable(s.status) && s.max_violation < 2 * file.control.mpc.solver.tolerance &&
                  std::abs(alpha_end) < 0.5 * std::abs(x0[2]);
  std::cout << (ok ? "ocp consumer ok" : "ocp consumer FAILED") << " (" << scara::ToString(s.status)
            << ", alpha at the horizon's end " << alpha_end << " rad)\n";
  return ok ? 0 : 1;
}
