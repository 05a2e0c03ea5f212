// A sparse LDL^T of Ipopt's KKT systems behind MA27's calling sequence, so that Ipopt 3.11 can use it
// through its linear-solver loader (LSL_setMA27 in coin/HSLLoader.h) as linear_solver "ma27"
// (docs/performance.md "Linear solver"). Private to ocp/src/.
//
// Ipopt's augmented system is ordered [x, s | c, d]: the primal variables and slacks first, then one row
// per equality and inequality constraint, whose block is diagonal (-delta_c I). The analysis orders it by
// minimum degree with each constraint row after a primal column of its own (OrderKkt in kkt_ldlt.cc), and
// SuiteSparse's LDL factors A(P, P) = L D L^T with 1 x 1 pivots and no pivoting. With the Gauss-Newton
// Hessian plus the barrier terms positive definite, every leading block is a KKT matrix whose rows have full
// rank, so the primal pivots are positive and the constraint rows' pivots negative. Whatever the Hessian, a
// factorisation that exists has exactly the inertia of the matrix (Sylvester), which is what Ipopt's
// inertia correction needs; a zero pivot, or one that cancelled to rounding, is reported as singular
// (MA27's iflag -5) and Ipopt regularises. With the solver's fast_step_computation Ipopt computes no
// residual of a solve, so this test is what keeps a meaningless factor from giving a step.
//
// Like MA27 the routines keep no state: the ordering and the elimination tree live in IKEEP, the factor in
// Ipopt's arrays A and IW, whose sizes the analysis asks for (INFO(5), INFO(6)). Indices are MA27's 1-based
// triplets; an entry (i, j) stands for (j, i) too, repeated entries add up.
#pragma once

namespace scara::internal {

// MA27's four routines (ma27id, ma27ad, ma27bd, ma27cd), with MA27's argument lists. INFO(1) = 0 on success;
// analysis: 1 (an index out of range), -1 (N < 1), -2 (NZ < 0), factorisation: -3 / -4
// (LIW / LA too small, INFO(2) the size needed), -5 (singular: a zero pivot, one that cancelled to rounding,
// or one not finite; INFO(2) the rank found); INFO(15) the number of negative pivots. The pivot tolerance
// (CNTL(1)) is not used: there is no pivoting.
void KktLdltInitialize(int* icntl, double* cntl);
void KktLdltAnalyse(int* n, int* nz, const int* irn, const int* icn, int* iw, int* liw, int* ikeep, int* iw1,
                    int* nsteps, int* iflag, int* icntl, double* cntl, int* info, double* ops);
void KktLdltFactor(int* n, int* nz, const int* irn, const int* icn, double* a, int* la, int* iw, int* liw,
                   int* ikeep, int* nsteps, int* maxfrt, int* iw1, int* icntl, double* cntl, int* info);
// Solves in place of `rhs`; `w` holds `maxfrt` doubles (set to N by the factorisation). The last argument is
// MA27's INFO (HSLLoader.h declares it as a double*; it is not used).
void KktLdltSolve(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt, double* rhs,
                  int* iw1, int* nsteps, int* icntl, double* info);

// Hands the four routines to Ipopt's loader (once per process): afterwards linear_solver "ma27" is this
// factorisation (with linear_system_scaling "none": MC19 is not there).
void RegisterKktLdltAsMa27();

}  // namespace scara::internal
