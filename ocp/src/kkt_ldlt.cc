#include "kkt_ldlt.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <vector>

#include <coin/HSLLoader.h>
extern "C" {  // ldl.h declares C functions without saying so
#include <suitesparse/ldl.h>
}

namespace scara::internal {
namespace {

// Sizes of what the factorisation keeps in Ipopt's arrays (see the layouts in KktLdltFactor).
long RealsNeeded(long n, long nz, long lnz) { return nz + n + lnz + n + 2 * nz; }
long IntegersNeeded(long n, long nz, long lnz) {
  return 2 + (n + 1) + lnz + 2 * n + (n + 1) + 2 * nz + 3 * n;
}

// The full symmetric matrix (both triangles) of MA27's 1-based triplets as 0-based compressed columns Ap, Ai,
// with the values into Ax when `values` is given; `next` is workspace of n.
void Expand(int n, int nz, const int* irn, const int* icn, const double* values, int* Ap, int* Ai, double* Ax,
            int* next) {
  std::fill(Ap, Ap + n + 1, 0);
  for (int t = 0; t < nz; ++t) {
    ++Ap[icn[t]];
    if (irn[t] != icn[t]) ++Ap[irn[t]];
  }
  for (int j = 0; j < n; ++j) Ap[j + 1] += Ap[j];
  std::copy(Ap, Ap + n, next);
  for (int t = 0; t < nz; ++t) {
    const int i = irn[t] - 1, j = icn[t] - 1;
    const int p = next[j]++;
    Ai[p] = i;
    if (values) Ax[p] = values[t];
    if (i != j) {
      const int q = next[i]++;
      Ai[q] = j;
      if (values) Ax[q] = values[t];
    }
  }
}

// A fill-reducing order P of the KKT pattern (Ap, Ai: both triangles, 0-based, repeated entries allowed) for
// a factorisation without pivoting: minimum degree on the elimination graph (ties to the higher index, which
// in Ipopt's layout eliminates the later stages first, as a backward Riccati recursion does), with one rule
// for the constraint rows (indices >= split): a row is eliminated only after a primal column of its pattern
// that no earlier row has taken, and takes it. Every leading block of A(P, P) then holds, for each of its
// rows, a distinct primal column of that row; with a positive definite primal block it is nonsingular for
// all but exceptional values, so no pivot is zero. The rows thus interleave with the stages' variables
// instead of following all of them, which is what keeps L sparse (docs/performance.md "Linear solver"). A
// row left without a column (an empty row, or more rows than columns) is ordered when nothing else is left;
// its pivot is zero and the factorisation reports the matrix singular. The elimination graph is kept as bit
// sets, n^2 / 8 bytes: for the NMPC's few hundred indices a few kilobytes, and a pivot's elimination is a
// word-wise OR per neighbour.
void OrderKkt(int n, const int* Ap, const int* Ai, int split, int* P) {
  using Word = std::uint64_t;
  const std::size_t words = (static_cast<std::size_t>(n) + 63) / 64;
  const auto add = [](Word* set, int i) { set[i >> 6] |= Word{1} << (i & 63); };
  const auto remove = [](Word* set, int i) { set[i >> 6] &= ~(Word{1} << (i & 63)); };
  // Calls f(i) for every index i in `set`, ascending.
  const auto for_each = [words](const Word* set, auto&& f) {
    for (std::size_t w = 0; w < words; ++w) {
      for (Word bits = set[w]; bits != 0; bits &= bits - 1) f(static_cast<int>(64 * w) + __builtin_ctzll(bits));
    }
  };

  // The elimination graph as one bit set per index (its neighbours not yet eliminated): eliminating v joins
  // its neighbours into a clique, a word-wise OR per neighbour.
  std::vector<Word> graph(static_cast<std::size_t>(n) * words, 0);
  const auto neighbours = [&](int v) { return graph.data() + static_cast<std::size_t>(v) * words; };
  for (int j = 0; j < n; ++j) {
    for (int p = Ap[j]; p < Ap[j + 1]; ++p) {
      if (Ai[p] != j) add(neighbours(j), Ai[p]);
    }
  }
  // The matrix's own pattern between rows and primal columns, for the rule (a row's columns in ascending
  // order, a column's rows), and each index's degree.
  std::vector<std::vector<int>> columns_of(n), rows_of(n);
  std::vector<int> degree(n, 0);
  std::vector<int> columns_free(n, 0);  // per row: its eliminated columns no row has taken
  for (int j = 0; j < n; ++j) {
    for_each(neighbours(j), [&](int i) {
      ++degree[j];
      if (j >= split && i < split) columns_of[j].push_back(i);
      if (j < split && i >= split) rows_of[j].push_back(i);
    });
  }
  std::vector<char> eliminated(n, 0), untaken(n, 0);
  // The candidates: per degree d the set of indices that may be eliminated next, and how many it holds.
  std::vector<Word> queue(static_cast<std::size_t>(n) * words, 0);
  std::vector<int> queued(n, 0);
  std::vector<char> in_queue(n, 0);
  const auto enqueue = [&](int v) {
    add(queue.data() + static_cast<std::size_t>(degree[v]) * words, v);
    ++queued[degree[v]];
    in_queue[v] = 1;
  };
  const auto dequeue = [&](int v) {
    remove(queue.data() + static_cast<std::size_t>(degree[v]) * words, v);
    --queued[degree[v]];
    in_queue[v] = 0;
  };
  for (int v = 0; v < split; ++v) enqueue(v);
  std::vector<Word> clique(words);
  for (int step = 0; step < n; ++step) {
    int v = -1;
    for (int d = 0; d < n && v < 0; ++d) {  // the lowest degree, in it the highest index
      if (queued[d] == 0) continue;
      const Word* set = queue.data() + static_cast<std::size_t>(d) * words;
      for (std::size_t w = words; w-- > 0 && v < 0;) {
        if (set[w] != 0) v = static_cast<int>(64 * w) + 63 - __builtin_clzll(set[w]);
      }
    }
    const bool by_rule = v >= 0;
    if (!by_rule) {  // only rows without a column are left: the lowest degree, the highest index
      for (int u = 0; u < n; ++u) {
        if (!eliminated[u] && (v < 0 || degree[u] <= degree[v])) v = u;
      }
    } else {
      dequeue(v);
    }
    P[step] = v;
    eliminated[v] = 1;
    if (v < split) {
      untaken[v] = 1;
      for (int r : rows_of[v]) {
        if (!eliminated[r] && ++columns_free[r] == 1) enqueue(r);
      }
    } else if (by_rule) {
      for (int c : columns_of[v]) {  // the lowest untaken column
        if (!untaken[c]) continue;
        untaken[c] = 0;
        for (int r : rows_of[c]) {
          if (!eliminated[r] && --columns_free[r] == 0) dequeue(r);
        }
        break;
      }
    }
    std::copy(neighbours(v), neighbours(v) + words, clique.begin());
    for_each(clique.data(), [&](int a) {
      // a's new neighbours are the clique's members it did not have (a itself aside); v is gone.
      Word* na = neighbours(a);
      int d = degree[a] - 1;
      for (std::size_t k = 0; k < words; ++k) {
        for (Word added = clique[k] & ~na[k]; added != 0; added &= added - 1) ++d;
        na[k] |= clique[k];
      }
      remove(na, a);
      remove(na, v);
      --d;  // a's own bit, counted as added
      if (d != degree[a]) {
        const bool queued_a = in_queue[a];
        if (queued_a) dequeue(a);
        degree[a] = d;
        if (queued_a) enqueue(a);
      }
    });
  }
}

}  // namespace

void KktLdltInitialize(int* icntl, double* cntl) {
  // MA27's control arrays have 30 and 5 entries; nothing here reads them.
  std::fill(icntl, icntl + 30, 0);
  std::fill(cntl, cntl + 5, 0.0);
}

void KktLdltAnalyse(int* n_in, int* nz_in, const int* irn, const int* icn, int* /*iw*/, int* /*liw*/,
                    int* ikeep, int* /*iw1*/, int* nsteps, int* iflag, int* /*icntl*/, double* /*cntl*/,
                    int* info, double* ops) {
  std::fill(info, info + 20, 0);
  const int n = *n_in, nz = *nz_in;
  if (n < 1 || nz < 0) {
    info[0] = n < 1 ? -1 : -2;
    *iflag = info[0];
    return;
  }
  for (int t = 0; t < nz; ++t) {
    if (irn[t] < 1 || irn[t] > n || icn[t] < 1 || icn[t] > n) {
      info[0] = 1;
      info[1] = t + 1;
      *iflag = 1;
      return;
    }
  }
  std::vector<int> Ap(n + 1), Ai(std::max<std::size_t>(1, 2 * static_cast<std::size_t>(nz))), next(n);
  Expand(n, nz, irn, icn, nullptr, Ap.data(), Ai.data(), nullptr, next.data());
  // The constraint rows: the trailing indices with no off-diagonal entry among themselves (Ipopt's [x, s | c,
  // d] with a diagonal (c, d) block). Everything before the last off-diagonal entry's smaller index is
  // primal.
  int split = 0;
  for (int t = 0; t < nz; ++t) {
    if (irn[t] != icn[t]) split = std::max(split, std::min(irn[t], icn[t]));
  }
  int* P = ikeep;
  int* parent = ikeep + n;
  int* counts = ikeep + 2 * n;
  OrderKkt(n, Ap.data(), Ai.data(), split == 0 ? n : split, P);
  std::vector<int> Lp(n + 1), flag(n), Pinv(n);
  ldl_symbolic(n, Ap.data(), Ai.data(), Lp.data(), parent, counts, flag.data(), P, Pinv.data());
  const long lnz = Lp[n];
  double flops = 0;
  for (int k = 0; k < n; ++k) flops += static_cast<double>(counts[k]) * counts[k];
  *ops = flops;
  *nsteps = 1;
  *iflag = 0;
  info[4] = static_cast<int>(RealsNeeded(n, nz, lnz));     // NRLNEC: LA the factorisation needs
  info[5] = static_cast<int>(IntegersNeeded(n, nz, lnz));  // NIRNEC: LIW
  info[6] = info[4];
  info[7] = info[5];
}

void KktLdltFactor(int* n_in, int* nz_in, const int* irn, const int* icn, double* a, int* la, int* iw,
                   int* liw, int* ikeep, int* /*nsteps*/, int* maxfrt, int* /*iw1*/, int* /*icntl*/,
                   double* /*cntl*/, int* info) {
  std::fill(info, info + 20, 0);
  const int n = *n_in, nz = *nz_in;
  int* P = ikeep;
  int* parent = ikeep + n;
  const int* counts = ikeep + 2 * n;
  long lnz = 0;
  for (int k = 0; k < n; ++k) lnz += counts[k];
  const long reals = RealsNeeded(n, nz, lnz), integers = IntegersNeeded(n, nz, lnz);
  if (*liw < integers) {
    info[0] = -3;
    info[1] = static_cast<int>(integers);
    return;
  }
  if (*la < reals) {
    info[0] = -4;
    info[1] = static_cast<int>(reals);
    return;
  }
  // IW: [nz, lnz] Lp(n+1) Li(lnz) P(n) Pinv(n) | work: Ap(n+1) Ai(2 nz) Lnz(n) Flag(n) Pattern(n)
  // A:  values(nz) D(n) Lx(lnz) | work: Y(n) Ax(2 nz)
  iw[0] = nz;
  iw[1] = static_cast<int>(lnz);
  int* Lp = iw + 2;
  int* Li = Lp + n + 1;
  int* perm = Li + lnz;
  int* Pinv = perm + n;
  int* Ap = Pinv + n;
  int* Ai = Ap + n + 1;
  int* Lnz = Ai + 2 * static_cast<long>(nz);
  int* flag = Lnz + n;
  int* pattern = flag + n;
  double* D = a + nz;
  double* Lx = D + n;
  double* Y = Lx + lnz;
  double* Ax = Y + n;

  std::copy(P, P + n, perm);
  for (int k = 0; k < n; ++k) Pinv[P[k]] = k;
  Lp[0] = 0;
  for (int k = 0; k < n; ++k) Lp[k + 1] = Lp[k] + counts[k];
  // The values into the full pattern (rebuilt here: Ipopt reallocates IW after the analysis); Lnz serves as
  // the workspace (ldl_numeric sets it afresh).
  Expand(n, nz, irn, icn, a, Ap, Ai, Ax, Lnz);
  const int done = ldl_numeric(n, Ap, Ai, Ax, Lp, parent, Lnz, Li, Lx, D, Y, pattern, flag, perm, Pinv);
  *maxfrt = n;  // the solve's workspace W: one permuted right-hand side
  info[8] = static_cast<int>(std::min<long>(reals, 2147483647L));
  info[9] = static_cast<int>(std::min<long>(integers, 2147483647L));
  // A zero pivot is reported as MA27's -5 (singular), which Ipopt always answers by regularising; with 3
  // (rank deficient) and ma27_ignore_singularity it would solve with the unfinished factor.
  if (done < n) {  // D(done) is exactly zero
    info[0] = -5;
    info[1] = done;
    return;
  }
  // A pivot D_k = A_kk - sum_i L_ki^2 D_i that cancelled down to rounding is a zero too: what it adds up is
  // kept in Y (free after the factorisation), and |D_k| <= kZeroPivot * (|A_kk| + sum_i L_ki^2 |D_i|) makes
  // the matrix singular, so that Ipopt regularises instead of taking a step from a meaningless factor.
  constexpr double kZeroPivot = 1e-12;
  std::fill(Y, Y + n, 0.0);
  for (int j = 0; j < n; ++j) {
    for (int p = Ap[P[j]]; p < Ap[P[j] + 1]; ++p) {
      if (Ai[p] == P[j]) Y[j] += std::abs(Ax[p]);
    }
    for (int p = Lp[j]; p < Lp[j + 1]; ++p) Y[Li[p]] += Lx[p] * Lx[p] * std::abs(D[j]);
  }
  int negative = 0, zero = 0;
  for (int k = 0; k < n; ++k) {
    if (!std::isfinite(D[k])) {  // overflow without pivoting: singular as well, Ipopt regularises
      info[0] = -5;
      info[1] = k;
      return;
    }
    if (std::abs(D[k]) <= kZeroPivot * Y[k]) ++zero;
    if (D[k] < 0) ++negative;
  }
  info[14] = negative;
  if (zero > 0) {
    info[0] = -5;
    info[1] = n - zero;
  }
}

void KktLdltSolve(int* n_in, double* a, int* /*la*/, int* iw, int* /*liw*/, double* w, int* /*maxfrt*/,
                  double* rhs, int* /*iw1*/, int* /*nsteps*/, int* /*icntl*/, double* /*info*/) {
  const int n = *n_in;
  const int nz = iw[0];
  const long lnz = iw[1];
  int* Lp = iw + 2;
  int* Li = Lp + n + 1;
  int* perm = Li + lnz;
  double* D = a + nz;
  double* Lx = D + n;
  ldl_perm(n, w, rhs, perm);
  ldl_lsolve(n, w, Lp, Li, Lx);
  ldl_dsolve(n, w, D);
  ldl_ltsolve(n, w, Lp, Li, Lx);
  ldl_permt(n, rhs, w, perm);
}

void RegisterKktLdltAsMa27() {
  static std::once_flag once;
  std::call_once(once,
                 [] { LSL_setMA27(&KktLdltAnalyse, &KktLdltFactor, &KktLdltSolve, &KktLdltInitialize); });
}

}  // namespace scara::internal
