// Phase "direction": Mehrotra's predictor (affine scaling, sigma = 0) and corrector (centring
// sigma mu Z^-1 and the second-order term) right-hand sides, and the HKM direction of a
// right-hand side S: H dx = F*(S) - rd (Cholesky factor of H, iterative refinement),
// dZ = F(dx) + Rp, dY = S - Z^-1 F(dx) Y (symmetrised).
#include <algorithm>
#include <cmath>

#include "ipm_work.hpp"

namespace scv::sdp::ipm {

namespace {

// P1 = (Z^-1 M Y)' = (Y M) Z^-1 (M, Y, Z symmetric): right solves (small_dense.hpp); the
// results are symmetrised, so the transpose does not matter. add: Y M is added to P1.
void yTimesSolve(const Group& g, GroupWork& w, const Buf& M, bool add) {
  groupMultiply(g, w.Y.data(), M.data(), w.P1.data(), add);
  groupRightSolve(g, w.LZ.data(), w.UZ.data(), w.P1.data());
}

}  // namespace

void predictorRhs(const Prepared& P, IpmWork& W) {
  W.refine_h = true;  // the iteration's first solve with this H refines (solveDirection)
  for (size_t q = 0; q < P.groups.size(); ++q) {
    const Group& g = P.groups[q];
    GroupWork& w = W.g[q];
    const double* y = w.Y.data();
    double* sm = w.S.data();
    if (W.rp_negligible) {
      for (size_t i = 0, e = g.flatSize(); i < e; ++i) sm[i] = -y[i];  // Y is exactly symmetric
      continue;
    }
    yTimesSolve(g, w, w.Rp, false);  // (Z^-1 Rp Y)', as in the direction
    const double* p1 = w.P1.data();
    for (size_t i = 0, e = g.flatSize(); i < e; ++i) sm[i] = -y[i] - p1[i];
    symmetrizeGroup(g, sm);
  }
}

void correctorRhs(const Prepared& P, IpmWork& W, const SolverOptions& o) {
  const int ng = static_cast<int>(P.groups.size());
  const double ap = std::min(1.0, W.ap), ad = std::min(1.0, W.ad);
  for (int q = 0; q < ng; ++q) {
    const GroupWork& w = W.g[q];
    blockSums(P.groups[q], W, [&](size_t i) { return (w.Z[i] + ap * w.dZ[i]) * (w.Y[i] + ad * w.dY[i]); });
  }
  const double zy_aff = sumInBlockOrder(W);
  W.sigma = std::clamp(std::pow(std::max(zy_aff, 0.0) / W.zy, o.sigma_exponent), 0.0, 1.0);
  // Corrector with the second-order term.
  for (int q = 0; q < ng; ++q) {
    GroupWork& w = W.g[q];
    w.dZa.swap(w.dZ);  // the predictor's direction; dZ, dY are overwritten by the corrector
    w.dYa.swap(w.dY);
    // One solve of the sum, not Z^-1 Rp Y from the predictor plus a second solve: the same
    // in exact arithmetic, but the rounding differs and lmi-ordinary's tie-broken law at the
    // 1e-7 stop moved by 2.5e-3 relative with it (LmiTieBreak.LawIsIndependentOfTheSolverPath).
    const Group& g = P.groups[q];
    groupMultiply(g, w.dYa.data(), w.dZa.data(), w.P1.data(), false);  // transposed, as above
    if (W.rp_negligible)
      groupRightSolve(g, w.LZ.data(), w.UZ.data(), w.P1.data());
    else
      yTimesSolve(g, w, w.Rp, true);
    const double sm_mu = W.sigma * W.mu;
    const double *zi = w.Zinv.data(), *y = w.Y.data(), *p1 = w.P1.data();
    double* sm = w.S.data();
    for (size_t i = 0, e = g.flatSize(); i < e; ++i) sm[i] = sm_mu * zi[i] - y[i] - p1[i];
    symmetrizeGroup(g, sm);
  }
}

void solveDirection(const Prepared& P, IpmWork& W) {
  const int m = P.m;
  VectorXd &rhs = W.rhs, &dx = W.dx;
  applyAdjointGroups(P, W, &GroupWork::S, rhs);
  rhs -= W.rd;
  dx = rhs;
  dense::choleskySolveVector(W.LH.data(), W.UH.data(), dx.data(), m);
  // Two steps of iterative refinement: H is ill-conditioned near the optimum and the dual
  // residual F(Y) - c inherits the solve's error.
  // The second is skipped when the first corrected dx by less than 1e-8 relative: such
  // corrections are the rounding of the residual H dx itself (measured over the 1 m step:
  // most first and second corrections are 1e-9 ... 1e-11 relative, the second no smaller than
  // the first), the refinement is for the ill-conditioned H whose corrections are 1e-2 ... 1e-6.
  // The corrector's solve (the same H) refines only if the predictor's first correction was
  // larger than that.
  for (int ref = 0; ref < (W.refine_h ? 2 : 0); ++ref) {
    W.r = rhs;
    W.r.noalias() -= W.H * dx;
    dense::choleskySolveVector(W.LH.data(), W.UH.data(), W.r.data(), m);
    dx += W.r;
    if (W.r.lpNorm<Eigen::Infinity>() <= 1e-8 * dx.lpNorm<Eigen::Infinity>()) {
      if (ref == 0) W.refine_h = false;
      break;
    }
  }
  applyOperatorGroups(P, dx, W, &GroupWork::AdX);
  for (size_t q = 0; q < P.groups.size(); ++q) {
    const Group& g = P.groups[q];
    GroupWork& w = W.g[q];
    {
      const double *adx = w.AdX.data(), *rp = w.Rp.data();
      double* dz = w.dZ.data();
      for (size_t i = 0, e = g.flatSize(); i < e; ++i) dz[i] = adx[i] + rp[i];
    }
    // dY = S - Z^-1 AdX Y. Z^-1 products are Cholesky solves, not products with the explicit
    // inverse: that is as fast at these sizes but less accurate on the ill-conditioned Z near
    // the optimum (measured: the loop's iterations p99 35-40 instead of 18-24; docs/performance.md).
    yTimesSolve(g, w, w.AdX, false);
    const double *sm = w.S.data(), *p1 = w.P1.data();
    double* dy = w.dY.data();
    for (size_t i = 0, e = g.flatSize(); i < e; ++i) dy[i] = sm[i] - p1[i];
    symmetrizeGroup(g, dy);
  }
}

}  // namespace scv::sdp::ipm
