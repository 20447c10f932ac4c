#include "scv/sdp/ipm_solver.hpp"

#include "scv/sdp/arrow_compression.hpp"
#include "scv/sdp/ipm_validation.hpp"
#include "scv/sdp/small_dense.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <utility>

// Per-phase cycle counts of the iteration, for profiling (docs/performance.md "Dense kernels"):
// configure with -DSCV_IPM_PROFILE=ON (x86) and the process prints them at exit.
#if defined(SCV_IPM_PROFILE)
#include <x86intrin.h>
namespace {
struct PhaseTimes {
  unsigned long long t[12] = {};
  unsigned long long last = 0;
  long iterations = 0;
  ~PhaseTimes() {
    const char* names[] = {"factor",   "residuals", "schur",    "schur_chol", "pred_rhs", "pred_dir",
                           "pred_step", "corr_rhs", "corr_dir", "corr_step",  "update"};
    std::fprintf(stderr, "ipm phases over %ld iterations (TSC cycles per iteration):\n", iterations);
    for (int i = 0; i < 11; ++i) std::fprintf(stderr, "  %-10s %8.0f\n", names[i], double(t[i]) / iterations);
  }
} g_phases;
// closes the phase that ran since the previous mark (k < 0: only restarts the clock)
inline void phase(int k) {
  const unsigned long long now = __rdtsc();
  if (k >= 0) g_phases.t[k] += now - g_phases.last;
  g_phases.last = now;
}
}  // namespace
#define SCV_IPM_PHASE(k) phase(k)
#define SCV_IPM_COUNT_ITERATION() (++g_phases.iterations)
#else
#define SCV_IPM_PHASE(k) ((void)0)
#define SCV_IPM_COUNT_ITERATION() ((void)0)
#endif

namespace scv::sdp {

const char* toString(SolverStatus s) {
  switch (s) {
    case SolverStatus::kOptimal: return "optimal";
    case SolverStatus::kInfeasible: return "infeasible";
    case SolverStatus::kUnbounded: return "unbounded";
    case SolverStatus::kMaxIterations: return "max_iter";
    case SolverStatus::kNumericalError: return "numerical_error";
    case SolverStatus::kTimeBudgetExceeded: return "time_budget_exceeded";
    case SolverStatus::kNearOptimal: return "near_optimal";
  }
  return "unknown";
}

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;

struct Ent {
  int r, c;
  double v;
};
// The part of one F_i that lies in one block.
struct VarBlock {
  int var;
  std::vector<Ent> ents;  // upper triangle
  std::vector<int> rows;  // distinct row indices of the full symmetric pattern
  std::vector<int> pos_r, pos_c;  // positions of each entry's row and column in `rows`
  // The columns of G = Z^-1 F Y that the Schur complement reads: the union of `rows` of this and
  // the later variables of the block (schurBlock)
  std::vector<int> need;
};
struct Block {
  int n;
  const dense::Kernels* k = nullptr;  // the dense kernels for size n
  MatrixXd F0;
  std::vector<VarBlock> vars;
  // The entries of all vars (in vars' order) flattened for the Schur complement's dot products
  // F_c . G: offsets of (r, c) and (c, r) in an n x n column-major array, and the
  // value (halved on the diagonal, where both offsets coincide: exact). var_start[a] = first
  // entry of vars[a].
  std::vector<int> ent_off1, ent_off2, var_start, var_index;  // var_index[a] = vars[a].var
  std::vector<double> ent_val;
};
struct Prepared {
  int m = 0;
  int ntot = 0;
  std::vector<Block> blocks;
  std::vector<double> normFi;  // Frobenius norms of the F_i (the cold start's scaling)
  // The constant data, loaded per solve (setConstant).
  VectorXd c;
  double normF0 = 0.0, normC = 0.0;
};

// The structure that depends on the F_i (i >= 1) and the block sizes only. p is validated.
Prepared preparePattern(const SdpProblem& p) {
  Prepared P;
  P.m = p.numVariables();
  P.ntot = p.totalDim();
  const int nb = p.numBlocks();
  P.blocks.resize(nb);
  for (int b = 0; b < nb; ++b) {
    P.blocks[b].n = p.blockDim(b);
    P.blocks[b].k = &dense::kernelsFor(P.blocks[b].n);
    P.blocks[b].F0 = MatrixXd::Zero(P.blocks[b].n, P.blocks[b].n);
  }
  std::vector<std::vector<Ent>> per_block(nb);
  for (int i = 1; i <= P.m; ++i) {
    for (auto& v : per_block) v.clear();
    for (const SdpEntry& e : p.F[i]) per_block[e.block].push_back({e.row, e.col, e.value});
    for (int b = 0; b < nb; ++b) {
      if (per_block[b].empty()) continue;
      VarBlock vb{i - 1, per_block[b], {}, {}, {}, {}};
      for (const Ent& e : vb.ents) {
        vb.rows.push_back(e.r);
        vb.rows.push_back(e.c);
      }
      std::sort(vb.rows.begin(), vb.rows.end());
      vb.rows.erase(std::unique(vb.rows.begin(), vb.rows.end()), vb.rows.end());
      for (const Ent& e : vb.ents) {
        vb.pos_r.push_back(static_cast<int>(std::lower_bound(vb.rows.begin(), vb.rows.end(), e.r) - vb.rows.begin()));
        vb.pos_c.push_back(static_cast<int>(std::lower_bound(vb.rows.begin(), vb.rows.end(), e.c) - vb.rows.begin()));
      }
      P.blocks[b].vars.push_back(std::move(vb));
    }
  }
  for (Block& B : P.blocks) {
    std::vector<int> later;
    for (size_t a = B.vars.size(); a-- > 0;) {
      std::vector<int> u;
      std::set_union(later.begin(), later.end(), B.vars[a].rows.begin(), B.vars[a].rows.end(), std::back_inserter(u));
      later = u;
      B.vars[a].need = std::move(u);
    }
    for (const VarBlock& vb : B.vars) {
      B.var_index.push_back(vb.var);
      B.var_start.push_back(static_cast<int>(B.ent_val.size()));
      for (const Ent& e : vb.ents) {
        B.ent_off1.push_back(e.r + e.c * B.n);
        B.ent_off2.push_back(e.c + e.r * B.n);
        B.ent_val.push_back(e.r == e.c ? 0.5 * e.v : e.v);
      }
    }
    B.var_start.push_back(static_cast<int>(B.ent_val.size()));
  }
  P.normFi.assign(P.m, 0.0);
  for (const Block& B : P.blocks)
    for (const VarBlock& vb : B.vars)
      for (const Ent& e : vb.ents) P.normFi[vb.var] += (e.r == e.c ? 1.0 : 2.0) * e.v * e.v;
  for (double& v : P.normFi) v = std::sqrt(v);
  return P;
}

// F_0 and c of p (validated, with P's pattern) into P.
void setConstant(Prepared& P, const SdpProblem& p) {
  for (Block& B : P.blocks) B.F0.setZero();
  for (const SdpEntry& e : p.F[0]) {
    P.blocks[e.block].F0(e.row, e.col) = e.value;
    P.blocks[e.block].F0(e.col, e.row) = e.value;
  }
  P.c = p.c;
  double f0 = 0.0;
  for (const Block& b : P.blocks) f0 += b.F0.squaredNorm();
  P.normF0 = std::sqrt(f0);
  P.normC = P.c.norm();
}

// out_b = sum_i F_ib x_i. Branch-free on the flat entries: each adds val x_i at (r, c) and at
// (c, r), which on the diagonal (val halved) adds v x_i exactly.
void applyOperator(const Prepared& P, const VectorXd& x, std::vector<MatrixXd>& out) {
  for (size_t b = 0; b < P.blocks.size(); ++b) {
    const Block& B = P.blocks[b];
    out[b].setZero(B.n, B.n);
    double* __restrict o = out[b].data();
    const int* __restrict start = B.var_start.data();
    const int* __restrict off1 = B.ent_off1.data();
    const int* __restrict off2 = B.ent_off2.data();
    const double* __restrict val = B.ent_val.data();
    const int nv = static_cast<int>(B.vars.size());
    for (int a = 0; a < nv; ++a) {
      const double xi = x[B.var_index[a]];
      if (xi == 0.0) continue;
      for (int e = start[a]; e < start[a + 1]; ++e) {
        const double h = val[e] * xi;
        o[off1[e]] += h;
        o[off2[e]] += h;
      }
    }
  }
}

// F_i . S summed over blocks, for every i (S need not be symmetric: val (S(r, c) + S(c, r))).
void applyAdjoint(const Prepared& P, const std::vector<MatrixXd>& S, VectorXd& out) {
  out.setZero(P.m);
  for (size_t b = 0; b < P.blocks.size(); ++b) {
    const Block& B = P.blocks[b];
    const double* __restrict sb = S[b].data();
    const int* __restrict start = B.var_start.data();
    const int* __restrict off1 = B.ent_off1.data();
    const int* __restrict off2 = B.ent_off2.data();
    const double* __restrict val = B.ent_val.data();
    const int nv = static_cast<int>(B.vars.size());
    for (int a = 0; a < nv; ++a) {
      double sum = 0.0;
      for (int e = start[a]; e < start[a + 1]; ++e) sum += val[e] * (sb[off1[e]] + sb[off2[e]]);
      out[B.var_index[a]] += sum;
    }
  }
}

// One block's contribution to the Schur complement, H(c, a) += F_c . (Z^-1 F_a Y) for every pair
// of the block's variables a <= c (one triangle; the caller symmetrises). Per variable a:
//   Tt = (F_a Y)' restricted to the rows R_a that F_a touches (n x |R_a|; Y exactly symmetric,
//        so Y's columns are its rows and the gathers are contiguous),
//   G  = Z^-1(:, R_a) Tt' (n x n, a rank-|R_a| sum of outer products; Z^-1 symmetric likewise),
// then the dot products with the later variables' entries. NC: the block size at compile time
// (0: runtime), as in small_dense.cpp.
template <int NC>
void schurBlock(const Block& B, const double* __restrict Zinv, const double* __restrict Y, double* __restrict Tt,
                double* __restrict G, double* __restrict H, int ldh) {
  const int n = NC > 0 ? NC : B.n;
  for (size_t a = 0; a < B.vars.size(); ++a) {
    const VarBlock& va = B.vars[a];
    const int nr = static_cast<int>(va.rows.size());
    for (int i = 0; i < n * nr; ++i) Tt[i] = 0.0;
    for (size_t q = 0; q < va.ents.size(); ++q) {
      const Ent& e = va.ents[q];
      double* tr = Tt + static_cast<ptrdiff_t>(va.pos_r[q]) * n;
      const double* yc = Y + static_cast<ptrdiff_t>(e.c) * n;
      for (int i = 0; i < n; ++i) tr[i] += e.v * yc[i];
      if (e.r != e.c) {
        double* tc = Tt + static_cast<ptrdiff_t>(va.pos_c[q]) * n;
        const double* yr = Y + static_cast<ptrdiff_t>(e.r) * n;
        for (int i = 0; i < n; ++i) tc[i] += e.v * yr[i];
      }
    }
    for (const int j : va.need) {  // the other columns are not read
      double* gj = G + static_cast<ptrdiff_t>(j) * n;
      const double* z0 = Zinv + static_cast<ptrdiff_t>(va.rows[0]) * n;
      const double t0 = Tt[j];
      for (int i = 0; i < n; ++i) gj[i] = t0 * z0[i];
      for (int k = 1; k < nr; ++k) {
        const double* zk = Zinv + static_cast<ptrdiff_t>(va.rows[k]) * n;
        const double tk = Tt[j + static_cast<ptrdiff_t>(k) * n];
        for (int i = 0; i < n; ++i) gj[i] += tk * zk[i];
      }
    }
    // one sum per later variable (a chain of read-modify-writes of H per entry is latency-bound)
    double* hcol = H + static_cast<ptrdiff_t>(va.var) * ldh;
    const int* __restrict start = B.var_start.data();
    const int* __restrict off1 = B.ent_off1.data();
    const int* __restrict off2 = B.ent_off2.data();
    const double* __restrict val = B.ent_val.data();
    const int* __restrict var = B.var_index.data();
    const int nv = static_cast<int>(B.vars.size());
    for (int c = static_cast<int>(a); c < nv; ++c) {
      double sum = 0.0;
      for (int e = start[c]; e < start[c + 1]; ++e) sum += val[e] * (G[off1[e]] + G[off2[e]]);
      hcol[var[c]] += sum;
    }
  }
}

using SchurBlockFn = void (*)(const Block&, const double*, const double*, double*, double*, double*, int);
template <int... I>
constexpr std::array<SchurBlockFn, sizeof...(I) + 1> schurTable(std::integer_sequence<int, I...>) {
  return {&schurBlock<0>, &schurBlock<I + 1>...};
}
constexpr auto kSchurBlock = schurTable(std::make_integer_sequence<int, dense::kMaxFixed>{});
SchurBlockFn schurBlockFor(int n) { return n >= 1 && n <= dense::kMaxFixed ? kSchurBlock[n] : kSchurBlock[0]; }

// Per-block workspaces of the iteration, sized once per prepared pattern (Workspace::resize):
// the loop allocates nothing.
struct Workspace {
  std::vector<MatrixXd> AX, Rp, AdX, dZ, dY, S, Zinv, dZa, dYa, P1, T, Zr, G;
  // Cholesky factors of Z and Y (L lower and U = L', small_dense.hpp) and the step probe's scratch
  std::vector<MatrixXd> LZ, UZ, LY, UY, probe;
  std::vector<MatrixXd> best_Z, best_Y;  // the best primal-feasible iterate (near_optimal)
  VectorXd best_x;
  MatrixXd H, Hreg, LH, UH;  // the Schur complement, its regularised copy, its Cholesky factors
  VectorXd rd, rhs, dx, fy, r;

  void resize(const Prepared& P) {
    const size_t nb = P.blocks.size();
    for (auto* v : {&AX, &Rp, &AdX, &dZ, &dY, &S, &Zinv, &dZa, &dYa, &P1, &T, &Zr, &G, &LZ, &UZ, &LY, &UY, &probe, &best_Z, &best_Y}) {
      v->resize(nb);
      for (size_t b = 0; b < nb; ++b) (*v)[b].setZero(P.blocks[b].n, P.blocks[b].n);
    }
    H.setZero(P.m, P.m);
    Hreg.setZero(P.m, P.m);
    LH.setZero(P.m, P.m);
    UH.setZero(P.m, P.m);
    for (auto* v : {&rd, &rhs, &dx, &fy, &r, &best_x}) v->setZero(P.m);
  }
};

// M = (M + M') / 2 in place (the same rounding as the expression: each pair summed once).
inline void symmetrize(MatrixXd& M) {
  const Eigen::Index n = M.rows();
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < j; ++i) M(i, j) = M(j, i) = 0.5 * (M(i, j) + M(j, i));
}

// WarmStart::ray: x <- x + a d with the smallest a >= 0 (to 5 %) at which Z(x + a d) - margin Z is
// positive definite on every block, and Z <- Z(x + a d). Every probe is one Cholesky per block
// (Kernels::positiveDefinite of S + a D, S = Z(x) - margin Z, D = F(d)); a feasible a is only
// ever narrowed from above, so the a used has passed its probe. False (x, Z untouched) if no
// a <= 1e6 passes. Uses AX, AdX, S and probe of the workspace (the iteration recomputes them).
bool restoreFeasibility(const Prepared& P, Workspace& W, const VectorXd& d, double margin, VectorXd& x,
                        std::vector<MatrixXd>& Z) {
  const int nb = static_cast<int>(P.blocks.size());
  std::vector<MatrixXd>&AX = W.AX, &D = W.AdX, &S = W.S;
  applyOperator(P, x, AX);
  applyOperator(P, d, D);
  for (int b = 0; b < nb; ++b) S[b] = AX[b] - P.blocks[b].F0 - margin * Z[b];
  auto inside = [&](double a) {
    for (int b = 0; b < nb; ++b)
      if (!P.blocks[b].k->positiveDefinite(S[b].data(), D[b].data(), a, W.probe[b].data(), P.blocks[b].n))
        return false;
    return true;
  };
  double a = 0.0;
  if (!inside(0.0)) {
    // bracket [lo, a]: lo fails, a passes (the cone is convex and D >= 0: every larger a passes too)
    double lo = 0.0;
    a = 1.0;
    while (!inside(a)) {
      lo = a;
      a *= 4.0;
      if (a > 1e6) return false;
    }
    while (a - lo > 0.05 * a) {
      const double mid = 0.5 * (lo + a);
      (inside(mid) ? a : lo) = mid;
    }
  }
  x += a * d;
  applyOperator(P, x, AX);
  for (int b = 0; b < nb; ++b) Z[b] = AX[b] - P.blocks[b].F0;
  return true;
}

SolverResult solveDirect(const Prepared& P, Workspace& W, const WarmStart* warm, const SolverOptions& o,
                         Clock::time_point t0) {
  auto elapsedMs = [&]() { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); };
  const int m = P.m;
  const int nb = static_cast<int>(P.blocks.size());

  SolverResult res;
  VectorXd x = VectorXd::Zero(m);
  std::vector<MatrixXd> Z(nb), Y(nb);

  // Cold start as CSDP (initsoln): Y = 10 alpha I, Z = 10 beta I, x = 0, scaled by the data norms.
  double alpha = 0.0, maxFi = 0.0;
  for (int i = 0; i < m; ++i) {
    maxFi = std::max(maxFi, P.normFi[i]);
    alpha = std::max(alpha, (1.0 + std::fabs(P.c[i])) / (1.0 + P.normFi[i]));
  }
  const double n_total = static_cast<double>(P.ntot);
  alpha *= n_total;
  const double beta = (1.0 + std::max(maxFi, P.normF0)) / std::sqrt(n_total);
  for (int b = 0; b < nb; ++b) {
    Y[b] = 10.0 * alpha * MatrixXd::Identity(P.blocks[b].n, P.blocks[b].n);
    Z[b] = 10.0 * beta * MatrixXd::Identity(P.blocks[b].n, P.blocks[b].n);
  }
  std::vector<MatrixXd>&AX = W.AX, &Rp = W.Rp, &AdX = W.AdX, &dZ = W.dZ, &dY = W.dY, &S = W.S, &Zinv = W.Zinv,
                        &dZa = W.dZa, &dYa = W.dYa;
  if (warm && warm->x.size() == m && warm->x.allFinite()) {
    x = warm->x;
    const bool have_zy = static_cast<int>(warm->Z.size()) == nb && static_cast<int>(warm->Y.size()) == nb;
    applyOperator(P, x, AX);
    for (int b = 0; b < nb; ++b) {
      const int n = P.blocks[b].n;
      if (have_zy && warm->Z[b].rows() == n && warm->Y[b].rows() == n) {
        const double zc = std::max(warm->Z[b].trace() / n, 1e-8), yc = std::max(warm->Y[b].trace() / n, 1e-8);
        Z[b] = warm->Z[b] + warm->recentre * zc * MatrixXd::Identity(n, n);
        Y[b] = warm->Y[b] + warm->recentre * yc * MatrixXd::Identity(n, n);
      } else {
        // Z from the slack of x, shifted so that its smallest eigenvalue is at least beta.
        MatrixXd sl = AX[b] - P.blocks[b].F0;
        const double lmin = Eigen::SelfAdjointEigenSolver<MatrixXd>(sl, Eigen::EigenvaluesOnly).eigenvalues()(0);
        Z[b] = sl + std::max(0.0, beta - lmin) * MatrixXd::Identity(n, n);
      }
    }
    if (have_zy && warm->ray.size() == m) restoreFeasibility(P, W, warm->ray, warm->ray_margin, x, Z);
  }

  // Y stays exactly symmetric from here on (its updates are symmetrised), which the Schur
  // formation relies on (Y.col(c) for Y.row(c)'). A no-op for the cold start and for checkpoints;
  // a caller's warm Y (e.g. an expanded T Y' T') can be asymmetric by rounding.
  for (int b = 0; b < nb; ++b) symmetrize(Y[b]);
  MatrixXd& H = W.H;
  VectorXd &rd = W.rd, &rhs = W.rhs, &dx = W.dx, &fy = W.fy;
  std::vector<MatrixXd>&LZ = W.LZ, &UZ = W.UZ;
  int stalled = 0;
  int first_z = 0, first_y = 0;  // the blocks that bound the last steps (stepLengths)
  // the best primal-feasible iterate (see below); its matrices in the workspace (no allocation)
  SolverResult best;
  double best_gap = std::numeric_limits<double>::infinity();
  int best_iter = -1;  // the iteration `best` is from
  res.status = SolverStatus::kMaxIterations;
  int iter = 0;
  for (;; ++iter) {
    SCV_IPM_PHASE(-1);
    SCV_IPM_COUNT_ITERATION();
    // Factorisations and residuals of the current iterate.
    bool ok = true;
    for (int b = 0; b < nb && ok; ++b) {
      const dense::Kernels& k = *P.blocks[b].k;
      const int n = P.blocks[b].n;
      ok = k.cholesky(Z[b].data(), LZ[b].data(), UZ[b].data(), n) &&
           k.cholesky(Y[b].data(), W.LY[b].data(), W.UY[b].data(), n);
      if (ok) {
        Zinv[b].setIdentity();
        k.rightSolve(LZ[b].data(), UZ[b].data(), Zinv[b].data(), n);
      }
    }
    if (!ok) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
    SCV_IPM_PHASE(0);
    applyOperator(P, x, AX);
    double rp2 = 0.0, dobj = 0.0, zy = 0.0;
    for (int b = 0; b < nb; ++b) {
      Rp[b] = AX[b] - P.blocks[b].F0 - Z[b];
      rp2 += Rp[b].squaredNorm();
      dobj += P.blocks[b].F0.cwiseProduct(Y[b]).sum();
      zy += Z[b].cwiseProduct(Y[b]).sum();
    }
    applyAdjoint(P, Y, fy);
    rd = P.c - fy;
    const double pobj = P.c.dot(x);
    const double mu = zy / n_total;
    res.primal_objective = pobj;
    res.dual_objective = dobj;
    res.primal_infeasibility = std::sqrt(rp2) / (1.0 + P.normF0);
    res.dual_infeasibility = rd.norm() / (1.0 + P.normC);
    res.relative_gap = std::max(std::fabs(pobj - dobj), zy) / (o.gap_offset + std::fabs(pobj) + std::fabs(dobj));
    res.iterations = iter;
    if (o.verbose)
      std::fprintf(stderr, "ipm %2d pobj %+.10e dobj %+.10e gap %.2e pinf %.2e dinf %.2e mu %.2e\n", iter, pobj,
                   dobj, res.relative_gap, res.primal_infeasibility, res.dual_infeasibility, mu);
    // Remember the best primal-feasible iterate: near the optimum of ill-conditioned problems
    // the dual residual can grow again, and a stall then returns this point (near_optimal).
    if (res.primal_infeasibility < o.feasibility_tolerance && res.dual_infeasibility < 1e-3 &&
        res.relative_gap < best_gap) {
      best_gap = res.relative_gap;
      best_iter = iter;
      best.primal_objective = res.primal_objective;
      best.dual_objective = res.dual_objective;
      best.primal_infeasibility = res.primal_infeasibility;
      best.dual_infeasibility = res.dual_infeasibility;
      best.relative_gap = res.relative_gap;
      W.best_x = x;
      for (int b = 0; b < nb; ++b) {
        W.best_Z[b] = Z[b];
        W.best_Y[b] = Y[b];
      }
    }
    if (o.checkpoint_gap > 0.0 && res.checkpoint.x.size() == 0 && res.relative_gap < o.checkpoint_gap &&
        res.primal_infeasibility < o.checkpoint_gap) {
      res.checkpoint.x = x;
      res.checkpoint.Z = Z;
      res.checkpoint.Y = Y;
      res.checkpoint.recentre = 0.0;
    }
    if (res.primal_infeasibility < o.feasibility_tolerance && res.dual_infeasibility < o.dual_feasibility_tolerance &&
        res.relative_gap < o.gap_tolerance) {
      res.status = SolverStatus::kOptimal;
      break;
    }
    // Infeasibility certificates: a dual ray (F(Y) ~ 0, F_0.Y > 0) or a primal ray.
    if (dobj > 0.0 && fy.norm() / dobj < 1e-8 && res.dual_infeasibility > o.feasibility_tolerance * 0.0 &&
        dobj > 1e6 * (1.0 + P.normC)) {
      res.status = SolverStatus::kInfeasible;
      break;
    }
    if (pobj < 0.0) {
      double r = 0.0;
      for (int b = 0; b < nb; ++b) r += (P.blocks[b].F0 + Rp[b]).squaredNorm();
      if (std::sqrt(r) / -pobj < 1e-8 && -pobj > 1e6 * (1.0 + P.normF0)) {
        res.status = SolverStatus::kUnbounded;
        break;
      }
    }
    // Stall: no better point for stall_iterations iterations after a usable one (near_optimal
    // below; the same point a later factorisation failure would return, found earlier), or at once
    // when the gap is 10x worse than that point's: the dual residual has blown up (on the
    // controller's problems it then grew on, it never recovered; docs/performance.md "IPM iterations").
    if (o.stall_iterations > 0 && best_gap < o.near_optimal_gap &&
        (iter - best_iter >= o.stall_iterations || (iter > best_iter && res.relative_gap > 10.0 * best_gap))) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
    if (iter >= o.max_iterations) {
      res.status = SolverStatus::kMaxIterations;
      break;
    }
    if (o.time_budget_ms > 0.0 && elapsedMs() > o.time_budget_ms) {
      res.status = SolverStatus::kTimeBudgetExceeded;
      break;
    }

    // Schur complement H_ij = tr(F_i Z^-1 F_j Y), block by block. G = Z^-1 F_i Y uses only the
    // rows of F_i Y that F_i touches.
    SCV_IPM_PHASE(1);
    H.setZero();
    for (int b = 0; b < nb; ++b)
      schurBlockFor(P.blocks[b].n)(P.blocks[b], Zinv[b].data(), Y[b].data(), W.T[b].data(), W.G[b].data(), H.data(),
                                   static_cast<int>(H.rows()));
    // only one triangle was accumulated per pair (a <= c2 in block order, which follows variable order)
    for (int i = 0; i < m; ++i)
      for (int j = i + 1; j < m; ++j) {
        const double s = H(i, j) + H(j, i);
        H(i, j) = H(j, i) = s;
      }
    SCV_IPM_PHASE(2);
    const dense::Kernels& kH = dense::kernelsFor(m);
    bool h_ok = kH.cholesky(H.data(), W.LH.data(), W.UH.data(), m);
    // Linearly dependent F_i make H singular: regularise its diagonal, increasingly, before giving up.
    const double hdiag = H.diagonal().cwiseAbs().maxCoeff();
    for (double reg = 1e-14; !h_ok && reg <= 1e-6; reg *= 100.0) {
      W.Hreg = H;
      W.Hreg.diagonal().array() += reg * hdiag;
      h_ok = kH.cholesky(W.Hreg.data(), W.LH.data(), W.UH.data(), m);
    }
    if (!h_ok) {
      res.status = SolverStatus::kNumericalError;
      break;
    }

    auto solveDirection = [&](std::vector<MatrixXd>& Sm) {
      applyAdjoint(P, Sm, rhs);
      rhs -= rd;
      dx = rhs;
      dense::choleskySolveVector(W.LH.data(), W.UH.data(), dx.data(), m);
      // Two steps of iterative refinement: H is ill-conditioned near the optimum and the dual
      // residual F(Y) - c inherits the solve's error.
      for (int ref = 0; ref < 2; ++ref) {
        W.r = rhs;
        W.r.noalias() -= H * dx;
        dense::choleskySolveVector(W.LH.data(), W.UH.data(), W.r.data(), m);
        dx += W.r;
      }
      applyOperator(P, dx, AdX);
      for (int b = 0; b < nb; ++b) {
        dZ[b] = AdX[b] + Rp[b];
        // dY = Sm - Z^-1 AdX Y. Z^-1 products are Cholesky solves, not products with the explicit
        // inverse: that is as fast at these sizes but less accurate on the ill-conditioned Z near
        // the optimum (measured: the loop's iterations p99 35-40 instead of 18-24; docs/performance.md).
        const dense::Kernels& k = *P.blocks[b].k;
        const int n = P.blocks[b].n;
        // P1 = (Z^-1 AdX Y)' = (Y AdX) Z^-1 (AdX, Y, Z symmetric): right solves (small_dense.hpp);
        // dY is symmetrised, so the transpose does not matter
        k.multiply(Y[b].data(), AdX[b].data(), W.P1[b].data(), n);
        k.rightSolve(LZ[b].data(), UZ[b].data(), W.P1[b].data(), n);
        dY[b] = Sm[b] - W.P1[b];
        symmetrize(dY[b]);
      }
    };
    const double max_needed = 1.0 / o.step_fraction;
    // Step lengths >= max_needed are all capped alike: they are reported as max_needed.
    // Called with the smallest step found so far in the other blocks as the limit, most blocks
    // cost one Cholesky factorisation and only binding ones an eigenvalue computation; the blocks
    // that bound the previous call's steps go first, so that usually only they do.
    auto stepLengths = [&](double& ap, double& ad) {
      ap = ad = max_needed;
      auto scan = [&](std::vector<MatrixXd>& X, std::vector<MatrixXd>& dX, std::vector<MatrixXd>& L,
                      std::vector<MatrixXd>& U, int& first) {
        double a = max_needed;
        int binding = first;
        for (int q = 0; q < nb; ++q) {
          const int b = (first + q) % nb;
          const double s = P.blocks[b].k->stepToBoundary(L[b].data(), U[b].data(), X[b].data(), dX[b].data(), a,
                                                         W.probe[b].data(), P.blocks[b].n);
          if (s < a) {
            a = s;
            binding = b;
          }
        }
        first = binding;
        return a;
      };
      ap = scan(Z, dZ, LZ, UZ, first_z);
      ad = scan(Y, dY, W.LY, W.UY, first_y);
    };
    SCV_IPM_PHASE(3);
    // Predictor (affine scaling, sigma = 0).
    for (int b = 0; b < nb; ++b) {
      const dense::Kernels& k = *P.blocks[b].k;
      const int n = P.blocks[b].n;
      k.multiply(Y[b].data(), Rp[b].data(), W.P1[b].data(), n);  // (Z^-1 Rp Y)', as in the direction
      k.rightSolve(LZ[b].data(), UZ[b].data(), W.P1[b].data(), n);
      S[b] = -Y[b] - W.P1[b];
      symmetrize(S[b]);
    }
    SCV_IPM_PHASE(4);
    solveDirection(S);
    SCV_IPM_PHASE(5);
    double ap, ad;
    stepLengths(ap, ad);
    SCV_IPM_PHASE(6);
    ap = std::min(1.0, ap);
    ad = std::min(1.0, ad);
    double zy_aff = 0.0;
    for (int b = 0; b < nb; ++b) zy_aff += (Z[b] + ap * dZ[b]).cwiseProduct(Y[b] + ad * dY[b]).sum();
    const double sigma = std::clamp(std::pow(std::max(zy_aff, 0.0) / zy, o.sigma_exponent), 0.0, 1.0);
    // Corrector with the second-order term.
    for (int b = 0; b < nb; ++b) {
      dZa[b].swap(dZ[b]);  // the predictor's direction; dZ, dY are overwritten by the corrector
      dYa[b].swap(dY[b]);
      // One solve of the sum, not Z^-1 Rp Y from the predictor plus a second solve: the same
      // in exact arithmetic, but the rounding differs and lmi-ordinary's tie-broken law at the
      // 1e-7 stop moved by 2.5e-3 relative with it (LmiTieBreak.LawIsIndependentOfTheSolverPath).
      const dense::Kernels& k = *P.blocks[b].k;
      const int n = P.blocks[b].n;
      k.multiply(dYa[b].data(), dZa[b].data(), W.P1[b].data(), n);  // transposed, as above
      k.multiplyAdd(Y[b].data(), Rp[b].data(), W.P1[b].data(), n);
      k.rightSolve(LZ[b].data(), UZ[b].data(), W.P1[b].data(), n);
      S[b] = sigma * mu * Zinv[b] - Y[b] - W.P1[b];
      symmetrize(S[b]);
    }
    SCV_IPM_PHASE(7);
    solveDirection(S);
    SCV_IPM_PHASE(8);
    stepLengths(ap, ad);
    SCV_IPM_PHASE(9);
    {
      // Long steps mean the iterate is well centred: go closer to the boundary (as SDPT3 does).
      const double frac = o.max_step_fraction > o.step_fraction
                              ? std::clamp(0.9 + 0.09 * std::min(ap, ad), o.step_fraction, o.max_step_fraction)
                              : o.step_fraction;
      ap = std::min(1.0, frac * ap);
      ad = std::min(1.0, frac * ad);
    }
    if (!dx.allFinite()) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
    if (o.verbose) std::fprintf(stderr, "      step primal %.3f dual %.3f sigma %.3f\n", ap, ad, sigma);
    x += ap * dx;
    for (int b = 0; b < nb; ++b) {
      Z[b] += ap * dZ[b];
      Y[b] += ad * dY[b];
    }
    SCV_IPM_PHASE(10);
    stalled = (ap < 1e-6 && ad < 1e-6) ? stalled + 1 : 0;
    if (stalled >= 3) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
  }
  res.iterations = iter;
  res.x = std::move(x);
  res.Z = std::move(Z);
  res.Y = std::move(Y);
  if ((res.status == SolverStatus::kNumericalError || res.status == SolverStatus::kMaxIterations) &&
      best_gap < o.near_optimal_gap) {
    const int its = res.iterations;
    WarmStart cp = std::move(res.checkpoint);
    res = std::move(best);
    res.x = W.best_x;
    res.Z = W.best_Z;
    res.Y = W.best_Y;
    res.checkpoint = std::move(cp);
    res.iterations = its;
    res.status = SolverStatus::kNearOptimal;
  }
  res.solve_time_ms = elapsedMs();
  return res;
}

}  // namespace

struct IpmSolver::Cache {
  bool valid = false;
  bool compress = false;                    // options().compress_arrows when it was prepared
  std::vector<int> block_sizes;             // the input's pattern: block sizes and F_1..F_m
  std::vector<std::vector<SdpEntry>> F;     // (F[0] is not kept)
  ArrowCompression arrow;                   // compress: the presolve of the input
  Prepared prepared;                        // of the problem solveDirect sees
  Workspace work;                           // sized for `prepared`
  int preparations = 0;

  // Same block sizes and F_i (i >= 1), entry by entry, values bitwise.
  bool samePattern(const SdpProblem& p) const {
    if (p.block_sizes != block_sizes || p.F.size() != F.size()) return false;
    for (size_t i = 1; i < F.size(); ++i) {
      const std::vector<SdpEntry>& a = p.F[i];
      const std::vector<SdpEntry>& b = F[i];
      if (a.size() != b.size()) return false;
      for (size_t k = 0; k < a.size(); ++k)
        if (a[k].block != b[k].block || a[k].row != b[k].row || a[k].col != b[k].col ||
            std::memcmp(&a[k].value, &b[k].value, sizeof(double)) != 0)
          return false;
    }
    return true;
  }
};

IpmSolver::IpmSolver(SolverOptions options) : options_(options) {}
IpmSolver::~IpmSolver() = default;
IpmSolver::IpmSolver(const IpmSolver& other) : options_(other.options_) {}
IpmSolver& IpmSolver::operator=(const IpmSolver& other) {
  options_ = other.options_;
  cache_.reset();
  return *this;
}
IpmSolver::IpmSolver(IpmSolver&&) noexcept = default;
IpmSolver& IpmSolver::operator=(IpmSolver&&) noexcept = default;
int IpmSolver::preparations() const { return cache_ ? cache_->preparations : 0; }

SolverResult IpmSolver::solve(const SdpProblem& problem, const WarmStart* warm) const {
  const auto t0 = Clock::now();
  if (!cache_) cache_ = std::make_unique<Cache>();
  Cache& C = *cache_;
  if (warm && warm->ray.size() > 0) {
    if (warm->ray.size() != problem.numVariables() || !warm->ray.allFinite())
      throw std::invalid_argument("IpmSolver::solve: WarmStart::ray must have one finite entry per variable (" +
                                  std::to_string(problem.numVariables()) + "), got " +
                                  std::to_string(warm->ray.size()) + (warm->ray.allFinite() ? "" : " with non-finite entries"));
    if (!(warm->ray_margin > 0.0 && warm->ray_margin <= 1.0))
      throw std::invalid_argument("IpmSolver::solve: WarmStart::ray_margin must be in (0, 1], got " +
                                  std::to_string(warm->ray_margin));
  }
  const bool compress = options_.compress_arrows;
  bool same = C.valid && C.compress == compress && C.samePattern(problem);
  if (same) {
    // The F_i were validated with the cached pattern: what validate() would check is F_0 and c.
    detail::validateShape(problem);
    detail::validateMatrix(problem, 0);
  } else {
    problem.validate();
  }
  // F_0 can change which arrow blocks are compressed (or whether their w has a constant).
  if (same && compress && !C.arrow.updateConstant(problem)) same = false;
  if (!same) {
    C.valid = false;
    if (compress) C.arrow = ArrowCompression::build(problem);
    C.prepared = preparePattern(compress ? C.arrow.reduced : problem);
    C.work.resize(C.prepared);
    C.block_sizes = problem.block_sizes;
    C.F.assign(problem.F.size(), {});
    for (size_t i = 1; i < problem.F.size(); ++i) C.F[i] = problem.F[i];
    C.compress = compress;
    C.valid = true;
    ++C.preparations;
  }
  const bool reduced = compress && !C.arrow.blocks.empty();
  setConstant(C.prepared, reduced ? C.arrow.reduced : problem);
  if (!reduced) return solveDirect(C.prepared, C.work, warm, options_, t0);
  const ArrowCompression& ac = C.arrow;
  WarmStart reduced_warm;
  if (warm) {
    reduced_warm = *warm;
    ac.reduce(reduced_warm.Z, reduced_warm.Y);
  }
  SolverResult res = solveDirect(C.prepared, C.work, warm ? &reduced_warm : nullptr, options_, t0);
  // Back to the original blocks: the final Y exactly (T Y' T', same objective). The checkpoint
  // stays in the reduced blocks: the next, nearby problem (the controller's next step) has the
  // same reduced block sizes, its basis has the same leading columns (the variables'
  // coefficients) and its last column follows the constant's direction, so the reduced iterate
  // is the right correspondence; expanding it with this T and reducing with the next one mixed
  // that direction into the complement and made the warm solves stall (measured: N = 3 p99
  // iterations 37 instead of 21). A warm start whose Z/Y do not match the reduced sizes uses x only.
  ac.expand(res.Z, res.Y, 0.0);
  res.solve_time_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return res;
}

}  // namespace scv::sdp
