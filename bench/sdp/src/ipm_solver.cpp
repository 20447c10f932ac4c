#include "scv/sdp/ipm_solver.hpp"

#include "scv/sdp/arrow_compression.hpp"
#include "scv/sdp/ipm_validation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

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
};
struct Block {
  int n;
  MatrixXd F0;
  std::vector<VarBlock> vars;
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
    P.blocks[b].F0 = MatrixXd::Zero(P.blocks[b].n, P.blocks[b].n);
  }
  std::vector<std::vector<Ent>> per_block(nb);
  for (int i = 1; i <= P.m; ++i) {
    for (auto& v : per_block) v.clear();
    for (const SdpEntry& e : p.F[i]) per_block[e.block].push_back({e.row, e.col, e.value});
    for (int b = 0; b < nb; ++b) {
      if (per_block[b].empty()) continue;
      VarBlock vb{i - 1, per_block[b], {}, {}, {}};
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

// F . S for the upper-triangle entries of F and a (not necessarily symmetric) S.
inline double dotEnts(const std::vector<Ent>& ents, const MatrixXd& S) {
  double s = 0.0;
  for (const Ent& e : ents) s += e.r == e.c ? e.v * S(e.r, e.r) : e.v * (S(e.r, e.c) + S(e.c, e.r));
  return s;
}

// out_b = sum_i F_ib x_i
void applyOperator(const Prepared& P, const VectorXd& x, std::vector<MatrixXd>& out) {
  for (size_t b = 0; b < P.blocks.size(); ++b) {
    const Block& B = P.blocks[b];
    out[b].setZero(B.n, B.n);
    for (const VarBlock& vb : B.vars) {
      const double xi = x[vb.var];
      if (xi == 0.0) continue;
      for (const Ent& e : vb.ents) {
        out[b](e.r, e.c) += e.v * xi;
        if (e.r != e.c) out[b](e.c, e.r) += e.v * xi;
      }
    }
  }
}

// F_i . S summed over blocks, for every i.
void applyAdjoint(const Prepared& P, const std::vector<MatrixXd>& S, VectorXd& out) {
  out.setZero(P.m);
  for (size_t b = 0; b < P.blocks.size(); ++b)
    for (const VarBlock& vb : P.blocks[b].vars) out[vb.var] += dotEnts(vb.ents, S[b]);
}

// Smallest eigenvalue of a symmetric tridiagonal matrix by Sturm-sequence bisection, to a relative
// accuracy of ~1e-5 of the spectral radius, or `floor` if no eigenvalue is below it (enough for a step length that is scaled by 0.95 anyway).
double tridiagonalMinEigenvalue(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double floor) {
  const int n = static_cast<int>(a.size());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int i = 0; i < n; ++i) {
    const double r = (i > 0 ? std::fabs(b[i - 1]) : 0.0) + (i < n - 1 ? std::fabs(b[i]) : 0.0);
    lo = std::min(lo, a[i] - r);
    hi = std::max(hi, a[i] + r);
  }
  const double tol = 1e-5 * std::max(std::fabs(lo), std::fabs(hi)) + 1e-300;
  // count of eigenvalues < x
  auto countBelow = [&](double x) {
    int cnt = 0;
    double q = a[0] - x;
    if (q < 0) ++cnt;
    for (int i = 1; i < n; ++i) {
      if (q == 0.0) q = 1e-300;
      q = a[i] - x - b[i - 1] * b[i - 1] / q;
      if (q < 0) ++cnt;
    }
    return cnt;
  };
  // Eigenvalues above `floor` all give the same (capped) step: no need to locate them.
  if (floor > lo && countBelow(floor) == 0) return floor;
  hi = std::min(hi, floor);
  while (hi - lo > tol) {
    const double mid = 0.5 * (lo + hi);
    if (countBelow(mid) >= 1) hi = mid;
    else lo = mid;
  }
  return lo;  // a lower bound within tol: the step stays inside the cone
}

// Largest alpha <= limit with X + alpha dX >= 0, given the Cholesky factor of X:
// alpha = -1 / lambda_min(L^-1 dX L^-T), or `limit` if X + limit dX is positive definite (the cone
// is convex and X > 0, so every point before it is too). Called with the smallest step found so
// far in the other blocks as `limit`, most blocks cost one Cholesky factorisation (`probe`) and
// only the binding ones an eigenvalue computation.
// Per-block workspaces of the iteration, sized once per prepared pattern (Workspace::resize):
// the loop allocates nothing.
struct Workspace {
  std::vector<MatrixXd> AX, Rp, AdX, dZ, dY, S, Zinv, dZa, dYa, P1, T, Zr, G;
  std::vector<Eigen::LLT<MatrixXd>> lltZ, lltY, probe;
  std::vector<Eigen::Tridiagonalization<MatrixXd>> tri;
  MatrixXd H, Hreg;
  Eigen::LLT<MatrixXd> lltH;
  VectorXd rd, rhs, dx, fy, r;

  void resize(const Prepared& P) {
    const size_t nb = P.blocks.size();
    for (auto* v : {&AX, &Rp, &AdX, &dZ, &dY, &S, &Zinv, &dZa, &dYa, &P1, &T, &Zr, &G}) {
      v->resize(nb);
      for (size_t b = 0; b < nb; ++b) (*v)[b].setZero(P.blocks[b].n, P.blocks[b].n);
    }
    lltZ.assign(nb, Eigen::LLT<MatrixXd>());
    lltY.assign(nb, Eigen::LLT<MatrixXd>());
    probe.assign(nb, Eigen::LLT<MatrixXd>());
    tri.clear();
    for (size_t b = 0; b < nb; ++b) tri.emplace_back(P.blocks[b].n);
    for (size_t b = 0; b < nb; ++b) {
      lltZ[b].compute(MatrixXd::Identity(P.blocks[b].n, P.blocks[b].n));  // sizes their storage
      lltY[b].compute(MatrixXd::Identity(P.blocks[b].n, P.blocks[b].n));
      probe[b].compute(MatrixXd::Identity(P.blocks[b].n, P.blocks[b].n));
    }
    H.setZero(P.m, P.m);
    Hreg.setZero(P.m, P.m);
    lltH.compute(MatrixXd::Identity(P.m, P.m));
    for (auto* v : {&rd, &rhs, &dx, &fy, &r}) v->setZero(P.m);
  }
};

// M = (M + M') / 2 in place (the same rounding as the expression: each pair summed once).
inline void symmetrize(MatrixXd& M) {
  const Eigen::Index n = M.rows();
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < j; ++i) M(i, j) = M(j, i) = 0.5 * (M(i, j) + M(j, i));
}

// Largest alpha <= limit with X + alpha dX >= 0, given the Cholesky factor of X:
// alpha = -1 / lambda_min(L^-1 dX L^-T), or `limit` if X + limit dX is positive definite (the cone
// is convex and X > 0, so every point before it is too). Called with the smallest step found so
// far in the other blocks as `limit`, most blocks cost one Cholesky factorisation (`probe`) and
// only the binding ones an eigenvalue computation. work: an n x n scratch matrix.
double maxStep(const Eigen::LLT<MatrixXd>& llt, const MatrixXd& X, const MatrixXd& dX, double limit,
               Eigen::LLT<MatrixXd>& probe, Eigen::Tridiagonalization<MatrixXd>& tri, MatrixXd& work) {
  const int n = static_cast<int>(dX.rows());
  probe.compute(X + limit * dX);  // evaluated into the probe's own storage
  if (probe.info() == Eigen::Success && (probe.matrixLLT().diagonal().array() > 0.0).all()) return limit;
  work = dX;
  llt.matrixL().solveInPlace(work);
  work.transposeInPlace();
  llt.matrixL().solveInPlace(work);
  symmetrize(work);
  double lmin;
  if (n == 1) {
    lmin = work(0, 0);
  } else {
    tri.compute(work);
    lmin = tridiagonalMinEigenvalue(tri.diagonal(), tri.subDiagonal(), -1.0 / limit);
  }
  return lmin >= 0.0 ? limit : std::min(limit, -1.0 / lmin);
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
  }

  // Y stays exactly symmetric from here on (its updates are symmetrised), which the Schur
  // formation relies on (Y.col(c) for Y.row(c)'). A no-op for the cold start and for checkpoints;
  // a caller's warm Y (e.g. an expanded T Y' T') can be asymmetric by rounding.
  for (int b = 0; b < nb; ++b) symmetrize(Y[b]);
  MatrixXd& H = W.H;
  VectorXd &rd = W.rd, &rhs = W.rhs, &dx = W.dx, &fy = W.fy;
  std::vector<Eigen::LLT<MatrixXd>>&lltZ = W.lltZ, &lltY = W.lltY;
  int stalled = 0;
  SolverResult best;
  double best_gap = std::numeric_limits<double>::infinity();
  int best_iter = -1;  // the iteration `best` is from
  res.status = SolverStatus::kMaxIterations;
  int iter = 0;
  for (;; ++iter) {
    // Factorisations and residuals of the current iterate.
    bool ok = true;
    for (int b = 0; b < nb && ok; ++b) {
      lltZ[b].compute(Z[b]);
      lltY[b].compute(Y[b]);
      ok = lltZ[b].info() == Eigen::Success && lltY[b].info() == Eigen::Success;
      if (ok) {
        Zinv[b].setIdentity();
        lltZ[b].solveInPlace(Zinv[b]);
      }
    }
    if (!ok) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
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
      best = res;
      best.x = x;
      best.Z = Z;
      best.Y = Y;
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
    H.setZero();
    for (int b = 0; b < nb; ++b) {
      const Block& B = P.blocks[b];
      const int n = B.n;
      for (size_t a = 0; a < B.vars.size(); ++a) {
        const VarBlock& va = B.vars[a];
        const int nr = static_cast<int>(va.rows.size());
        // (F_a Y)'s rows F_a touches, stored as columns: Y is exactly symmetric (see above), so
        // Y.col(c) is Y.row(c)' and the gathers are contiguous.
        auto Tt = W.T[b].leftCols(nr);
        Tt.setZero();
        for (size_t q = 0; q < va.ents.size(); ++q) {
          const Ent& e = va.ents[q];
          Tt.col(va.pos_r[q]) += e.v * Y[b].col(e.c);
          if (e.r != e.c) Tt.col(va.pos_c[q]) += e.v * Y[b].col(e.r);
        }
        auto Zr = W.Zr[b].leftCols(nr);
        for (int k = 0; k < nr; ++k) Zr.col(k) = Zinv[b].col(va.rows[k]);
        MatrixXd& G = W.G[b];
        G.noalias() = Zr.lazyProduct(Tt.transpose());  // one small product instead of nr outer products
        for (size_t c2 = a; c2 < B.vars.size(); ++c2) {
          const VarBlock& vc = B.vars[c2];
          H(va.var, vc.var) += dotEnts(vc.ents, G);
        }
      }
    }
    // only one triangle was accumulated per pair (a <= c2 in block order, which follows variable order)
    for (int i = 0; i < m; ++i)
      for (int j = i + 1; j < m; ++j) {
        const double s = H(i, j) + H(j, i);
        H(i, j) = H(j, i) = s;
      }
    Eigen::LLT<MatrixXd>& lltH = W.lltH;
    lltH.compute(H);
    // Linearly dependent F_i make H singular: regularise its diagonal, increasingly, before giving up.
    const double hdiag = H.diagonal().cwiseAbs().maxCoeff();
    for (double reg = 1e-14; lltH.info() != Eigen::Success && reg <= 1e-6; reg *= 100.0) {
      W.Hreg = H;
      W.Hreg.diagonal().array() += reg * hdiag;
      lltH.compute(W.Hreg);
    }
    if (lltH.info() != Eigen::Success) {
      res.status = SolverStatus::kNumericalError;
      break;
    }

    auto solveDirection = [&](std::vector<MatrixXd>& Sm) {
      applyAdjoint(P, Sm, rhs);
      rhs -= rd;
      dx = rhs;
      lltH.solveInPlace(dx);
      // Two steps of iterative refinement: H is ill-conditioned near the optimum and the dual
      // residual F(Y) - c inherits the solve's error.
      for (int ref = 0; ref < 2; ++ref) {
        W.r = rhs;
        W.r.noalias() -= H * dx;
        lltH.solveInPlace(W.r);
        dx += W.r;
      }
      applyOperator(P, dx, AdX);
      for (int b = 0; b < nb; ++b) {
        dZ[b] = AdX[b] + Rp[b];
        // dY = Sm - Z^-1 AdX Y. Z^-1 products are Cholesky solves, not products with the explicit
        // inverse: that is as fast at these sizes but less accurate on the ill-conditioned Z near
        // the optimum (measured: the loop's iterations p99 35-40 instead of 18-24; docs/performance.md).
        W.P1[b].noalias() = AdX[b] * Y[b];
        lltZ[b].solveInPlace(W.P1[b]);
        dY[b] = Sm[b] - W.P1[b];
        symmetrize(dY[b]);
      }
    };
    const double max_needed = 1.0 / o.step_fraction;
    // Step lengths >= max_needed are all capped alike: they are reported as max_needed.
    auto stepLengths = [&](double& ap, double& ad) {
      ap = ad = max_needed;
      for (int b = 0; b < nb; ++b) {
        ap = maxStep(lltZ[b], Z[b], dZ[b], ap, W.probe[b], W.tri[b], W.P1[b]);
        ad = maxStep(lltY[b], Y[b], dY[b], ad, W.probe[b], W.tri[b], W.P1[b]);
      }
    };
    // Predictor (affine scaling, sigma = 0).
    for (int b = 0; b < nb; ++b) {
      W.P1[b].noalias() = Rp[b] * Y[b];
      lltZ[b].solveInPlace(W.P1[b]);
      S[b] = -Y[b] - W.P1[b];
      symmetrize(S[b]);
    }
    solveDirection(S);
    double ap, ad;
    stepLengths(ap, ad);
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
      W.P1[b].noalias() = dZa[b] * dYa[b];
      W.P1[b].noalias() += Rp[b] * Y[b];
      lltZ[b].solveInPlace(W.P1[b]);
      S[b] = sigma * mu * Zinv[b] - Y[b] - W.P1[b];
      symmetrize(S[b]);
    }
    solveDirection(S);
    stepLengths(ap, ad);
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
