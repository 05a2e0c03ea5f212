// The MA27-compatible LDL^T of the NMPC's KKT systems (ocp/src/kkt_ldlt.h), called as Ipopt calls MA27:
// it solves KKT matrices in Ipopt's layout [x, s | c, d] to rounding against Eigen's dense LU, reports the
// inertia Eigen's eigenvalues give (also for an indefinite Hessian), and reports a zero pivot, too little
// memory and a bad index as MA27 does.
#include <algorithm>
#include <functional>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "../ocp/src/kkt_ldlt.h"

namespace scara::internal {
namespace {

// A symmetric matrix as MA27's 1-based triplets: each entry once, off-diagonal ones in the upper or the lower
// triangle at random, some of them (diagonal ones too) split into two entries that add up.
struct Triplets {
  int n = 0;
  std::vector<int> irn, icn;
  std::vector<double> values;
};

Triplets ToTriplets(const Eigen::MatrixXd& K, std::mt19937& rng) {
  Triplets t;
  t.n = static_cast<int>(K.rows());
  std::bernoulli_distribution coin(0.5);
  for (int j = 0; j < t.n; ++j) {
    for (int i = j; i < t.n; ++i) {
      // Ipopt passes the diagonal of every row (also zeros) and the structural nonzeros.
      if (i != j && K(i, j) == 0) continue;
      const bool upper = coin(rng);
      const int r = upper ? j : i, c = upper ? i : j;
      if (coin(rng)) {  // split into two parts (Ipopt sums W, Sigma and delta on the diagonal too)
        t.irn.push_back(r + 1);
        t.icn.push_back(c + 1);
        t.values.push_back(0.25 * K(i, j));
        t.irn.push_back(c + 1);
        t.icn.push_back(r + 1);
        t.values.push_back(0.75 * K(i, j));
      } else {
        t.irn.push_back(r + 1);
        t.icn.push_back(c + 1);
        t.values.push_back(K(i, j));
      }
    }
  }
  return t;
}

// A multiple-shooting-like KKT matrix in Ipopt's order: stage-block Hessian H (n_x, banded), slacks of the
// inequality rows, equality rows chaining neighbouring blocks, inequality rows with -I on their slack, and
// -delta on the constraint block's diagonal. `indefinite` flips the sign of some Hessian diagonal entries.
Eigen::MatrixXd Kkt(int stages, int m_in, bool indefinite, double delta, std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  const int b = 4;  // block size
  const int nx = stages * b, ns = m_in, nc = (stages - 1) * 2, nd = m_in;
  const int dim = nx + ns + nc + nd;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(dim, dim);
  for (int s = 0; s < stages; ++s) {
    Eigen::MatrixXd R = Eigen::MatrixXd::NullaryExpr(b, b, [&] { return g(rng); });
    Eigen::MatrixXd H = R * R.transpose() + 0.5 * Eigen::MatrixXd::Identity(b, b);
    if (indefinite && s % 3 == 1) H(0, 0) -= 8.0;
    K.block(s * b, s * b, b, b) = H;
  }
  for (int i = 0; i < ns; ++i) K(nx + i, nx + i) = 0.1 + std::abs(g(rng));  // slack barrier terms
  for (int r = 0; r < nc; ++r) {  // two equality rows per neighbouring pair of stages
    const int s = r / 2;
    for (int j = s * b; j < (s + 2) * b; ++j) {
      if (std::abs(g(rng)) > 0.6) K(nx + ns + r, j) = K(j, nx + ns + r) = g(rng);
    }
    K(nx + ns + r, s * b + r % 2) = K(s * b + r % 2, nx + ns + r) = 1.0;  // full row rank
  }
  for (int r = 0; r < nd; ++r) {  // inequality rows: a few primal entries and -1 on their slack
    const int row = nx + ns + nc + r;
    for (int j = 0; j < nx; ++j) {
      if (std::abs(g(rng)) > 1.8) K(row, j) = K(j, row) = g(rng);
    }
    K(row, nx + r) = K(nx + r, row) = -1.0;
  }
  for (int r = nx + ns; r < dim; ++r) K(r, r) = -delta;
  return K;
}

// The KKT matrix of a multiple-shooting optimal control problem in Ipopt's order [x, s | c, d]: per stage k
// the state x_k (4; x_0 is fixed, so absent) and the control u_{k-1} (1), with a positive definite Hessian
// block each; per stage one inequality on x_k with its slack; the dynamics rows x_k - A x_{k-1} - B u_{k-1}
// (identity on x_k, dense on x_{k-1} and u_{k-1}).
Eigen::MatrixXd OcpKkt(int stages, std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  const int nx = 4, nv = nx + 1;
  const int primal = stages * nv + stages, nc = stages * nx;
  const int dim = primal + nc + stages;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(dim, dim);
  const auto u = [&](int k) { return k * nv; };       // u_{k-1}, k = 1..stages, stored from stage 0
  const auto x = [&](int k) { return (k - 1) * nv + 1; };  // x_k, k = 1..stages
  for (int k = 1; k <= stages; ++k) {
    Eigen::MatrixXd R = Eigen::MatrixXd::NullaryExpr(nv, nv, [&] { return g(rng); });
    K.block(u(k - 1), u(k - 1), nv, nv) = R * R.transpose() + 0.5 * Eigen::MatrixXd::Identity(nv, nv);
    K(stages * nv + k - 1, stages * nv + k - 1) = 0.1 + std::abs(g(rng));  // the slack's barrier term
    for (int i = 0; i < nx; ++i) {
      const int row = primal + (k - 1) * nx + i;
      K(row, x(k) + i) = K(x(k) + i, row) = 1.0;
      if (k > 1) {
        for (int j = 0; j < nx; ++j) K(row, x(k - 1) + j) = K(x(k - 1) + j, row) = -g(rng);
      }
      K(row, u(k - 1)) = K(u(k - 1), row) = -g(rng);
    }
    const int row = primal + nc + k - 1;
    for (int j = 0; j < 2; ++j) K(row, x(k) + j) = K(x(k) + j, row) = g(rng);
    K(row, stages * nv + k - 1) = K(stages * nv + k - 1, row) = -1.0;
  }
  return K;
}

// Ipopt's calling sequence (Ma27TSolverInterface): analyse the pattern of `t`, allocate what INFO(5) and
// INFO(6) ask for (times `la_factor`), then factor values on that pattern and solve, as often as wanted. The
// workspace is not cleared between calls (Ipopt's is not either); it starts filled with `fill`.
class Ma27Calls {
 public:
  Ma27Calls(const Triplets& t, double la_factor = 1.0, double fill = 0.0)
      : t_(t), n_(t.n), nz_(static_cast<int>(t.values.size())), ikeep_(3 * n_), iw1_(2 * n_) {
    KktLdltInitialize(icntl_, cntl_);
    int liw = 2 * (2 * nz_ + 3 * n_ + 1);
    std::vector<int> iw(liw);
    int iflag = 0;
    double ops = 0;
    KktLdltAnalyse(&n_, &nz_, t.irn.data(), t.icn.data(), iw.data(), &liw, ikeep_.data(), iw1_.data(),
                   &nsteps_, &iflag, icntl_, cntl_, info_, &ops);
    analysis_ = info_[0];
    ops_ = ops;
    la_ = std::max(nz_, static_cast<int>(la_factor * info_[4]));
    liw_ = info_[5];
    a_.assign(la_, fill);
    iw_.assign(liw_, fill == 0.0 ? 0 : -123456);  // garbage too when fill is not 0
  }
  int analysis() const { return analysis_; }
  // The analysis' order (the pivot sequence, 0-based) and its OPS (the sum of L's squared column counts).
  std::vector<int> order() const { return std::vector<int>(ikeep_.begin(), ikeep_.begin() + n_); }
  double ops() const { return ops_; }
  // Factors `values` (one per triplet); returns INFO(1), and the negative pivots (INFO(15)).
  int Factor(const std::vector<double>& values, int* negative) {
    std::copy(values.begin(), values.end(), a_.begin());
    KktLdltFactor(&n_, &nz_, t_.irn.data(), t_.icn.data(), a_.data(), &la_, iw_.data(), &liw_, ikeep_.data(),
                  &nsteps_, &maxfrt_, iw1_.data(), icntl_, cntl_, info_);
    *negative = info_[14];
    return info_[0];
  }
  Eigen::VectorXd Solve(const Eigen::VectorXd& rhs) {
    EXPECT_GE(maxfrt_, n_);
    std::vector<double> w(maxfrt_);
    Eigen::VectorXd x = rhs;
    double unused = 0;
    KktLdltSolve(&n_, a_.data(), &la_, iw_.data(), &liw_, w.data(), &maxfrt_, x.data(), iw1_.data(), &nsteps_,
                 icntl_, &unused);
    return x;
  }

 private:
  const Triplets& t_;
  int n_, nz_;
  int icntl_[30];
  double cntl_[5];
  int info_[20] = {};
  int nsteps_ = 0, maxfrt_ = 0, la_ = 0, liw_ = 0, analysis_ = 0;
  double ops_ = 0;
  std::vector<int> ikeep_, iw1_, iw_;
  std::vector<double> a_;
};

// Analyse, factor and solve once. Returns the first non-zero INFO(1) or 0; fills the negative pivots and the
// solution of K x = rhs.
int FactorAndSolve(const Triplets& t, const Eigen::VectorXd& rhs, int* negative, Eigen::VectorXd* x,
                   double la_factor = 1.0) {
  Ma27Calls ma27(t, la_factor);
  if (ma27.analysis() != 0) return ma27.analysis();
  const int info = ma27.Factor(t.values, negative);
  if (info != 0) return info;
  *x = ma27.Solve(rhs);
  return 0;
}

int NegativeEigenvalues(const Eigen::MatrixXd& K) {
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(K).eigenvalues();
  return static_cast<int>((ev.array() < 0).count());
}

TEST(KktLdlt, SolvesKktSystemsAndCountsTheConstraintRowsAsNegative) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::MatrixXd K = Kkt(6 + trial % 5, 3 + trial % 4, false, trial % 2 ? 0.0 : 1e-8, rng);
    const Triplets t = ToTriplets(K, rng);
    const Eigen::VectorXd rhs =
        Eigen::VectorXd::NullaryExpr(K.rows(), [&] { return std::normal_distribution<>()(rng); });
    int negative = -1;
    Eigen::VectorXd x;
    ASSERT_EQ(FactorAndSolve(t, rhs, &negative, &x), 0) << "trial " << trial;
    const Eigen::VectorXd reference = K.fullPivLu().solve(rhs);
    EXPECT_LT((x - reference).cwiseAbs().maxCoeff(), 1e-9 * (1 + reference.cwiseAbs().maxCoeff()))
        << "trial " << trial;
    EXPECT_LT((K * x - rhs).cwiseAbs().maxCoeff(), 1e-10 * (1 + rhs.cwiseAbs().maxCoeff()));
    // A positive definite Hessian and full-rank constraints: one negative pivot per constraint row.
    const int rows = static_cast<int>(K.rows()) - (6 + trial % 5) * 4 - (3 + trial % 4);
    EXPECT_EQ(negative, rows) << "trial " << trial;
    EXPECT_EQ(negative, NegativeEigenvalues(K));
  }
}

// The sum of the squared column counts of L for eliminating K's pattern in `order`, by elimination on the
// graph (each pivot's remaining neighbours become a clique): an independent count of what the analysis
// reports as OPS.
double EliminationWork(const Eigen::MatrixXd& K, const std::vector<int>& order) {
  const int n = static_cast<int>(K.rows());
  std::vector<std::set<int>> graph(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i != j && K(i, j) != 0) graph[i].insert(j);
    }
  }
  double work = 0;
  for (int v : order) {
    const std::set<int> clique = graph[v];
    work += static_cast<double>(clique.size()) * clique.size();
    for (int a : clique) {
      graph[a].erase(v);
      for (int b : clique) {
        if (b != a) graph[a].insert(b);
      }
    }
  }
  return work;
}

TEST(KktLdlt, OrdersEachConstraintRowAfterAPrimalColumnOfItsOwn) {
  // Without pivoting a leading block of A(P, P) must not be singular: every prefix of the order must give
  // its constraint rows distinct primal columns of their own patterns, also among the prefix (checked here
  // by bipartite matching with augmenting paths, independently of how the analysis chose). And on a
  // multiple-shooting problem the rows interleaved with the stages keep L sparse: the work grows with the
  // stages, where with all the primal variables first (Ipopt's order) it grows with their square.
  std::mt19937 rng(17);
  for (int trial = 0; trial < 6; ++trial) {
    const int stages = 6 + 4 * trial;
    const Eigen::MatrixXd K = OcpKkt(stages, rng);
    const int n = static_cast<int>(K.rows()), primal = stages * 6;
    const Triplets t = ToTriplets(K, rng);
    Ma27Calls ma27(t);
    ASSERT_EQ(ma27.analysis(), 0);
    const std::vector<int> order = ma27.order();
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    for (int i = 0; i < n; ++i) ASSERT_EQ(sorted[i], i);

    std::vector<int> row_of(n, -1);  // a prefix column's matched row
    std::vector<char> in_prefix(n, 0);
    std::function<bool(int, std::vector<char>&)> augment = [&](int row, std::vector<char>& seen) {
      for (int c = 0; c < primal; ++c) {
        if (!in_prefix[c] || K(row, c) == 0 || seen[c]) continue;
        seen[c] = 1;
        if (row_of[c] < 0 || augment(row_of[c], seen)) {
          row_of[c] = row;
          return true;
        }
      }
      return false;
    };
    for (int v : order) {
      if (v >= primal) {
        std::vector<char> seen(n, 0);
        EXPECT_TRUE(augment(v, seen)) << "trial " << trial << ": row " << v << " has no column of its own";
      }
      in_prefix[v] = 1;
    }

    std::vector<int> natural(n);
    for (int i = 0; i < n; ++i) natural[i] = i;
    EXPECT_DOUBLE_EQ(ma27.ops(), EliminationWork(K, order)) << "trial " << trial;
    EXPECT_LT(ma27.ops(), 0.5 * EliminationWork(K, natural)) << "trial " << trial;

    int negative = -1;
    Eigen::VectorXd x;
    ASSERT_EQ(FactorAndSolve(t, Eigen::VectorXd::Ones(n), &negative, &x), 0) << "trial " << trial;
    EXPECT_EQ(negative, n - primal);
  }
}

TEST(KktLdlt, OneAnalysisServesNewValuesAndManyRightHandSides) {
  // What Ipopt does every iteration: the analysis once, then factorisations of new values on the same pattern
  // in workspace that is not cleared (here filled with garbage), each solved for several right-hand sides.
  std::mt19937 rng(13);
  const Eigen::MatrixXd K1 = Kkt(8, 3, false, 1e-8, rng);
  Eigen::MatrixXd K2 = K1;
  K2.topLeftCorner(32, 32) *= 3.0;  // the Hessian blocks change, the pattern does not
  K2.diagonal().tail(K1.rows() - 32 - 3).setConstant(-1e-6);
  const Triplets t = ToTriplets(K1, rng);
  Ma27Calls ma27(t, 1.0, std::nan(""));  // workspace of NaNs (and -123456 in the integers)
  ASSERT_EQ(ma27.analysis(), 0);
  for (const Eigen::MatrixXd* K : std::vector<const Eigen::MatrixXd*>{&K1, &K2, &K1}) {
    std::vector<double> values(t.values.size());
    for (std::size_t e = 0; e < values.size(); ++e) {  // the values of K, split as in t
      const int i = t.irn[e] - 1, j = t.icn[e] - 1;
      values[e] = (*K)(i, j) * (K1(i, j) != 0 ? t.values[e] / K1(i, j) : 1.0);
    }
    int negative = -1;
    ASSERT_EQ(ma27.Factor(values, &negative), 0);
    EXPECT_EQ(negative, NegativeEigenvalues(*K));
    for (int r = 0; r < 3; ++r) {
      const Eigen::VectorXd rhs =
          Eigen::VectorXd::NullaryExpr(t.n, [&] { return std::normal_distribution<>()(rng); });
      const Eigen::VectorXd x = ma27.Solve(rhs);
      EXPECT_LT((*K * x - rhs).cwiseAbs().maxCoeff(), 1e-9 * (1 + rhs.cwiseAbs().maxCoeff()));
    }
  }
}

TEST(KktLdlt, ReportsTheInertiaOfAnIndefiniteHessian) {
  // What Ipopt's inertia correction relies on: with a Hessian that is not positive definite the number of
  // negative pivots is still the matrix's number of negative eigenvalues (more than the constraint rows).
  std::mt19937 rng(11);
  int more = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::MatrixXd K = Kkt(7, 4, true, 1e-8, rng);
    const Triplets t = ToTriplets(K, rng);
    const Eigen::VectorXd rhs = Eigen::VectorXd::Ones(K.rows());
    int negative = -1;
    Eigen::VectorXd x;
    ASSERT_EQ(FactorAndSolve(t, rhs, &negative, &x), 0) << "trial " << trial;
    EXPECT_EQ(negative, NegativeEigenvalues(K)) << "trial " << trial;
    EXPECT_LT((K * x - rhs).cwiseAbs().maxCoeff(), 1e-8);
    const int rows = static_cast<int>(K.rows()) - 7 * 4 - 4;
    more += negative > rows;
  }
  EXPECT_GT(more, 10);  // the test matrices are indefinite beyond the constraints
}

TEST(KktLdlt, ReportsAZeroPivotAsSingular) {
  // A constraint row that is another one times 1 (its pivot comes out exactly zero) or times 1/3 (it cancels
  // to rounding only): J loses rank and so does the matrix. With one entry more the matrix is regular.
  struct Case {
    double factor, extra;
    int info;
  };
  for (const Case c : {Case{1.0, 0.0, -5}, Case{1.0 / 3.0, 0.0, -5}, Case{1.0 / 3.0, 1e-2, 0}}) {
    std::mt19937 rng(5);
    Eigen::MatrixXd K = Kkt(5, 2, false, 0.0, rng);
    const int r0 = 20 + 2 + 1, r1 = r0 + 1;  // two equality rows of the first stages, r0 with 6 entries
    K.row(r1) = c.factor * K.row(r0);
    K.col(r1) = c.factor * K.col(r0);
    K(r1, r1) = K(r0, r0) = K(r0, r1) = K(r1, r0) = 0.0;
    K(r1, 9) = K(9, r1) = c.extra;
    Triplets t;
    t.n = static_cast<int>(K.rows());
    for (int j = 0; j < t.n; ++j) {  // the values as they are (no splitting)
      for (int i = j; i < t.n; ++i) {
        if (i == j || K(i, j) != 0) {
          t.irn.push_back(i + 1);
          t.icn.push_back(j + 1);
          t.values.push_back(K(i, j));
        }
      }
    }
    int negative = 0;
    Eigen::VectorXd x;
    EXPECT_EQ(FactorAndSolve(t, Eigen::VectorXd::Ones(t.n), &negative, &x), c.info)
        << "factor " << c.factor << ", extra " << c.extra;
  }
}

TEST(KktLdlt, AsksForMoreMemoryAndRejectsBadIndices) {
  std::mt19937 rng(7);
  const Triplets t = ToTriplets(Kkt(5, 2, false, 1e-8, rng), rng);
  int negative = 0;
  Eigen::VectorXd x;
  EXPECT_EQ(FactorAndSolve(t, Eigen::VectorXd::Ones(t.n), &negative, &x, 0.5), -4);  // LA too small
  Triplets bad = t;
  bad.irn[3] = t.n + 1;
  EXPECT_EQ(FactorAndSolve(bad, Eigen::VectorXd::Ones(t.n), &negative, &x), 1);
}

}  // namespace
}  // namespace scara::internal
