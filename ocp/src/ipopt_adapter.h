// The one Ipopt TNLP of the project (private to ocp/src/): the OptimalControlProblem's multiple-shooting NLP
// with its sparse constraint Jacobian and the Lagrangian's Hessian, Gauss-Newton (the least-squares cost's)
// or exact (with the constraints' curvature), per stage block. See
// ocp/include/scara/ocp/optimal_control_problem.h for the variables and constraints.
#pragma once

#include <chrono>
#include <vector>

#include <coin/IpTNLP.hpp>

#include "iteration_times.h"
#include "scara/ocp/optimal_control_problem.h"

namespace scara::internal {

class OcpNlp final : public Ipopt::TNLP {
 public:
  OcpNlp(const OptimalControlProblem& ocp, const NmpcSolverOptions& options);

  // The problem instance of the next solve.
  void SetProblem(const State<double>& x0, const Eigen::Vector2d& p0, const TerminalCost& terminal);
  // Starting point; with multipliers (sizes n, n, m) when `warm` is set.
  void SetStart(const Eigen::VectorXd& z, bool warm, const Eigen::VectorXd& z_lower,
                const Eigen::VectorXd& z_upper, const Eigen::VectorXd& lambda);
  // `strict`: the solve stops at its deadline even after a stop at the first iterate (see
  // intermediate_callback), and neither its stops nor its iterations' times count for the solves after it:
  // a preparation's solve, which must end before the next sample and leaves the shifted start when it stops.
  void SetDeadline(std::chrono::steady_clock::time_point start, double max_seconds, bool strict = false) {
    solve_start_ = start;
    max_seconds_ = max_seconds;
    strict_deadline_ = strict;
  }
  // Ipopt's termination test (OptimalityErrorConvergenceCheck), for the deadline: the options' values.
  struct Termination {
    double dual_inf_tol = 1;  // Ipopt's defaults (tol itself comes with each iterate: IpoptData::tol)
    double constr_viol_tol = 1e-4;
    double compl_inf_tol = 1e-4;
    double mu_target = 0;
  };
  void SetTermination(const Termination& termination) { termination_ = termination; }
  void FailEvaluations(bool fail) { fail_ = fail; }
  // The preparation phase (NmpcSolver::PrepareNext): the derivatives of every stage but the first at `z`, a
  // next solve's start known before its x_0, toward the set point p0 (m). The next solve's first derivative
  // evaluation uses them if its point equals z but for x_0 (it then computes stage 0 only); any other point
  // discards them.
  void PrepareDerivatives(const Eigen::VectorXd& z, const Eigen::Vector2d& p0);

  // After a solve.
  const Eigen::VectorXd& z() const { return z_; }
  const Eigen::VectorXd& z_lower() const { return zl_; }
  const Eigen::VectorXd& z_upper() const { return zu_; }
  const Eigen::VectorXd& lambda() const { return lambda_; }
  double objective() const { return objective_; }
  int iterations() const { return iterations_; }
  bool deadline_hit() const { return deadline_hit_; }
  // The first iterate of the last solve at which Ipopt's termination test, as the deadline reads it
  // (Termination), ends the solve; -1 for none.
  int ending_iterate() const { return ending_iterate_; }
  double callback_seconds() const { return callback_seconds_; }
  // Before each solve.
  void ResetCounters();

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                          Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number& obj_value) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number* grad_f) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Index nele_jac,
                  Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Index m,
              const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess, Ipopt::Index* iRow,
              Ipopt::Index* jCol, Ipopt::Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda, Ipopt::Number obj_value,
                         const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                             Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu, Ipopt::Number d_norm,
                             Ipopt::Number regularization_size, Ipopt::Number alpha_du, Ipopt::Number alpha_pr,
                             Ipopt::Index ls_trials, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;

 private:
  // Evaluations at the current point, computed once per new point.
  void Load(const Ipopt::Number* x, bool new_x);
  void EnsureValues();       // F_k, g_k (double)
  void EnsureDerivatives();  // F_k, dF_k, r_k, dr_k, g_k, dg_k
  // The Lagrangian's exact Hessian into `values` (the pattern of eval_h); false if not finite.
  bool ExactHessian(double obj_factor, const Ipopt::Number* lambda, Ipopt::Number* values) const;
  // Node k's path-constraint multipliers, per constraint g_i (slacks: the two rows' sum; smooth: the
  // penalty's slopes times obj_factor, the weight Ipopt gives the objective).
  Eigen::Vector3d PathMultipliers(const Ipopt::Number* lambda, double obj_factor, int k) const;
  // Node k's smooth workspace penalty's Gauss-Newton Hessian in q (zero in the other forms).
  Eigen::Matrix2d WorkspaceGaussNewton(int k) const;
  // Whether Ipopt's test, right after the intermediate callback, ends the solve at this iterate.
  static bool EndsHere(const Termination& t, Ipopt::AlgorithmMode mode, const Ipopt::IpoptData* ip_data,
                       Ipopt::IpoptCalculatedQuantities* ip_cq);

  const OptimalControlProblem& ocp_;
  const NmpcSolverOptions::Hessian hessian_;
  Termination termination_;
  const int N_;
  State<double> x0_ = State<double>::Zero();
  Eigen::Vector2d p0_ = Eigen::Vector2d::Zero();
  TerminalCost terminal_;
  Eigen::VectorXd start_, start_zl_, start_zu_, start_lambda_;
  bool warm_ = false;
  bool fail_ = false;
  std::chrono::steady_clock::time_point solve_start_;
  double max_seconds_ = 1e9;

  // Each stage's evaluations at one point: F_k and its Jacobian, the residual r_k and its Jacobian
  // (k = 0..N-1), the path constraints g_k and their Jacobian (k = 0..N, node 0's unused).
  struct Stages {
    explicit Stages(int N) : F(N), dF(N), r(N), dr(N), g(N + 1), dg(N + 1) {}
    std::vector<State<double>> F;
    std::vector<StageJacobian> dF;
    std::vector<Eigen::Matrix<double, kStageResiduals, 1>> r;
    std::vector<ResidualJacobian> dr;
    std::vector<Eigen::Vector3d> g;
    std::vector<PathJacobian> dg;
  };
  Eigen::VectorXd point_;
  bool values_ = false, derivatives_ = false;
  Stages at_;  // at point_

  Eigen::VectorXd z_, zl_, zu_, lambda_;
  double objective_ = 0;
  int iterations_ = 0;
  bool deadline_hit_ = false;
  double callback_seconds_ = 0;
  Stages prepared_stages_;  // PrepareDerivatives' at prepared_point_: stages 1..N-1, nodes 1..N
  bool prepared_ = false;
  Eigen::VectorXd prepared_point_;
  Eigen::Vector2d prepared_p0_ = Eigen::Vector2d::Zero();
  double last_callback_ = 0;      // s after the solve's start, of the last intermediate callback
  double longest_iteration_ = 0;  // s, between two callbacks, in this solve
  IterationTimes iteration_times_;  // over solves: the iterations from one callback to the next
  double expected_iteration_ = 0;   // s, their kIterationQuantile-quantile at this solve's start
  int ending_iterate_ = -1;
  bool strict_deadline_ = false;           // SetDeadline's
  bool stopped_at_first_iterate_ = false;  // the last solve stopped by its deadline before an iteration
};

}  // namespace scara::internal
